"""Parquet I/O with units and run metadata in the schema, written atomically.

Every table hoplib writes carries two JSON blobs in its Arrow schema metadata:

* ``hoplib.metadata``: run metadata (mission, sites, t_f, seed, config hash, ...), any JSON-serializable dict;
* ``hoplib.units``: column name -> unit string (``"km"``, ``"km/s"``, ``"kg"``, ``"kN"``, ``"1"``...).

Writes go to a temporary file in the destination folder, then ``os.replace`` it onto the final name, so a
reader never sees a partial file and a failed write leaves nothing behind (:func:`atomic_write`, the one
home of that pattern: Parquet tables, text, copies).

Also here: the per-node trajectory table (:data:`TRAJECTORY_UNITS`, :func:`trajectory_frame`,
:func:`read_trajectory`), through which the studies and the report read what the campaign wrote, and the
one Markdown table renderer (:func:`markdown_table`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

__all__ = [
    "META_KEY",
    "UNITS_KEY",
    "IOSchemaError",
    "to_jsonable",
    "atomic_write",
    "write_text",
    "copy_file",
    "write_parquet",
    "read_parquet",
    "read_units",
    "markdown_table",
    "TRAJECTORY_UNITS",
    "CONTROL_INTERPOLATION",
    "Trajectory",
    "trajectory_frame",
    "read_trajectory",
]

META_KEY = b"hoplib.metadata"
UNITS_KEY = b"hoplib.units"


class IOSchemaError(ValueError):
    """A table does not match the units declared for it, or a file lacks hoplib metadata."""


def to_jsonable(obj: Any) -> Any:
    """Recursively convert numpy scalars/arrays, paths and tuples to plain JSON types."""
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


@contextlib.contextmanager
def _temporary_beside(path: Path) -> Iterator[Path]:
    """A fresh temporary name in ``path``'s folder (created); removed again unless it was renamed away."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
    finally:
        Path(tmp).unlink(missing_ok=True)


def atomic_write(path: str | Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it onto ``path``.

    A reader never sees a partial file; if ``write`` raises, nothing is left behind.  Returns ``path``.
    """
    path = Path(path)
    with _temporary_beside(path) as tmp:
        write(tmp)
        os.replace(tmp, path)
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def copy_file(src: str | Path, dst: str | Path, check: Callable[[Path], None] | None = None) -> Path:
    """Copy ``src`` onto ``dst`` atomically; ``check(tmp)`` may verify the copy (raise to abort)."""

    def write(tmp: Path) -> None:
        shutil.copyfile(src, tmp)
        if check is not None:
            check(tmp)

    return atomic_write(dst, write)


def write_parquet(
    df: pd.DataFrame,
    path: str | Path,
    metadata: Mapping[str, Any] | None = None,
    units: Mapping[str, str] | None = None,
) -> Path:
    """Write ``df`` to ``path`` atomically with run ``metadata`` and per-column ``units`` in the schema.

    ``units`` must name a unit for every column of ``df`` (use ``"1"`` for dimensionless, ``""`` for labels);
    a unit for a column that does not exist is an error too.  Returns the final path.
    """
    path = Path(path)
    units = dict(units or {})
    cols = [str(c) for c in df.columns]
    missing = [c for c in cols if c not in units]
    extra = [c for c in units if c not in cols]
    if missing or extra:
        raise IOSchemaError(
            f"{path.name}: units must cover exactly the table's columns; "
            f"missing units for {missing}, units for absent columns {extra}"
        )
    table = pa.Table.from_pandas(df, preserve_index=False)
    fields = [f.with_metadata({b"unit": units[f.name].encode()}) for f in table.schema]
    meta = dict(table.schema.metadata or {})
    metadata = dict(metadata or {})
    if set(TRAJECTORY_UNITS) <= set(cols):  # a trajectory table says how its control is flown
        metadata.setdefault("control_interpolation", CONTROL_INTERPOLATION)
    meta[META_KEY] = json.dumps(to_jsonable(metadata), sort_keys=True).encode()
    meta[UNITS_KEY] = json.dumps({c: units[c] for c in cols}).encode()
    table = table.cast(pa.schema(fields, metadata=meta))
    return atomic_write(path, lambda tmp: pq.write_table(table, tmp))


def read_parquet(path: str | Path) -> tuple[pd.DataFrame, dict]:
    """Read a table written by :func:`write_parquet`: ``(df, metadata)``; units via :func:`read_units`."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such table: {path}")
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:  # truncated, or a corrupt page (pyarrow omits the path)
        raise IOSchemaError(f"{path}: not a readable Parquet table ({exc})") from exc
    meta = table.schema.metadata or {}
    md = json.loads(meta[META_KEY]) if META_KEY in meta else {}
    return table.to_pandas(), md


