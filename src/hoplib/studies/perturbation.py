"""Target perturbation (paper Sec. IV-D): the arrival target displaced in its tangent plane,

    r_f' = r_f + dr (b1 cos(theta) + b2 sin(theta)),  theta ~ U(0, 2 pi),

with {b1, b2} the target site's tangent basis, each re-optimized by a mini-SCP from the nominal
solution with the trust region held at ``trust_km`` (initial and maximum).  The first reference
(``first_reference``) is the nominal hop itself (the paper's protocol, "nominal") or the nominal hop
shifted toward the displaced target by the ballistic variation that moves its arrival by r_f' - r_f
("shifted", :func:`shifted_reference`): the first subproblem is then linearized about nodes within metres
of the answer, so its iterate can pass the 10 m position test, where from the nominal hop the first step
moves the arrival nodes by the whole offset and a second subproblem is needed to confirm it.  Reports
convergence, the fuel deviation from the nominal and whether the perturbed solution left the nominal corridor
(mid-arc distance above the basin threshold of :mod:`hoplib.studies.seeds`).

Randomness: theta for (mission, seed) from ``Generator(PCG64(SeedSequence(seed,
spawn_key=(mission_number, 1_000_003))))`` (a stream distinct from the Monte Carlo runs).
Units: km, s, kg; fuel deviations reported in g.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

import numpy as np

from hoplib.config import PerturbationSettings
from hoplib.dynamics.tracker import mission_number
from hoplib.mission.basins import DEFAULT_BASIN_KM, mid_arc
from hoplib.studies import run_failure

__all__ = ["tangent_offsets", "perturbation_angles", "shifted_reference", "perturb_solution",
           "summarize_perturbations", "PERTURB_UNITS", "SUMMARY_UNITS"]

_STREAM = 1_000_003


def perturbation_angles(mission_id: str, seed: int, n: int) -> np.ndarray:
    """(n,) angles theta ~ U(0, 2 pi), rad, reproducible from (mission, seed)."""
    if int(n) < 1:
        raise ValueError(f"n_targets must be >= 1, got {n}")
    ss = np.random.SeedSequence(int(seed), spawn_key=(mission_number(mission_id), _STREAM))
    return np.random.Generator(np.random.PCG64(ss)).uniform(0.0, 2.0 * math.pi, int(n))


def tangent_offsets(basis: np.ndarray, theta: np.ndarray, offset_km: float) -> np.ndarray:
    """(n,3) km offsets offset_km (b1 cos theta + b2 sin theta); basis (2,3) orthonormal rows."""
    B = np.asarray(basis, float)
    if B.shape != (2, 3):
        raise ValueError(f"basis must be (2, 3), got {B.shape}")
    if not np.allclose(B @ B.T, np.eye(2), atol=1e-9):
        raise ValueError("basis rows must be orthonormal")
    if not (np.isfinite(offset_km) and offset_km > 0):
        raise ValueError(f"offset_km must be > 0 (km), got {offset_km}")
    th = np.asarray(theta, float).reshape(-1)
    return offset_km * (np.cos(th)[:, None] * B[0] + np.sin(th)[:, None] * B[1])


def shifted_reference(r_km: np.ndarray, v_kms: np.ndarray, t_s: np.ndarray, shift_km: np.ndarray,
                      gravity_jacobian: np.ndarray, omega_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(r (N+1,3) km, v (N+1,3) km/s): the hop (nodes ``r_km``, velocities ``v_kms``, times ``t_s`` (N+1,) s)
    moved toward a target displaced by ``shift_km`` (3,) km, x_k + dx(t_k), dx = (dr, dv) the ballistic
    variation about the hop that leaves the origin in place and reaches the displaced target at t_N (a
    change of departure velocity only):
    dx' = A(t) dx, A = [[0, I], [J + omega^2 diag(1, 1, 0), 2 omega [[0, 1, 0], [-1, 0, 0], [0, 0, 0]]]]
    in the body frame rotating at ``omega_rad_s`` rad/s about +z, ``gravity_jacobian`` (N+1,3,3) 1/s^2 the
    gravity gradient at the nodes (averaged over each interval), transition matrices by exact
    exponentials per interval; dx(t_k) = Phi_[r,v]v(t_k) Phi_rv(t_N)^-1 shift."""
    from scipy.linalg import expm

    r = np.asarray(r_km, float)
    t = np.asarray(t_s, float)
    J = np.asarray(gravity_jacobian, float)
    w = float(omega_rad_s)
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 4], A[4, 3] = 2.0 * w, -2.0 * w
    phi = np.eye(6)
    xv = [phi[:, 3:6].copy()]
    for k in range(len(t) - 1):
        A[3:6, 0:3] = 0.5 * (J[k] + J[k + 1]) + np.diag([w * w, w * w, 0.0])
        phi = expm(A * (t[k + 1] - t[k])) @ phi
        xv.append(phi[:, 3:6].copy())
    dv0 = np.linalg.solve(xv[-1][0:3], np.asarray(shift_km, float).reshape(3))
    dx = np.einsum("kij,j->ki", np.array(xv), dv0)
    return r + dx[:, 0:3], np.asarray(v_kms, float) + dx[:, 3:6]


