"""The public front door: a body from a mesh file, one hop, a flight-time sweep, a tour.

    from hoplib import Body, design_hop
    body = Body.from_file("bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
    hop = design_hop(body, 120, (0.75, 0.0, 0.9), tf_h=1.0)
    hop.fuel_kg, hop.status, hop.to_parquet("hop.parquet")

Units: km, s, kg throughout (thrust kN = kg km/s^2, accelerations km/s^2); flight times in hours where a
name says ``_h``.  Every default (spacecraft, SCP, warm start, t_f grid) comes from the packaged config
schema (``hoplib/schemas/config.schema.yaml``); ``settings`` overrides keys section by section.  A body
read from one file is one mesh: its exact polyhedral gravity (uniform density) linearizes and replays the
dynamics, and the clearance constraints and the audit are measured on it.  A body may also carry a finer
clearance mesh and audit mesh (:meth:`Body.with_shapes`) and a gravity grid (:meth:`Body.with_gravity_grid`,
used when ``scp.gravity_source`` is ``grid``); :meth:`Body.from_config` is the study's Eros as the pipeline
flies it (gravity on ``eros001708.tab``, clearance and audit on ``eros022540.tab``).

The modules: :mod:`hoplib.api.body` (the body, its sites, mesh checks, data files),
:mod:`hoplib.api.settings` (the config sections), :mod:`hoplib.api.hop` (one hop, a sweep) and
:mod:`hoplib.api.tour` (a tour).
"""

from __future__ import annotations

from hoplib.api.body import Body, SiteLike, data_path, mesh_checks
from hoplib.api.hop import Hop, HopSweep, design_hop, sweep_hop
from hoplib.api.settings import resolve_settings, schema_defaults_top
from hoplib.api.tour import Tour, design_tour
from hoplib.models.body import ShapeError

__all__ = ["Body", "Hop", "HopSweep", "Tour", "design_hop", "sweep_hop", "design_tour", "SiteLike",
           "ShapeError", "resolve_settings", "mesh_checks", "data_path", "schema_defaults_top"]
