"""The trust-region rules of the SCP loop (:mod:`hoplib.scp.loop`): the defect-driven radius
(:func:`trust_update`) with the safe formulation's contraction cap (:func:`contraction_cap`), and the
SCvx ratio test (``scp.trust_rule: scvx``, :func:`ratio_update`) on the exact-penalty merit
:func:`nonlinear_merit` against the subproblem's linearized merit :func:`linear_merit`, with its
stationarity test :func:`merit_stationary`; the contraction rule's fuel-stationarity test
:func:`fuel_stationary`.  Radii and moves in km; merits in scaled units.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hoplib.scp.discretize import hermite_points
from hoplib.scp.linearize import SubproblemData
from hoplib.scp.settings import Formulation

#: merit decreases (scaled units: the fuel term is ln(m_wet / m_N)) below this are round-off of the
#: conic solves (interior-point tolerances 1e-8)
MERIT_EPS = 1e-7


def merit_stationary(rec: dict, f: Formulation) -> bool:
    """SCvx stationarity test of an accepted "scvx" step (``f.scvx_stop_rel`` > 0): the predicted merit
    decrease is non-negative (the reference met the subproblem's hard constraints: not a restoration
    step) and at most ``scvx_stop_rel`` x |merit of the reference|, with the virtual control and the
    slack below their tolerances, an "optimal" solve, and the iterate inside the glide cones of its own
    glide set within ``tol_slack_km`` (record "glide_violation_km", :func:`glide_violation`).  For
    fuel-optimal (bang-bang) hops the nodes can slide tens of metres along a near-flat merit; this ends
    the solve where the merit has stopped moving instead of where the nodes have.  The audit gate still
    judges the iterate."""
    rel = f.scvx_stop_rel
    if rel <= 0.0 or not rec.get("accepted") or rec.get("restoration") or rec.get("polish"):
        return False
    pred, ref = rec.get("predicted", math.nan), rec.get("merit_ref", math.nan)
    if not (math.isfinite(pred) and math.isfinite(ref)) or pred < -MERIT_EPS:
        return False
    _, tol_nu, tol_s = f.tol
    return bool(pred <= rel * abs(ref) and rec["max_nu"] < tol_nu and rec["max_s"] < tol_s
                and rec["solver_status"] == "optimal"
                and rec.get("glide_violation_km", math.inf) <= tol_s)


def fuel_stationary(rec: dict, prev: dict | None, f: Formulation) -> bool:
    """Fuel-stationarity test of a contraction-rule iterate ``rec`` (``f.tol_fuel_kg`` > 0) against the
    previous successful one ``prev`` (records of :meth:`hoplib.scp.loop.HopSolver.step`): its fuel
    (kg) within ``tol_fuel_kg`` of the previous iterate's, the same number of glide-set nodes, its
    largest node move at most ``tol_fuel_move_km`` (the linearization error of the dynamics, quadratic
    in the move, stays small: the open-loop replay of M01 at 3.0 h missed by 3.8 m when a solve was
    stopped after a 125 m move, 1.5 m after a 77 m one), the virtual control and slack below their
    tolerances and an "optimal" solve.  A fuel-optimal hop's nodes can slide along a flat valley of the
    fuel (a bang-bang switch, a coast arc) with a largest move that shrinks only linearly, and under an
    engaged contraction cap the moves only follow the cap down; this ends the solve where the fuel has
    stopped moving.  Without a cap the defect-driven radius is at least ``trust_min_km`` (0.5 km), so
    the subproblem found no hop cheaper by the tolerance within five times the move; under a cap the
    descent left is the one the cap truncates (slower than ``contraction_progress_kg`` per iteration,
    :func:`makes_progress`).  Not for polish passes; the audit gate still judges the iterate."""
    tol = f.tol_fuel_kg
    if tol <= 0.0 or prev is None or rec.get("polish") or rec.get("solver_status") != "optimal":
        return False
    fuel, fuel_prev = rec.get("fuel_kg", math.nan), prev.get("fuel_kg", math.nan)
    if not (math.isfinite(fuel) and math.isfinite(fuel_prev)):
        return False
    _, tol_nu, tol_s = f.tol
    return bool(abs(fuel - fuel_prev) <= tol and rec["n_glide"] == prev.get("n_glide")
                and rec["dr_max_km"] <= f.tol_fuel_move_km
                and rec["max_nu"] < tol_nu and rec["max_s"] < tol_s)


def trust_update(delta: float, defect: float, prev_defect: float, f: Formulation) -> float:
    """Next trust radius, km: shrink when the defect did not decrease, else grow; clipped."""
    _, t_min, t_max, shrink, grow = f.trust
    delta = delta * (shrink if defect >= prev_defect else grow)
    return min(max(delta, t_min), t_max)


def contraction_cap(cap: float, move: float, prev_move: float, iteration: int, f: Formulation) -> float:
    """Cap on the trust radius after an iterate with largest node move ``move`` km (the previous
    one's ``prev_move``): from iteration ``f.contraction_start`` on, the first move not below
    ``f.contraction_ratio`` times the previous one engages the cap at ``f.contraction_factor`` times
    the move; once engaged, every iteration multiplies min(cap, move) by that factor.  An iteration
    that oscillates (the defect-driven radius stays km wide while the nodes swing by tens of metres
    each iteration) then contracts geometrically to a fixed point, which the tests and the audit
    still have to pass."""
    if not f.contraction_start or iteration < f.contraction_start:
        return cap
    if math.isinf(cap) and move < f.contraction_ratio * prev_move:
        return cap
    return f.contraction_factor * min(cap, move)


def makes_progress(rec: dict, best_fuel_kg: float, f: Formulation) -> bool:
    """Whether a contraction-rule iterate ``rec`` descends (``f.contraction_progress_kg`` > 0): its fuel
    (kg) below the lowest of the earlier iterates (``best_fuel_kg``) by more than
    ``contraction_progress_kg``, with the virtual control and the slack below their tolerances.  Such an
    iterate does not engage the contraction cap, and releases it if engaged: a long descent (a trajectory
    that slides around a bump of the surface, one re-linearized half-space at a time, with node moves
    that do not shrink while the fuel falls by grams per iteration) is not an oscillation, and a cap that
    halves under it stops the descent short of the minimum.  Every release lowers the lowest fuel by
    more than the threshold, so the cap cannot be released and engaged for ever."""
    thr = f.contraction_progress_kg
    if thr <= 0.0 or rec.get("polish") or not math.isfinite(best_fuel_kg):
        return False
    _, tol_nu, tol_s = f.tol
    fuel = rec.get("fuel_kg", math.nan)
    return bool(math.isfinite(fuel) and fuel < best_fuel_kg - thr
                and rec["max_nu"] < tol_nu and rec["max_s"] < tol_s)


def ratio_update(delta: float, actual: float, predicted: float, f: Formulation,
                 step_km: float = math.inf) -> tuple[bool, float, float]:
    """SCvx ratio test of one step of largest node move ``step_km`` km taken in a trust radius
    ``delta`` km: (accepted?, next trust radius km, rho = actual / predicted merit decrease).
    Rejected when rho < rho0; accepted and shrunk when rho < rho1, kept when rho < rho2, else grown
    (x ``scvx_grow``); a shrink is ``scvx_shrink`` x min(delta, step_km) (a step inside the region
    would be found again in any region larger than itself); clipped to [scvx_trust_min_km,
    trust_max_km].  A predicted decrease within the merit's round-off (:data:`MERIT_EPS`) carries no
    information: the step is accepted, radius kept, unless the merit rose by more than that.  A
    negative one means the reference violates a hard constraint of the subproblem (a node that
    entered a glide region outside its cone): the step is a restoration step, accepted, radius kept."""
    r0, r1, r2 = f.scvx_rho
    shrink, grow, t_min = f.scvx_trust
    small = shrink * min(delta, step_km)
    if predicted < -MERIT_EPS:
        return True, delta, math.nan
    if predicted <= MERIT_EPS:
        return actual >= -MERIT_EPS, delta if actual >= -MERIT_EPS else max(t_min, small), math.nan
    rho = actual / predicted
    if rho < r0:
        return False, max(t_min, small), rho
    if rho < r1:
        new = small
    elif rho < r2:
        new = delta
    else:
        new = delta * grow
    return True, min(max(new, t_min), f.trust[2]), rho


def dynamics_residuals(d: SubproblemData, r: np.ndarray, v_hat: np.ndarray, u_hat: np.ndarray) -> np.ndarray:
    """(N,6) scaled residuals x_{k+1} - (Phi_k x_k + Gm_k u_k + Gp_k u_{k+1} + c_k) of a trajectory
    (r km, v and u scaled) in the FOH transcription linearized about that same trajectory (``d`` built
    at it): the true dynamics defect of the trajectory, gravity sampled along its own path."""
    X = np.hstack([r, v_hat])
    pred = (np.einsum("kij,kj->ki", d.Phi, X[:-1]) + np.einsum("kij,kj->ki", d.Gm, u_hat[:-1])
            + np.einsum("kij,kj->ki", d.Gp, u_hat[1:]) + d.c)
    return X[1:] - pred


def clearance_violation(d: SubproblemData) -> float:
    """Exact clearance violation, km: sum over the active clearance points of max(0, d_safe - phi(p)),
    phi the signed distance to the clearance shape at the points ``d`` was built at (``d.clear_p``;
    the model is exact there: phi(p) = grad . p - (clear_q - d_safe))."""
    on = d.clear_on
    lhs = np.einsum("ij,ij->i", d.clear_n[on], d.clear_p[on])
    return float(np.maximum(0.0, d.clear_q[on] - lhs).sum())


def clearance_violation_at(shape: Any, d: SubproblemData, r: np.ndarray, v_kms: np.ndarray, dt_s: float,
                           d_safe_km: float) -> float:
    """Exact clearance violation, km, of a trajectory (nodes r (N+1,3) km, v (N+1,3) km/s, step dt_s s)
    at the clearance points of the subproblem ``d`` (its nodes, and its interior fractions
    ``d.inner_tau`` of the trajectory's own cubic Hermite), active as in ``d``: sum of
    max(0, d_safe - phi) with phi the signed distance to ``shape``."""
    from hoplib.models.geometry import signed_clearance

    pts = r
    if d.m:
        pts = np.vstack([r, hermite_points(r, v_kms, dt_s, d.inner_tau).reshape(-1, 3)])
    phi = signed_clearance(shape, pts[d.clear_on])
    return float(np.maximum(0.0, d_safe_km - phi).sum())


def nonlinear_merit(d: SubproblemData, z_final: float, v_hat: np.ndarray, u_hat: np.ndarray,
                    f: Formulation, clearance_km: float | None = None) -> tuple[float, float, float]:
    """(merit, dynamics defect 1-norm, clearance violation km) of the trajectory ``d`` was built at:
    merit = -z_N + w_d sum_k ||defect_k||_1 + w_c clearance violation, (w_d, w_c) =
    ``f.scvx_weights`` (scaled units: the exact penalty of the transcription's equality and clearance
    constraints, whose linearization is :func:`linear_merit`); ``clearance_km``: the violation
    measured elsewhere (:func:`clearance_violation_at`; None: at ``d``'s own points).  The glide
    cones are hard constraints of the subproblem on the nodes of the reference's glide regions; a
    node that enters a region outside its cone makes the predicted decrease negative
    (:func:`ratio_update`: a restoration step).  Their violation is left out of the merit: the
    region a node belongs to changes discontinuously (a step of a metre can put a node 100 m outside
    its cone), which no trust region can resolve."""
    dyn = float(np.abs(dynamics_residuals(d, d.rbar, v_hat, u_hat)).sum())
    clr = clearance_violation(d) if clearance_km is None else float(clearance_km)
    w_d, w_c = f.scvx_weights
    return -float(z_final) + w_d * dyn + w_c * clr, dyn, clr


def linear_merit(x: dict, f: Formulation) -> float:
    """The linearized merit of a subproblem solution ``x`` (scaled): -z_N + w_d sum |nu| + w_c sum s
    (the virtual control and the clearance slack are the linear model's defect and violation)."""
    w_d, w_c = f.scvx_weights
    return -float(x["z"][-1]) + w_d * float(np.abs(x["nu"]).sum()) + w_c * float(np.sum(x["s"]))
