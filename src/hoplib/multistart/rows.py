"""The rows of the multi-start tables.

A candidate counts ("found") only when it converged and its audit passed (``audit_ok``,
:func:`hoplib.mission.floors.found`): cruise clearance of the nominal and the flown path on the audit shape
>= d_safe - audit margin, the glide regions no deeper than the audit margin, and the open-loop replay on
exact gravity within the position and velocity tolerances.  Units: km, h, kg.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hoplib.mission.basins import mid_arc
from hoplib.mission.floors import found

__all__ = ["CANDIDATES", "TIE_KG", "RUN_UNITS", "CORRIDOR_UNITS", "PORTFOLIO_UNITS", "SWEEP_UNITS",
           "ENVELOPE_UNITS", "SOLVED", "PAPER_START_CORRIDOR", "candidate_row", "primary_row"]

CANDIDATES = ("line", "bo_at_selected", "gp_minima", "reverse", "sobol")
#: kg: a candidate must beat the seed's own selected hop by more than this to replace it (solver noise)
TIE_KG = 1e-4

RUN_UNITS = {
    "mission": "", "seed": "", "candidate": "", "tf_h": "h", "fuel_kg": "kg", "status": "", "converged": "",
    "iterations": "1", "audit_cruise_km": "km (dense flown, audit shape)", "replay_miss_km": "km",
    "found": "", "mid_x": "km", "mid_y": "km", "mid_z": "km", "p1_x": "km", "p1_y": "km", "p1_z": "km",
    "wall_s": "s", "formulation": "", "shared_from_seed": "",
}
CORRIDOR_UNITS = {
    "mission": "", "corridor": "", "found": "1", "seeds": "", "candidates": "", "fuel_kg": "kg",
    "tf_h": "h", "min_clearance_km": "km (dense flown, audit shape)", "mid_km": "km",
}
PORTFOLIO_UNITS = {
    "mission": "", "fuel_kg": "kg", "tf_h": "h", "converged": "", "corridor": "", "seed": "", "candidate": "",
    "min_clearance_km": "km (dense flown, audit shape)", "n_corridors": "1", "catalog_fuel_kg": "kg",
    "saving_kg": "kg", "formulation": "",
}
SWEEP_UNITS = {**RUN_UNITS, "corridor": "", "start_candidate": "", "start_tf_h": "h"}
ENVELOPE_UNITS = {
    "mission": "", "tf_h": "h", "fuel_kg": "kg", "seed": "", "candidate": "", "corridor": "",
    "audit_cruise_km": "km (dense flown, audit shape)", "replay_miss_km": "km", "utopia_d": "1",
    "selected": "",
}
SOLVED = ("corridor_sweep", "paper_start", "front_repair")  # row candidates solved by the corridor-sweep job
PAPER_START_CORRIDOR = -1  # a paper start's corridor: none of the portfolio's (those are clustered at t*)


def candidate_row(sol: Any, mission_id: str, seed: int, candidate: str, p1: Sequence[float] | None,
                  wall_s: float) -> dict:
    """One row of :data:`RUN_UNITS` from a solve (``HopSolution`` or a trajectory's metadata mapping with
    the same keys); ``found``: converged and passed by its audit (:func:`hoplib.mission.floors.found`)."""
    get = (lambda k, d=math.nan: sol.get(k, d)) if isinstance(sol, Mapping) else (
        lambda k, d=math.nan: getattr(sol, k, d))
    audit = (sol.get("audit") or sol) if isinstance(sol, Mapping) else (sol.audit or {})
    clr = float(audit.get("audit_min_flown_cruise_km", math.nan))
    miss = float(get("replay_miss_km"))
    converged = bool(get("converged", False))
    mid = mid_arc(np.asarray(get("r")))
    p = np.full(3, math.nan) if p1 is None else np.asarray(p1, float)
    return {"mission": mission_id, "seed": int(seed), "candidate": candidate,
            "tf_h": float(get("tf_s")) / 3600.0,
            "fuel_kg": float(get("fuel_kg")), "status": str(get("status", "")), "converged": converged,
            "iterations": int(get("iterations", 0)), "audit_cruise_km": clr, "replay_miss_km": miss,
            "found": found(converged, audit), "mid_x": mid[0], "mid_y": mid[1], "mid_z": mid[2],
            "p1_x": p[0], "p1_y": p[1], "p1_z": p[2], "wall_s": float(wall_s),
            "formulation": str(get("formulation", "")), "shared_from_seed": -1}


def primary_row(selected: Any, p1: Sequence[float] | None = None) -> dict:
    """The row (:data:`RUN_UNITS`) of a seed's selected hop (:class:`hoplib.io.Trajectory`), candidate
    ``primary``."""
    meta = dict(selected.meta, r=selected.r)
    return candidate_row(meta, str(meta["mission"]), int(meta["seed"]), "primary", p1, 0.0)