def perturb_solution(traj, setup, job, settings: PerturbationSettings,
                     basin_km: float = DEFAULT_BASIN_KM) -> list[dict]:
    """Re-optimize ``traj`` (a :class:`hoplib.studies.Trajectory`, its meta giving mission/seed) for
    ``n_targets`` displaced arrival targets of ``setup.mission`` (a :class:`hoplib.mission.setup.HopSetup`;
    each target moved in the site's tangent plane, then, in the safe formulation, back onto the
    clearance surface).

    job: :class:`hoplib.studies.job.StudyJob` (its spacecraft, scp and body slices); settings: the
    ``perturbation`` settings (n_targets; offset_km, trust_km in km; first_reference "nominal" | "shifted");
    basin_km km.
    Returns one dict per target: k, theta_rad, offset_km (realized), converged, status, iterations,
    fuel_kg, dfuel_g (perturbed - nominal), corridor_shift_km (mid-arc distance), corridor_change,
    min_clearance_m (cruise nodes, exact), first_move_m (the first iterate's largest node move, m: about the
    offset from the nominal reference, metres from the shifted one; at trust_km the nominal hop was not
    stationary for its own problem and the re-solve is still descending from it), error (empty; for a
    re-optimization that raised: status "error", the reason here and NaN results).
    """
    from hoplib.models.geometry import closest_points
    from hoplib.scp import HopProblem, Reference, solve_hop

    mission = setup.mission
    spacecraft, omega = job.spacecraft, job.omega_rad_s
    trust_km = float(settings.trust_km)
    mid = traj.mission_id
    seed = traj.seed
    theta = perturbation_angles(mid, seed, int(settings.n_targets))
    offs = tangent_offsets(mission.target.basis, theta, float(settings.offset_km))
    cfg = dataclasses.replace(job.scp, trust_max_km=float(trust_km),
                              trust_min_km=min(float(job.scp.trust_min_km), float(trust_km)))
    nominal_mid = mid_arc(traj.r)
    jac = np.asarray(setup.models.gravity.field(traj.r)[1]) if settings.first_reference == "shifted" else None
    rows = []
    for k, (th, d) in enumerate(zip(theta, offs, strict=True)):
        row = {"mission": mid, "seed": int(seed), "k": k, "theta_rad": float(th),
               "offset_km": float(np.linalg.norm(d)), "first_reference": str(settings.first_reference)}
        try:
            rf = mission.target.position + d
            if setup.formulation == "safe":
                rf = closest_points(setup.models.clearance, rf[None])[0][0]
            sites = (mission.origin.position, mission.origin.normal, rf, mission.target.normal)
            prob = HopProblem.build(sites, traj.tf_s, len(traj.r) - 1, spacecraft, omega, mid, seed)
            r_ref, v_ref = (traj.r, None) if settings.first_reference == "nominal" else shifted_reference(
                traj.r, traj.v, traj.t, rf - mission.target.position, jac, omega)
            sol = solve_hop(prob, Reference(r_ref, v_ref, np.log(traj.m), "perturbation", float(trust_km)),
                            setup.models, cfg)
        except Exception as exc:  # one failed re-optimization is a row with its reason, not a lost job
            rows.append({**row, **_FAILED, "error": run_failure(exc)})
            continue
        shift = float(np.linalg.norm(mid_arc(sol.r) - nominal_mid))
        row.update({
            "converged": bool(sol.converged),
            "status": str(sol.status),
            "iterations": int(sol.iterations), "fuel_kg": float(sol.fuel_kg),
            "dfuel_g": (float(sol.fuel_kg) - traj.fuel_kg) * 1e3,
            "corridor_shift_km": shift, "corridor_change": bool(shift > basin_km),
            "min_clearance_m": float(sol.min_clearance_cruise_km) * 1e3, "error": "",
            "audit_min_clearance_m": float(sol.audit.get("audit_min_flown_cruise_km", float("nan"))) * 1e3,
            "formulation": str(sol.formulation),
            "first_move_m": float(sol.log[0].get("dr_max_km", math.nan)) * 1e3 if sol.log else math.nan,
        })
        rows.append(row)
    return rows


#: the columns of a re-optimization that raised (its reason goes to ``error``)
_FAILED = {"converged": False, "status": "error", "iterations": 0, "fuel_kg": float("nan"),
           "dfuel_g": float("nan"), "corridor_shift_km": float("nan"), "corridor_change": False,
           "min_clearance_m": float("nan"), "audit_min_clearance_m": float("nan"), "formulation": "",
           "first_move_m": float("nan")}