def read_units(path: str | Path) -> dict[str, str]:
    """Column name -> unit of a table written by :func:`write_parquet`."""
    meta = pq.read_schema(path).metadata or {}
    if UNITS_KEY not in meta:
        raise IOSchemaError(f"{path}: no hoplib units in the Parquet schema")
    return json.loads(meta[UNITS_KEY])


# ---------------------------------------------------------------------------------------- Markdown
def _cell(v: Any, blank_missing: bool) -> str:
    if blank_missing and (v is None or (isinstance(v, float) and not math.isfinite(v))):
        return ""
    if isinstance(v, float | np.floating) and math.isfinite(v):
        return f"{v:.4g}"
    return str(v)


def markdown_table(df: pd.DataFrame, blank_missing: bool = True) -> str:
    """``df`` as a Markdown table (no trailing newline): floats to 4 significant digits; None and
    non-finite floats as empty cells (``blank_missing``) or printed as they are (``nan``, ``None``)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join(["---"] * len(cols)) + "|"]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(_cell(v, blank_missing) for v in row) + " |")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------- trajectories
#: columns and units of the per-node trajectory table the campaign writes (one SCP solution)
TRAJECTORY_UNITS = {
    "t": "s",
    "x": "km",
    "y": "km",
    "z": "km",
    "vx": "km/s",
    "vy": "km/s",
    "vz": "km/s",
    "m": "kg",
    "Tx": "kN",
    "Ty": "kN",
    "Tz": "kN",
    "ux": "km/s^2",
    "uy": "km/s^2",
    "uz": "km/s^2",
    "sigma": "km/s^2",
    "clearance": "km",
    "cruise": "",
}


#: how a trajectory file's control is flown between nodes: the thrust acceleration u = T/m (``ux..uz``)
#: held first-order (linear in time) between nodes, as the optimizer's discretization does.  Holding the
#: force T first-order instead is a different control and flies a different path.
CONTROL_INTERPOLATION = "acceleration_foh"


def trajectory_frame(sol: Any, clearance_km: np.ndarray, cruise: np.ndarray) -> pd.DataFrame:
    """Per-node table of a solution with fields t s, r km, v km/s, m kg, T kN, u km/s^2, sigma km/s^2,
    plus the node clearances (km) and cruise flags (columns and units: :data:`TRAJECTORY_UNITS`)."""
    r, v, T, u = (np.asarray(a, float) for a in (sol.r, sol.v, sol.T, sol.u))
    cols: dict[str, Any] = {"t": np.asarray(sol.t, float)}
    for name, arr in (("", r), ("v", v)):
        cols.update({f"{name}{c}": arr[:, i] for i, c in enumerate("xyz")})
    cols["m"] = np.asarray(sol.m, float)
    for name, arr in (("T", T), ("u", u)):
        cols.update({f"{name}{c}": arr[:, i] for i, c in enumerate("xyz")})
    cols["sigma"] = np.asarray(sol.sigma, float)
    cols["clearance"] = np.asarray(clearance_km, float)
    cols["cruise"] = np.asarray(cruise, bool)
    return pd.DataFrame(cols)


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
        """Flight time, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def control_interpolation(self) -> str:
        """How the control is flown between nodes (:data:`CONTROL_INTERPOLATION` unless the file says
        otherwise)."""
        return str(self.meta.get("control_interpolation", CONTROL_INTERPOLATION))

    @property
    def fuel_kg(self) -> float:
        """Fuel, kg (the stored value, else m_0 - m_f)."""
        return float(self.meta.get("fuel_kg", self.m[0] - self.m[-1]))


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory table (columns and units of :data:`TRAJECTORY_UNITS`; T, sigma, clearance and
    cruise optional) with its run metadata."""
    df, md = read_parquet(path)
    need = ["t", "x", "y", "z", "vx", "vy", "vz", "m", "ux", "uy", "uz"]
    miss = [c for c in need if c not in df.columns]
    if miss:
        raise ValueError(f"{path}: not a trajectory table, missing columns {miss}")

    def cols(*c: str) -> np.ndarray:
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
