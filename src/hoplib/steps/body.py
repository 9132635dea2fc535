"""File steps of the body rules: the PDS shape files (provisioned, sha256-checked) and the gravity grid."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["provision", "build_gravity_grid"]

log = logging.getLogger("hoplib.campaign")


# ---------------------------------------------------------------------------------------- body, grid
def provision(name: str, data_cfg: Mapping[str, Any], dest_dir: str | os.PathLike) -> Path:
    """Provide data file ``name`` in ``dest_dir``: from ``$<data.search_path_env>`` or by PDS download,
    sha256-verified (:func:`hoplib.data.locate`).  Raises DataError with instructions when neither works."""
    from hoplib.data import locate

    path = locate(name, data_cfg["files"], search_path_env=data_cfg["search_path_env"], dest_dir=dest_dir)
    log.info("provided %s (sha256 %s)", path, data_cfg["files"][name]["sha256"])
    return path


def build_gravity_grid(
    shape_path: str | os.PathLike, density_kg_m3: float, grid_cfg: Mapping[str, Any], out: str | os.PathLike
) -> dict:
    """Build the gravity interpolant of the polyhedron (density kg/m^3) on the configured box and save it.

    grid_cfg: the ``gravity_grid`` config slice: ``spacing_km`` (km), ``half_extent_km`` (3,) km of the
    coarse box, ``outer_factor`` and ``outer_half_extent_km`` (3,) km of the outer level (null: none).
    Returns timing/metadata for the log.
    """
    from hoplib.models.body import load_shape
    from hoplib.models.gravity.grid.field import GravityGrid
    from hoplib.models.gravity.grid.layout import OuterLevel
    from hoplib.models.gravity.grid.store import save_grid
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    known = {"spacing_km", "half_extent_km", "outer_factor", "outer_half_extent_km"}
    if set(grid_cfg) - known:
        raise ValueError(f"gravity_grid: unknown key(s) {sorted(set(grid_cfg) - known)}")
    shape = load_shape(shape_path)
    grav = PolyhedralGravity(shape, density_kg_m3)
    t0 = time.perf_counter()
    grid = GravityGrid.build(grav, float(grid_cfg["spacing_km"]), list(grid_cfg["half_extent_km"]),
                             outer=OuterLevel.from_config(grid_cfg))
    build_s = time.perf_counter() - t0
    log.info("gravity grid built in %.1f s (%s)", build_s, grid.meta.get("build_s"))
    save_grid(grid, out)
    return {"build_s": build_s}
