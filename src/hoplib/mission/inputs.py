"""A job's inputs from settings: the gravity field (grid or exact polyhedron), a
:class:`hoplib.models.body.Mission` from a workflow mission slice, and the (shape, gravity, exact gravity)
triple
of a study job.  Shared by :mod:`hoplib.steps`, :mod:`hoplib.mission.solve` and :mod:`hoplib.studies`
(which must not import the campaign module).  Units: km, s, kg; density kg/m^3.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hoplib.config import BodyParams

__all__ = ["load_gravity", "mission_from_sites", "load_inputs"]


def load_gravity(
    source: str, shape: Any, density_kg_m3: float, grid_path: str | os.PathLike | None, fallback: bool = False
) -> tuple[Any, str]:
    """The gravity field for a solve and a one-line description of it.

    source: ``"grid"`` (the interpolant saved at ``grid_path``, whose mesh sha256 and density must match
    ``shape`` and ``density_kg_m3`` kg/m^3) or ``"exact"`` (the polyhedron itself).  With ``fallback``, a
    missing or mismatching grid falls back to exact gravity (said in the description); otherwise it raises.
    """
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    exact = PolyhedralGravity(shape, density_kg_m3)
    if source == "exact":
        return exact, "exact polyhedral gravity"
    if source != "grid":
        raise ValueError(f"gravity source must be 'grid' or 'exact', got {source!r}")
    from hoplib.models.gravity.grid.store import GridMismatchError, load_grid

    if grid_path is None or not Path(grid_path).is_file():
        if fallback:
            return exact, f"exact polyhedral gravity (no grid file at {grid_path})"
        raise FileNotFoundError(f"scp.gravity_source is 'grid' but the grid file {grid_path} does not exist")
    try:
        return load_grid(grid_path, exact), f"gravity grid {grid_path}"
    except GridMismatchError as exc:
        if fallback:
            return exact, f"exact polyhedral gravity (grid does not match: {exc})"
        raise


def mission_from_sites(shape: Any, mission: Mapping[str, Any], body: BodyParams):
    """:class:`hoplib.models.body.Mission` from a workflow mission slice ``{id, origin, target, sites_km:
    {name: xyz km}}`` (a record of the mission, not a config section) and the body's settings (its mu
    km^3/s^2 and mean radius km give the ballistic baseline)."""
    from hoplib.models.body import mission_catalog

    mid = mission["id"]
    cat = mission_catalog(
        shape,
        dict(mission["sites_km"]),
        {mid: [mission["origin"], mission["target"]]},
        float(body.mu_km3_s2),
        float(body.mean_radius_km),
    )
    return cat[mid]


def load_inputs(
    shape_path: str | os.PathLike, grid_path: str | os.PathLike | None, density_kg_m3: float,
    gravity_source: str = "grid",
) -> tuple[Any, Any, Any]:
    """(shape, gravity, exact gravity) for a study job: the grid when ``gravity_source`` is 'grid' and
    ``grid_path`` is given, else the exact polyhedron (km, km/s^2; density kg/m^3)."""
    from hoplib.models.body import load_shape

    shape = load_shape(shape_path)
    src = gravity_source if (gravity_source == "exact" or grid_path) else "exact"
    grav, _ = load_gravity(src, shape, float(density_kg_m3), grid_path)
    exact = grav if src == "exact" else grav.gravity
    return shape, grav, exact
