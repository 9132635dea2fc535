"""Validation studies of the hop catalog (paper Sec. IV-B to IV-D): warm-start ablation, seed
sensitivity, closed-loop Monte Carlo, target perturbation and the clearance re-projection pass.

The studies read what the campaign wrote through the I/O layer (:func:`hoplib.io.read_trajectory`,
re-exported here with :class:`hoplib.io.Trajectory`) and their inputs through :mod:`hoplib.mission.inputs`;
they never import :mod:`hoplib.steps`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hoplib.io import Trajectory, atomic_write, markdown_table, read_trajectory, write_text
from hoplib.studies.job import StudyJob, load_inputs, mission_of

__all__ = ["Trajectory", "StudyJob", "read_trajectory", "write_table", "comparison_table", "run_failure",
           "load_inputs", "mission_of"]


def write_table(df, stem: str | Path, paper: dict | None = None, title: str = "") -> None:
    """Write ``df`` as ``<stem>.csv`` and ``<stem>.md`` (Markdown, with the paper's values below
    when ``paper`` is given as {quantity: value}), each atomically."""
    stem = Path(stem)
    atomic_write(stem.with_suffix(".csv"), lambda tmp: df.to_csv(tmp, index=False))
    lines = [f"# {title}" if title else f"# {stem.name}", ""]
    lines.append(markdown_table(df, blank_missing=False))
    if paper:
        lines += ["", "Paper values:", "", "| quantity | paper |", "|---|---|"]
        lines += [f"| {k} | {v} |" for k, v in paper.items()]
    write_text(stem.with_suffix(".md"), "\n".join(lines) + "\n")


def _fmt(v) -> str:
    if isinstance(v, float | np.floating):
        if not np.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    return str(v)


def comparison_table(measured: dict, paper: dict):
    """DataFrame (quantity, measured, paper) of every measured scalar beside the paper's value of the
    same key (empty when the paper does not state it)."""
    import pandas as pd

    rows = []
    for k, v in measured.items():
        p = paper.get(k, "")
        rows.append({"quantity": k, "measured": _fmt(v) if not isinstance(v, list) else ",".join(map(str, v)),
                     "paper": _fmt(p) if not isinstance(p, list) else ",".join(map(str, p))})
    return pd.DataFrame(rows, columns=["quantity", "measured", "paper"])


def run_failure(exc: BaseException) -> str:
    """The one-line reason a study run failed, for its row's ``error`` column: ``Type: message``."""
    msg = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def concat_tables(files) -> tuple:
    """Concatenate hoplib Parquet tables: (DataFrame, metadata of the first file)."""
    import pandas as pd

    from hoplib.io import read_parquet

    parts, md0 = [], {}
    for i, f in enumerate(files):
        df, md = read_parquet(f)
        parts.append(df)
        if i == 0:
            md0 = md
    return (pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()), md0
