"""File steps of the body rules: the PDS shape files (provisioned, sha256-checked) and the gravity grid."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hoplib.config import GravityGridSettings

__all__ = ["provision", "build_gravity_grid"]

log = logging.getLogger("hoplib.campaign")


# ---------------------------------------------------------------------------------------- body, grid
def provision(name: str, data_cfg: Mapping[str, Any], dest_dir: str | os.PathLike) -> Path:
    """Provide data file ``name`` in ``dest_dir``: from ``$<data.search_path_env>`` or by PDS download,
    sha256-verified (:func:`hoplib.data.locate`).  ``data_cfg``: ``search_path_env`` and the ``files`` entry
    of ``name`` (the rule passes only that entry, so adding a data file reruns nothing).  Raises DataError
    with instructions when neither works."""
    from hoplib.data import locate

    path = locate(name, data_cfg["files"], search_path_env=data_cfg["search_path_env"], dest_dir=dest_dir)
    log.info("provided %s (sha256 %s)", path, data_cfg["files"][name]["sha256"])
    return path


def build_gravity_grid(
    shape_path: str | os.PathLike, density_kg_m3: float, grid: GravityGridSettings, out: str | os.PathLike
) -> dict:
    """Build the gravity interpolant of the polyhedron (density kg/m^3) on the configured box and save it.

    grid: the ``gravity_grid`` settings: ``spacing_km`` (km), ``half_extent_km`` (3,) km of the coarse box,
    ``outer_factor`` and ``outer_half_extent_km`` (3,) km of the outer level (None: none).
    Returns timing/metadata for the log.
    """
    from hoplib.models.body import load_shape
    from hoplib.models.gravity.grid.field import GravityGrid
    from hoplib.models.gravity.grid.layout import OuterLevel
    from hoplib.models.gravity.grid.store import save_grid
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    shape = load_shape(shape_path)
    grav = PolyhedralGravity(shape, density_kg_m3)
    t0 = time.perf_counter()
    outer = None if grid.outer_half_extent_km is None else OuterLevel(grid.outer_half_extent_km,
                                                                      grid.outer_factor, None)
    field = GravityGrid.build(grav, float(grid.spacing_km), list(grid.half_extent_km), outer=outer)
    build_s = time.perf_counter() - t0
    log.info("gravity grid built in %.1f s (%s)", build_s, field.meta.get("build_s"))
    save_grid(field, out)
    return {"build_s": build_s}
