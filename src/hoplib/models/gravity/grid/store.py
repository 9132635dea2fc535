"""The gravity grid's Parquet store: the exact nodal g and J of every level (continuation inside the body),
the layout and the mesh in the schema metadata; the difference data are recomputed on load."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from hoplib.io import atomic_write
from hoplib.models.body import Shape
from hoplib.models.gravity.grid.field import GravityGrid
from hoplib.models.gravity.grid.layout import FORMAT, FORMAT_V1, Level
from hoplib.models.gravity.polyhedron import PolyhedralGravity

__all__ = ["GridMismatchError", "save_grid", "load_grid"]


class GridMismatchError(ValueError):
    """A saved grid does not belong to the given shape/density (mesh sha256 or density differ)."""


def save_grid(grid: GravityGrid, path: str | Path) -> Path:
    """Write the grid's nodal data to Parquet (atomic rename).

    Schema metadata: b"hoplib" (JSON meta: bounds, spacing, mesh sha256, density, units) and
    b"hoplib_mesh" (the mesh).  Returns the path."""
    path = Path(path)
    cols = {}
    levels = [grid.coarse, grid.fine] + ([] if grid.outer is None else [grid.outer])
    lv = np.concatenate([np.full(len(L.ijk), k, np.int8) for k, L in enumerate(levels)])
    ijk = np.concatenate([L.ijk for L in levels])
    gj = np.concatenate([L.gj for L in levels])
    cols["level"] = lv
    for a, nm in enumerate("ijk"):
        cols[nm] = ijk[:, a]
    cols["inside"] = np.concatenate([L.inside for L in levels])
    names = ["g_x", "g_y", "g_z"] + [f"J_{a}{b}" for a in "xyz" for b in "xyz"]
    for c, nm in enumerate(names):
        cols[nm] = gj[:, c]
    table = pa.table(cols)
    meta = {k: v for k, v in grid.meta.items() if grid.outer is not None or not k.startswith("outer_")}
    meta["format"] = FORMAT
    mesh = {"vertices": grid.gravity.shape.vertices.tolist(), "faces": grid.gravity.shape.faces.tolist()}
    table = table.replace_schema_metadata(
        {b"hoplib": json.dumps(meta).encode(), b"hoplib_mesh": json.dumps(mesh).encode()}
    )
    return atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression="zstd"))

def load_grid(path: str | Path, model: PolyhedralGravity | Shape | None = None) -> GravityGrid:
    """Read a grid written by :func:`save_grid`.

    model: the exact :class:`PolyhedralGravity` (or the :class:`Shape`) the grid must belong to; it is used
    for the fall-back region.  Raises :class:`GridMismatchError` if its mesh sha256 (or density) differs
    from the grid's.  Without it, the mesh and density embedded in the file are used.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"gravity grid file not found: {path}")
    t = pq.read_table(path)
    md = t.schema.metadata or {}
    if b"hoplib" not in md:
        raise ValueError(f"{path}: not a hoplib gravity grid (no 'hoplib' schema metadata)")
    meta = json.loads(md[b"hoplib"])
    if meta.get("format") not in (FORMAT, FORMAT_V1):
        raise ValueError(
            f"{path}: unsupported grid format {meta.get('format')!r}, expected {FORMAT} or {FORMAT_V1}"
        )
    if model is None:
        mesh = json.loads(md[b"hoplib_mesh"])
        shape = Shape(
            np.array(mesh["vertices"], np.float64),
            np.array(mesh["faces"], np.int64),
            meta["mesh_sha256"],
            f"{path} (embedded mesh)",
        )
        gravity = PolyhedralGravity(shape, meta["density_kg_m3"])
    elif isinstance(model, Shape):
        gravity = PolyhedralGravity(model, meta["density_kg_m3"])
    else:
        gravity = model
    if meta["mesh_sha256"] != gravity.shape.sha256:
        raise GridMismatchError(
            f"{path}: grid was built for mesh sha256 {meta['mesh_sha256'][:16]}..., "
            f"the shape given has sha256 {gravity.shape.sha256[:16] or '(none)'}..."
        )
    if not math.isclose(meta["density_kg_m3"], gravity.density_kg_m3, rel_tol=1e-12):
        raise GridMismatchError(
            f"{path}: grid density {meta['density_kg_m3']} kg/m^3 != "
            f"model density {gravity.density_kg_m3}"
        )
    lv = t.column("level").to_numpy()
    ijk = np.stack([t.column(n).to_numpy() for n in "ijk"], 1).astype(np.int32)
    ins = t.column("inside").to_numpy().astype(bool)
    names = ["g_x", "g_y", "g_z"] + [f"J_{a}{b}" for a in "xyz" for b in "xyz"]
    gj = np.stack([t.column(n).to_numpy() for n in names], 1)
    ncell = np.array(meta["ncell"], np.int64)
    m = int(meta["coarse_factor"])
    hc = float(meta["coarse_spacing_km"])
    cd = tuple(int(n + 1) for n in ncell)
    fd = tuple(int(n * m + 1) for n in ncell)
    c = lv == 0
    f = lv == 1
    coarse = Level(hc, ijk[c], np.ascontiguousarray(gj[c]), ins[c], cd)
    fine = Level(float(meta["fine_spacing_km"]), ijk[f], np.ascontiguousarray(gj[f]), ins[f], fd)
    okw = {}
    if "outer_spacing_km" in meta and np.any(lv == 2):
        o = lv == 2
        oncell = np.array(meta["outer_ncell"], np.int64)
        od = tuple(int(n + 1) for n in oncell)
        outer = Level(float(meta["outer_spacing_km"]), ijk[o], np.ascontiguousarray(gj[o]), ins[o], od)
        okw = {
            "outer": outer,
            "outer_lo": meta["outer_bounds_lo_km"],
            "outer_ncell": oncell,
            "blend_km": float(meta["outer_blend_km"]),
        }
    return GravityGrid(gravity, meta["bounds_lo_km"], hc, ncell, m, coarse, fine, meta, **okw)
