"""Validation studies of the hop catalog (paper Sec. IV-B to IV-D): warm-start ablation, seed
sensitivity, closed-loop Monte Carlo, target perturbation and the clearance re-projection pass.

The studies read what the campaign wrote through the I/O layer (:func:`hoplib.io.read_trajectory`,
re-exported here with :class:`hoplib.io.Trajectory`) and their inputs through :mod:`hoplib.mission.inputs`;
they never import :mod:`hoplib.steps`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.io import Trajectory, atomic_write, markdown_table, read_trajectory, write_text

__all__ = ["Trajectory", "StudyJob", "read_trajectory", "write_table", "comparison_table", "run_failure"]


@dataclass(frozen=True)
class StudyJob:
    """What a study job shares: the shape model file, the gravity grid file (None: exact gravity), the
    ``spacecraft`` / ``body`` / ``scp`` config slices (kg, kN, s; rad/s, kg/m^3; km) and, for a per-mission
    job, the workflow mission slice ``{id, origin, target, sites_km}`` (None otherwise)."""

    shape_path: str | os.PathLike
    grid_path: str | os.PathLike | None
    spacecraft: Mapping[str, Any]
    body: Mapping[str, Any]
    scp: Mapping[str, Any]
    mission: Mapping[str, Any] | None = None
    clearance_path: str | os.PathLike | None = None
    audit_path: str | os.PathLike | None = None

    @classmethod
    def from_rule(cls, sm: Any) -> StudyJob:
        """The job of a per-mission study rule from its Snakemake object: inputs ``shape``,
        ``clearance``, ``audit`` (and the gravity grid when listed), params ``spacecraft``, ``body``,
        ``scp``, ``mission``."""
        return cls(
            shape_path=sm.input.shape,
            grid_path=next((f for f in sm.input if str(f).endswith("gravity_grid.parquet")), None),
            spacecraft=sm.params.spacecraft, body=sm.params.body, scp=sm.params.scp,
            mission=sm.params.mission, clearance_path=sm.input.clearance, audit_path=sm.input.audit,
        )

    def setup(self) -> Any:
        """The :class:`hoplib.mission.setup.HopSetup` of the job's mission: gravity, the clearance and audit
        shapes, and the sites the solves use."""
        from hoplib.mission.setup import load_setup

        if self.mission is None:
            raise ValueError("this study job has no mission slice")
        paths = {"shape": self.shape_path, "clearance": self.clearance_path, "audit": self.audit_path,
                 "grid": self.grid_path}
        return load_setup(paths, dict(self.mission), dict(self.scp), dict(self.body))

    @property
    def omega_rad_s(self) -> float:
        """Rotation rate of the body, rad/s."""
        return float(self.body["omega_rad_s"])

    def load(self, gravity_source: str | None = None) -> tuple[Any, Any, Any]:
        """(shape, gravity, exact gravity) of the job (:func:`hoplib.mission.inputs.load_inputs`); the gravity
        source defaults to the SCP's (``scp.gravity_source``)."""
        src = self.scp["gravity_source"] if gravity_source is None else gravity_source
        return load_inputs(self.shape_path, self.grid_path, self.body["density_kg_m3"], src)

    def mission_of(self, shape: Any) -> Any:
        """The job's :class:`hoplib.models.body.Mission` on ``shape``."""
        if self.mission is None:
            raise ValueError("this study job has no mission slice")
        return mission_of(shape, dict(self.mission), dict(self.body))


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


def load_inputs(shape_path, grid_path, density_kg_m3: float, gravity_source: str = "grid"):
    """(shape, gravity, exact gravity) for a study job (:func:`hoplib.mission.inputs.load_inputs`; km,
    km/s^2)."""
    from hoplib.mission.inputs import load_inputs as _load

    return _load(shape_path, grid_path, density_kg_m3, gravity_source)


def mission_of(shape, mission_slice: dict, body: dict):
    """:class:`hoplib.models.body.Mission` of a workflow mission slice {id, origin, target, sites_km}."""
    from hoplib.mission.inputs import mission_from_sites

    return mission_from_sites(shape, mission_slice, body)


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