PERTURB_UNITS = {"mission": "", "seed": "", "k": "1", "theta_rad": "rad", "offset_km": "km", "converged": "",
                 "status": "", "iterations": "1", "fuel_kg": "kg", "dfuel_g": "g", "corridor_shift_km": "km",
                 "corridor_change": "", "min_clearance_m": "m", "error": "",
                 "audit_min_clearance_m": "m (dense flown, audit shape)", "formulation": "",
                 "first_move_m": "m (largest node move of the first iteration)",
                 "first_reference": "(perturbation.first_reference: shifted | nominal, the paper's protocol)"}

SUMMARY_UNITS = {"mission": "", "seed": "", "targets": "1", "converged": "1", "iterations_mean": "1",
                 "dfuel_max_g": "g", "dfuel_mean_g": "g", "corridor_changes": "1",
                 "corridor_shift_max_km": "km", "min_clearance_m": "m", "failed": "1"}


def summarize_perturbations(df) -> Any:
    """One row per (mission, seed): targets, converged count, mean iterations, max and mean |dfuel|
    (g, over converged targets), corridor changes, largest mid-arc shift (km), min clearance (m), and the
    re-optimizations that raised (status "error")."""
    import pandas as pd

    out = []
    for (m, s), g in df.groupby(["mission", "seed"], sort=True):
        ok = g[g["converged"]]
        a = ok["dfuel_g"].abs()
        out.append({
            "mission": m, "seed": int(s), "targets": len(g), "converged": int(g["converged"].sum()),
            "iterations_mean": float(g.loc[g["status"] != "error", "iterations"].mean()),
            "dfuel_max_g": float(a.max()) if len(a) else float("nan"),
            "dfuel_mean_g": float(a.mean()) if len(a) else float("nan"),
            "corridor_changes": int(g["corridor_change"].sum()),
            "corridor_shift_max_km": float(g["corridor_shift_km"].max()),
            "min_clearance_m": float(g["min_clearance_m"].min()),
            "failed": int((g["status"] == "error").sum()),
        })
    return pd.DataFrame(out, columns=list(SUMMARY_UNITS))


def run_file(job, selected_files, settings: PerturbationSettings, out) -> object:
    """Workflow step: the perturbation study (``settings``, config ``perturbation``) of the selected
    trajectories ``selected_files`` (a path or a list: the seeds of the mission of ``job``, a
    :class:`hoplib.studies.job.StudyJob`), in one process on one set-up; writes the per-target table ``out``
    (one row per (seed, target))."""
    import pandas as pd

    from hoplib.io import write_parquet
    from hoplib.studies import read_trajectory

    files = [selected_files] if isinstance(selected_files, str | os.PathLike) else list(selected_files)
    setup = job.setup()
    rows, nominal = [], {}
    for f in files:
        tr = read_trajectory(f)
        rows += perturb_solution(tr, setup, job, settings)
        nominal[str(tr.seed)] = tr.fuel_kg
    df = pd.DataFrame(rows, columns=list(PERTURB_UNITS))
    meta = {"settings": dataclasses.asdict(settings), "nominal_fuel_kg": nominal}
    write_parquet(df, out, meta, PERTURB_UNITS)
    return df


def aggregate_files(files, out, out_runs, tables_dir, paper: dict | None = None) -> dict:
    """Workflow step: results/perturbation.parquet (one row per (mission, seed)), every re-optimization in
    ``out_runs``, tables perturbation{,_summary}.{csv,md} beside the paper."""
    from pathlib import Path

    from hoplib.io import write_parquet
    from hoplib.studies import comparison_table, concat_tables, write_table

    runs, _ = concat_tables(files)
    per = summarize_perturbations(runs)
    pm = per.groupby("mission")["dfuel_max_g"].max()
    summ = {
        "reoptimizations": int(len(runs)), "all_converge": bool(runs["converged"].all()),
        "converged": int(runs["converged"].sum()),
        "mean_max_fuel_dev_g": float(pm.mean()), "worst_fuel_dev_g": float(pm.max()),
        "corridor_changes": int(runs["corridor_change"].sum()),
        "min_clearance_m": float(runs["min_clearance_m"].min()),
        "failed": int((runs["status"] == "error").sum()),
    }
    write_parquet(per, out, {"summary": summ}, SUMMARY_UNITS)
    write_parquet(runs, out_runs, {"summary": summ}, PERTURB_UNITS)
    td = Path(tables_dir)
    made_by = "; ".join(f"{col}: {', '.join(sorted({str(v) for v in runs[col] if str(v)}))}"
                        for col in ("formulation", "first_reference") if col in runs)
    made_by = made_by or "protocol not recorded"
    write_table(per, td / "perturbation",
                title=f"Target perturbation per (mission, seed) (Sec. IV-D; {made_by})")
    write_table(comparison_table(summ, (paper or {}).get("perturbation", {})), td / "perturbation_summary",
                title="Target perturbation beside the paper")
    return summ
