"""Independent audit of one hop: dense exact clearance on the audit shape (the finest model) of
the nominal path between the nodes and of the open-loop replay on exact gravity, and the replay's
terminal miss.

Nominal path: the cubic Hermite of the solution's nodes (r, v), ``audit_samples`` points per
interval.  Flown path: RK4 replay of the FOH thrust acceleration from the departure state
(``replay_substeps`` steps per interval) on the flight gravity, each step densified the same way.
Points farther than the glide radius from both sites ("cruise") must clear the audit shape by
d_safe - audit_margin; points inside the glide regions, before touchdown, must not be deeper than
audit_margin inside it.  Glide cones: every node within the glide radius of a site (by its own
position, whatever set of nodes carried the cones in the subproblem) must lie inside that site's cone
within ``audit_glide_tol_km``: cos(alpha) ||r_k - r_s|| - n_s . (r_k - r_s) <= tol
(:func:`glide_cone_violation`).  Lengths km, velocities km/s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from hoplib.scp.discretize import hermite_points
from hoplib.scp.problem import HopModels, HopProblem
from hoplib.scp.settings import Formulation

__all__ = ["Audit", "audit_path", "audit_hop", "glide_cone_violation"]


@dataclasses.dataclass(frozen=True)
class Audit:
    """Audit figures (km, km/s); NaN where a region holds no point.  ``ok`` with ``reason`` ("" when
    ok, else what failed)."""

    min_nominal_cruise_km: float
    min_nominal_glide_km: float
    min_flown_cruise_km: float
    min_flown_glide_km: float
    replay_miss_km: float
    replay_vmiss_kms: float
    ok: bool
    reason: str
    max_glide_violation_km: float = 0.0

    def record(self) -> dict[str, Any]:
        """Flat dict for the iteration log and the trajectory metadata."""
        return {f"audit_{k}" if not k.startswith("replay") else k: v
                for k, v in dataclasses.asdict(self).items()}


def _minima(shape: Any, P: np.ndarray, problem: HopProblem, glide_km: float) -> tuple[float, float]:
    """(min clearance over cruise points, min over glide-region points) of P (n,3) km."""
    from hoplib.models.geometry import signed_clearance

    clr = signed_clearance(shape, P)
    near = (np.linalg.norm(P - problem.r0, axis=1) <= glide_km) | (
        np.linalg.norm(P - problem.rf, axis=1) <= glide_km)
    cru = float(clr[~near].min()) if (~near).any() else math.nan
    gld = float(clr[near].min()) if near.any() else math.nan
    return cru, gld


def glide_cone_violation(r: np.ndarray, problem: HopProblem, glide_km: float, cos_alpha: float) -> float:
    """Largest glide-cone violation, km, of the nodes r (N+1,3) km within ``glide_km`` of a site: max of
    cos(alpha) ||r_k - r_s|| - n_s . (r_k - r_s) over them (0 when all are inside their cones; a node
    within the radius of both sites is judged against both)."""
    worst = 0.0
    for rs, ns in ((problem.r0, problem.n0), (problem.rf, problem.nf)):
        D = np.asarray(r, float) - rs
        dist = np.linalg.norm(D, axis=1)
        near = dist <= glide_km
        if near.any():
            worst = max(worst, float(np.max(cos_alpha * dist[near] - D[near] @ ns)))
    return worst


def audit_path(shape: Any, r: np.ndarray, v: np.ndarray, dt_s: float, samples: int) -> np.ndarray:
    """Dense points (n,3) km of a path with nodes r (K+1,3) km, v (K+1,3) km/s every dt_s s:
    the nodes and ``samples`` cubic-Hermite points per interval, the last node left out
    (touchdown)."""
    taus = np.arange(0, samples + 1) / (samples + 1.0)
    return hermite_points(r, v, dt_s, taus).reshape(-1, 3)


def audit_hop(sol: Any, problem: HopProblem, models: HopModels, f: Formulation) -> Audit:
    """Audit of a solution (``t`` (N+1,) s, ``r``, ``v`` (N+1,3) km, km/s, ``u`` (N+1,3) km/s^2,
    ``m`` (N+1,) kg) of ``problem``."""
    from hoplib.dynamics.propagation import Propagation, propagate

    shape = models.audit_shape
    nom = audit_path(shape, sol.r, sol.v, problem.dt_s, f.audit_samples)
    nc, ng = _minima(shape, nom[1:], problem, f.glide_radius_km)
    replay = Propagation(problem.omega_rad_s, problem.v_ex_kms, substeps=f.replay_substeps, dense=True)
    R, V, _ = propagate(sol.r[0], sol.v[0], sol.m[0], sol.t, sol.u, models.flight_gravity, replay)
    miss = float(np.linalg.norm(R[-1] - problem.rf))
    vmiss = float(np.linalg.norm(V[-1]))
    sub = max(1, f.audit_samples // f.replay_substeps)
    flown = audit_path(shape, R, V, problem.dt_s / f.replay_substeps, sub)
    fc, fg = _minima(shape, flown[1:], problem, f.glide_radius_km)
    floor_c = f.d_safe_km - f.audit_margin_km
    reasons = []
    if not (nc >= floor_c or math.isnan(nc)) or not (fc >= floor_c or math.isnan(fc)):
        reasons.append(f"cruise clearance {min(nc, fc) * 1e3:.1f} m < {floor_c * 1e3:.1f} m")
    if not (ng >= -f.audit_margin_km or math.isnan(ng)) or not (fg >= -f.audit_margin_km or math.isnan(fg)):
        reasons.append(f"glide path {min(ng, fg) * 1e3:.1f} m inside the surface")
    if miss > f.replay_tol_km or vmiss > f.replay_vtol_kms:
        reasons.append(f"replay miss {miss * 1e3:.1f} m, {vmiss * 1e6:.1f} mm/s")
    cone = glide_cone_violation(sol.r, problem, f.glide_radius_km, f.cos_alpha)
    if cone > f.audit_glide_tol_km:
        reasons.append(f"glide node {cone * 1e3:.1f} m outside its cone")
    return Audit(nc, ng, fc, fg, miss, vmiss, not reasons, "; ".join(reasons), cone)
