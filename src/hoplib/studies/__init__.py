"""Validation studies of the hop catalog (paper Sec. IV-B to IV-D): warm-start ablation, seed
sensitivity, closed-loop Monte Carlo, target perturbation and the clearance re-projection pass.

Shared helper: :func:`read_trajectory` turns a per-node trajectory table written by
``hoplib.campaign.write_trajectory`` back into a solution-like record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Trajectory", "read_trajectory", "write_table", "comparison_table"]


@dataclass
class Trajectory:
    """Node histories of a stored solution: t (N+1,) s, r (N+1,3) km, v (N+1,3) km/s, m (N+1,) kg,
    T (N+1,3) kN, u (N+1,3) km/s^2, sigma (N+1,) km/s^2, clearance (N+1,) km, cruise (N+1,) bool;
    meta: the run metadata (mission, seed, tf_s, fuel_kg, origin_km, target_km, ...)."""

    t: np.ndarray
    r: np.ndarray
    v: np.ndarray
    m: np.ndarray
    T: np.ndarray
    u: np.ndarray
    sigma: np.ndarray
    clearance: np.ndarray
    cruise: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def mission_id(self) -> str:
        return str(self.meta.get("mission", ""))

    @property
    def seed(self) -> int:
        return int(self.meta.get("seed", -1))

    @property
    def tf_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def fuel_kg(self) -> float:
        return float(self.meta.get("fuel_kg", self.m[0] - self.m[-1]))


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory table (columns t, x, y, z, vx, vy, vz, m, Tx.., ux.., sigma, clearance,
    cruise; units of ``hoplib.campaign.TRAJECTORY_UNITS``)."""
    from hoplib.io import read_parquet

    df, md = read_parquet(path)
    need = ["t", "x", "y", "z", "vx", "vy", "vz", "m", "ux", "uy", "uz"]
    miss = [c for c in need if c not in df.columns]
    if miss:
        raise ValueError(f"{path}: not a trajectory table, missing columns {miss}")

    def cols(*c):
        return np.ascontiguousarray(df[list(c)].to_numpy(np.float64))

    n = len(df)
    return Trajectory(
        t=df["t"].to_numpy(np.float64),
        r=cols("x", "y", "z"),
        v=cols("vx", "vy", "vz"),
        m=df["m"].to_numpy(np.float64),
        T=cols("Tx", "Ty", "Tz") if "Tx" in df else np.full((n, 3), np.nan),
        u=cols("ux", "uy", "uz"),
        sigma=df["sigma"].to_numpy(np.float64) if "sigma" in df else np.full(n, np.nan),
        clearance=df["clearance"].to_numpy(np.float64) if "clearance" in df else np.full(n, np.nan),
        cruise=df["cruise"].to_numpy(bool) if "cruise" in df else np.ones(n, bool),
        meta=md,
    )


def write_table(df, stem: str | Path, paper: dict | None = None, title: str = "") -> None:
    """Write ``df`` as ``<stem>.csv`` and ``<stem>.md`` (Markdown, with the paper's values below
    when ``paper`` is given as {quantity: value})."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(stem.with_suffix(".csv"), index=False)
    lines = [f"# {title}" if title else f"# {stem.name}", ""]
    lines.append(_markdown(df))
    if paper:
        lines += ["", "Paper values:", "", "| quantity | paper |", "|---|---|"]
        lines += [f"| {k} | {v} |" for k, v in paper.items()]
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")


def _fmt(v) -> str:
    if isinstance(v, float | np.floating):
        if not np.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    return str(v)


def _markdown(df) -> str:
    cols = [str(c) for c in df.columns]
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        out.append("| " + " | ".join(_fmt(v) for v in row) + " |")
    return "\n".join(out)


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
    """(shape, gravity, exact gravity) for a study job: the grid when ``gravity_source`` is 'grid' and
    ``grid_path`` is given, else the exact polyhedron (km, km/s^2)."""
    from hoplib.body import load_shape
    from hoplib.campaign import load_gravity

    shape = load_shape(shape_path)
    src = gravity_source if (gravity_source == "exact" or grid_path) else "exact"
    grav, _ = load_gravity(src, shape, float(density_kg_m3), grid_path)
    exact = grav if src == "exact" else grav.gravity
    return shape, grav, exact


def mission_of(shape, mission_slice: dict, body: dict):
    """:class:`hoplib.body.Mission` of a workflow mission slice {id, origin, target, sites_km}."""
    from hoplib.campaign import mission_from_sites

    return mission_from_sites(shape, mission_slice, body)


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
