"""One solve written as a trajectory file: the node table with units and the run metadata beside it."""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from hoplib.config import Spacecraft
from hoplib.io import TRAJECTORY_UNITS, trajectory_frame, write_parquet
from hoplib.models.geometry import cruise_mask

__all__ = ["solution_metadata", "write_trajectory"]

log = logging.getLogger("hoplib.campaign")


# ------------------------------------------------------------------------------------- trajectories
def solution_metadata(
    sol: Any, mission: Any, spacecraft: Spacecraft, clearance: np.ndarray, cruise: np.ndarray
) -> dict:
    """Run metadata of one solve: fuel, iterations, status, Delta-V (m/s), clearances (km), iteration log;
    spacecraft: its wet mass kg and exhaust velocity (Isp s, g0 m/s^2)."""
    m_wet = float(spacecraft.m_wet_kg)
    v_ex_ms = float(spacecraft.isp_s) * float(spacecraft.g0_m_s2)
    m_f = float(np.asarray(sol.m)[-1])
    cl_cruise = clearance[cruise] if np.any(cruise) else clearance
    dv_scp = v_ex_ms * math.log(m_wet / m_f)
    dv_bal = 1000.0 * mission.dv_bal_kms
    return {
        "mission": mission.id,
        "pair": mission.pair,
        "origin": mission.origin.name,
        "target": mission.target.name,
        "origin_km": mission.origin.position,
        "target_km": mission.target.position,
        "d_km": mission.chord_km,
        "tf_s": float(sol.tf_s),
        "tf_h": float(sol.tf_s) / 3600.0,
        "seed": sol.seed,
        "init": sol.init,
        "fuel_kg": float(sol.fuel_kg),
        "m_final_kg": m_f,
        "iterations": int(sol.iterations),
        "converged": bool(sol.converged),
        "status": str(sol.status),
        "dv_scp_ms": dv_scp,
        "dv_bal_ms": dv_bal,
        "delta_pct": (dv_scp / dv_bal - 1.0) * 100.0,
        "min_clearance_km": float(np.min(cl_cruise)),
        "min_clearance_all_km": float(np.min(clearance)),
        "replay_miss_km": getattr(sol, "replay_miss_km", float("nan")),
        "replay_vmiss_kms": getattr(sol, "replay_vmiss_kms", float("nan")),
        "formulation": str(getattr(sol, "formulation", "")),
        **{k: v for k, v in (getattr(sol, "audit", None) or {}).items()},
        "log": [dict(rec) for rec in (sol.log or [])],
        "units": {
            "tf_s": "s",
            "tf_h": "h",
            "fuel_kg": "kg",
            "dv_scp_ms": "m/s",
            "dv_bal_ms": "m/s",
            "delta_pct": "%",
            "min_clearance_km": "km (cruise nodes)",
            "d_km": "km",
        },
    }


def write_trajectory(
    sol: Any,
    path: str | os.PathLike,
    mission: Any,
    spacecraft: Spacecraft,
    shape: Any,
    glide_radius_km: float,
    extra: Mapping[str, Any] | None = None,
) -> dict:
    """Write a HopSolution as a per-node Parquet table; exact signed clearance (km) per node; the
    iteration log and run metadata in the schema metadata.  Returns the metadata."""
    from hoplib.models.geometry import signed_clearance

    clearance = signed_clearance(shape, np.asarray(sol.r, float))
    cruise = cruise_mask(sol.r, mission.origin.position, mission.target.position, glide_radius_km)
    meta = solution_metadata(sol, mission, spacecraft, clearance, cruise)
    meta.update(dict(extra or {}))
    write_parquet(trajectory_frame(sol, clearance, cruise), path, meta, TRAJECTORY_UNITS)
    return meta
