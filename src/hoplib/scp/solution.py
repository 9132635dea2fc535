"""The result of one hop: node histories, the SCP record and the audit."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["HopSolution"]


@dataclass
class HopSolution:
    """One hop: node histories (N+1 nodes) and the SCP record.

    t (N+1,) s; r (N+1,3) km; v (N+1,3) km/s; m (N+1,) kg; T (N+1,3) kN (kg km/s^2);
    u (N+1,3) km/s^2 (= T/m); sigma (N+1,) km/s^2 (thrust-acceleration bound, = |u| when tight);
    fuel_kg = m_wet - m_N; iterations; converged; status ("converged" | "solver_failed" |
    "unsafe" | "unflyable": the last iterate passed the convergence tests but not the clearance or
    glide-cone audit / the replay; out of iterations: "infeasible" | "cycling" | "stalled" | "residual" |
    "contracting", :mod:`hoplib.scp.stop`, with the reason in the last log record's "stop_reason");
    log: one dict per iteration (cost terms, max_nu, max_s (km),
    trust_km, dr_max_km, dr_rms_km, dr_mean_km, defect, solver_status, solve_s, total_s); tf_s;
    mission_id; seed; init ("bo" | "line"
    | ...); min_clearance_km: exact signed clearance minimum over all nodes (km; the end nodes sit on
    the surface, so this is ~0); min_clearance_cruise_km: the same over nodes farther than the glide
    radius from both sites;
    replay_miss_km / replay_vmiss_kms: terminal position / velocity error of an open-loop RK4
    replay (FOH u) of the thrust history on the gravity the SCP used (NaN if not computed);
    omega_rad_s, v_ex_kms: the dynamics constants used (for replays); formulation: "safe" | "paper";
    audit: the dense clearance audit on the audit shape and the exact-gravity replay of the final
    iterate (:class:`hoplib.scp.audit.Audit` fields: audit_min_nominal_cruise_km, ...,
    replay_miss_km, replay_vmiss_kms, audit_ok, audit_reason; empty when no iterate exists).
    """

    t: np.ndarray
    r: np.ndarray
    v: np.ndarray
    m: np.ndarray
    T: np.ndarray
    u: np.ndarray
    sigma: np.ndarray
    fuel_kg: float
    iterations: int
    converged: bool
    status: str
    log: list[dict] = field(default_factory=list)
    tf_s: float = float("nan")
    mission_id: str = ""
    seed: int | None = None
    init: str = ""
    min_clearance_km: float = float("nan")
    min_clearance_cruise_km: float = float("nan")
    replay_miss_km: float = float("nan")
    replay_vmiss_kms: float = float("nan")
    omega_rad_s: float = float("nan")
    v_ex_kms: float = float("nan")
    formulation: str = ""
    audit: dict = field(default_factory=dict)

    @property
    def z(self) -> np.ndarray:
        """(N+1,) log-mass ln(m / kg)."""
        return np.log(self.m)
