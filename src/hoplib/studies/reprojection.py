"""Re-projection pass (paper Sec. IV-A, the M06 26 m dip): one more SCP pass from each selected
solution, so that the nearest-facet half-spaces are recomputed from the final geometry, and the
exact minimum clearance of the trajectory before and after -- on the cruise nodes, and densely
between nodes along the Hermite interpolant the transcription implies (``samples`` points per
interval) -- on the optimization mesh and on a finer audit mesh of the same body.

A violation is a cruise clearance below d_safe - tol_slack_km (the SCP's own slack tolerance).
Units: km, s, kg in; clearances reported in m, fuel change in g.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hoplib.dynamics.tracker import reference_at, reference_from_solution
from hoplib.models.geometry import cruise_mask

__all__ = ["clearance_profile", "reproject", "REPROJ_UNITS"]


def clearance_profile(sol, shape, r0: np.ndarray, rf: np.ndarray, glide_radius_km: float,
                      samples: int = 10) -> dict:
    """Exact cruise clearance of ``sol`` (fields t, r, v, u, m) on ``shape``: node minimum and dense
    minimum (``samples`` Hermite points per interval), km; both over points farther than the glide
    radius (km) from r0 and rf (km)."""
    from hoplib.models.geometry import signed_clearance

    r = np.asarray(sol.r, float)
    cr = cruise_mask(r, r0, rf, glide_radius_km)
    node = signed_clearance(shape, r[cr]).min() if cr.any() else np.nan
    ref = reference_from_solution(sol)
    T = np.linspace(ref.t0_s, ref.tf_s, ref.n_intervals * int(samples) + 1)
    P = reference_at(ref, T)[:, :3]
    cp = cruise_mask(P, r0, rf, glide_radius_km)
    dense = signed_clearance(shape, P[cp]).min() if cp.any() else np.nan
    return {"node_km": float(node), "dense_km": float(dense)}


REPROJ_UNITS = {
    "mission": "", "seed": "", "tf_h": "h",
    "before_node_m": "m", "before_dense_m": "m", "before_audit_node_m": "m", "before_audit_dense_m": "m",
    "after_node_m": "m", "after_dense_m": "m", "after_audit_node_m": "m", "after_audit_dense_m": "m",
    "before_violation": "", "after_violation": "", "before_audit_violation": "", "after_audit_violation": "",
    "converged": "", "iterations": "1", "fuel_before_kg": "kg", "fuel_after_kg": "kg", "dfuel_g": "g",
    "max_shift_km": "km",
}


def reproject(traj, setup, job, trust_km: float, samples: int = 10) -> tuple[dict, object]:
    """One re-projection pass of ``traj`` (:class:`hoplib.studies.Trajectory`) for ``mission``
    (:class:`hoplib.models.body.Mission`) with the settings of ``job``
    (:class:`hoplib.studies.job.StudyJob`): SCP
    from the converged trajectory with trust radius ``trust_km`` (km, initial and maximum); clearances on
    ``shape`` and the finer ``audit_shape``.  Returns (row with :data:`REPROJ_UNITS` columns, the new
    HopSolution)."""
    from hoplib.scp import HopProblem, Reference, solve_hop

    spacecraft, scp_cfg, omega = job.spacecraft, job.scp, job.omega_rad_s
    mission, shape, audit_shape = setup.mission, setup.models.clearance, setup.models.audit_shape

    r0, rf = mission.origin.position, mission.target.position
    glide = float(scp_cfg.glide_radius_km)
    d_safe = float(scp_cfg.d_safe_km)
    tol = float(scp_cfg.tol_slack_km)
    cfg = dataclasses.replace(scp_cfg, trust_max_km=float(trust_km),
                              trust_min_km=min(float(scp_cfg.trust_min_km), float(trust_km)))
    prob = HopProblem.build((r0, mission.origin.normal, rf, mission.target.normal), traj.tf_s,
                            len(traj.r) - 1, spacecraft, omega, traj.mission_id, traj.seed)
    sol = solve_hop(prob, Reference(traj.r, None, np.log(traj.m), "reprojection", float(trust_km)),
                    setup.models, cfg)
    b = clearance_profile(traj, shape, r0, rf, glide, samples)
    ba = clearance_profile(traj, audit_shape, r0, rf, glide, samples)
    a = clearance_profile(sol, shape, r0, rf, glide, samples)
    aa = clearance_profile(sol, audit_shape, r0, rf, glide, samples)
    lim = d_safe - tol
    row = {
        "mission": traj.mission_id, "seed": traj.seed, "tf_h": traj.tf_s / 3600.0,
        "before_node_m": b["node_km"] * 1e3, "before_dense_m": b["dense_km"] * 1e3,
        "before_audit_node_m": ba["node_km"] * 1e3, "before_audit_dense_m": ba["dense_km"] * 1e3,
        "after_node_m": a["node_km"] * 1e3, "after_dense_m": a["dense_km"] * 1e3,
        "after_audit_node_m": aa["node_km"] * 1e3, "after_audit_dense_m": aa["dense_km"] * 1e3,
        "before_violation": bool(b["node_km"] < lim), "after_violation": bool(a["node_km"] < lim),
        "before_audit_violation": bool(ba["node_km"] < lim),
        "after_audit_violation": bool(aa["node_km"] < lim),
        "converged": bool(sol.converged), "iterations": int(sol.iterations),
        "fuel_before_kg": traj.fuel_kg, "fuel_after_kg": float(sol.fuel_kg),
        "dfuel_g": (float(sol.fuel_kg) - traj.fuel_kg) * 1e3,
        "max_shift_km": float(np.linalg.norm(np.asarray(sol.r) - traj.r, axis=1).max()),
    }
    return row, sol


def run_files(job, selected_files, trust_km: float, out) -> object:
    """Workflow step: re-projection pass (trust radius ``trust_km`` km) of every selected trajectory of the
    mission of ``job`` (:class:`hoplib.studies.job.StudyJob`), audited on the shape ``audit_path``; writes
    ``out``."""
    import pandas as pd

    from hoplib.io import write_parquet
    from hoplib.studies import read_trajectory

    setup = job.setup()
    rows = []
    for f in selected_files:
        row, _ = reproject(read_trajectory(f), setup, job, float(trust_km))
        rows.append(row)
    df = pd.DataFrame(rows, columns=list(REPROJ_UNITS))
    write_parquet(df, out, {"trust_km": float(trust_km), "audit_shape": str(job.audit_path),
                            "formulation": str(job.scp.formulation)}, REPROJ_UNITS)
    return df


def aggregate_files(files, out, tables_dir, paper: dict | None = None) -> dict:
    """Workflow step: results/reprojection.parquet and tables reprojection{,_summary}.{csv,md}."""
    from pathlib import Path

    from hoplib.io import write_parquet
    from hoplib.studies import comparison_table, concat_tables, write_table

    df, md = concat_tables(files)
    df = df.sort_values(["mission", "seed"]).reset_index(drop=True)
    summ = {
        "trajectories": int(len(df)),
        "violations_before": int(df["before_violation"].sum()),
        "violations_after": int(df["after_violation"].sum()),
        "min_node_before_m": float(df["before_node_m"].min()),
        "min_node_after_m": float(df["after_node_m"].min()),
        "min_dense_before_m": float(df["before_dense_m"].min()),
        "min_dense_after_m": float(df["after_dense_m"].min()),
        "audit_violations_before": int(df["before_audit_violation"].sum()),
        "audit_violations_after": int(df["after_audit_violation"].sum()),
        "audit_min_node_after_m": float(df["after_audit_node_m"].min()),
        "iterations_max": int(df["iterations"].max()), "dfuel_max_g": float(df["dfuel_g"].abs().max()),
        "all_converged": bool(df["converged"].all()),
    }
    write_parquet(df, out, {**md, "summary": summ}, REPROJ_UNITS)
    td = Path(tables_dir)
    write_table(df, td / "reprojection", title="Re-projection pass: exact clearance before/after (Sec. IV-A)")
    ref = dict((paper or {}).get("reprojection", {}))
    ref["min_node_before_m"] = ref.get("m06_dip_m", "")
    ref["iterations_max"] = ref.get("restore_iterations", "")
    write_table(comparison_table(summ, ref), td / "reprojection_summary",
                title="Re-projection beside the paper")
    return summ
