"""The SCP loop (paper Sec. III-B): an explicit state, one :func:`step` per iteration returning its
record, and the convergence and trust-region rules as small named functions.

Trust-region rule: delta is multiplied by ``trust_shrink`` when the nonlinear dynamics defect did
not decrease, by ``trust_grow`` otherwise, and clipped to [trust_min, trust_max].  Formulation
"safe" also caps the radius once the largest node move stops shrinking (:func:`contraction_cap`).  The defect
(:func:`dynamics_defect`) is the largest per-interval residual the true gravity leaves in the
transcription, in the virtual-control norm.  Position test: the largest node move
max_k ||r_k - rbar_k|| (km; formulation "safe"), or the paper's ||R - Rbar||_F / N ("paper", which
lets the RMS node move reach sqrt(N) times the tolerance).

Trust rule "scvx" (``scp.trust_rule``, safe formulation only): the SCvx ratio test
(:meth:`HopSolver.step_scvx`, :func:`ratio_update`) on the exact-penalty merit
:func:`nonlinear_merit` against the subproblem's linearized merit :func:`linear_merit`; a rejected
step leaves the reference where it was and shrinks the radius.  These rules and the merits live in
:mod:`hoplib.scp.trust` and are importable from here.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hoplib.config import SCPSettings
from hoplib.scp.audit import Audit, audit_hop
from hoplib.scp.discretize import hermite_midpoints, hermite_points
from hoplib.scp.families import Family, families
from hoplib.scp.linearize import SubproblemData, build_data, glide_masks
from hoplib.scp.problem import HopModels, HopProblem, Reference
from hoplib.scp.settings import Formulation
from hoplib.scp.solution import HopSolution
from hoplib.scp.stop import stop_status
from hoplib.scp.subproblem import STATUS_OK, solve_conic
from hoplib.scp.trust import (
    MERIT_EPS,
    clearance_violation,
    clearance_violation_at,
    contraction_cap,
    dynamics_residuals,
    fuel_stationary,
    linear_merit,
    makes_progress,
    merit_stationary,
    nonlinear_merit,
    ratio_update,
    trust_update,
)

_log = logging.getLogger("hoplib.scp")

__all__ = ["SCPState", "HopSolver", "solve_hop", "dynamics_defect", "node_move", "trust_update",
           "passes_tests", "contraction_cap", "ratio_update", "nonlinear_merit", "dynamics_residuals",
           "clearance_violation", "clearance_violation_at", "active_taus", "linear_merit", "MERIT_EPS",
           "merit_stationary", "fuel_stationary", "makes_progress", "glide_violation", "reach_masks",
           "band_masks", "with_glide_set"]


@dataclasses.dataclass
class SCPState:
    """Loop state: the reference (rbar, vbar km/s, zbar and its gravity samples), trust radius
    delta km, the last defect, the contraction cap on the trust radius km and the last largest node
    move km (:func:`contraction_cap`), the iterate count and the best (last successful) iterate in scaled
    units (dict r, v, u, sigma, z) with its audit (None until audited).  Trust rule "scvx": the
    subproblem data about the reference (data) and the reference's merit (merit, scaled units; NaN
    while the reference is not an iterate); kept_taus (N,): per interval the fraction of a kept
    clearance point (NaN: none; ``keep_active_points``); infeasible_km: the largest trust radius km at
    which a subproblem about the current reference was infeasible (0: none); last: the record of the last
    successful contraction-rule iterate (:func:`fuel_stationary`); best_fuel_kg: the lowest fuel kg of
    its iterates within the virtual-control and slack tolerances (:func:`makes_progress`)."""

    ref: dict
    delta: float
    prev_defect: float = math.inf
    move_cap: float = math.inf
    prev_move: float = math.inf
    iteration: int = 0
    best: dict | None = None
    audit: Audit | None = None
    data: SubproblemData | None = None
    merit: float = math.nan
    kept_taus: np.ndarray | None = None
    infeasible_km: float = 0.0
    glide_held: tuple | None = None
    last: dict | None = None
    best_fuel_kg: float = math.inf


# ------------------------------------------------------------------------------------ rules
def node_move(R: np.ndarray, rbar: np.ndarray) -> dict[str, float]:
    """Node moves of an iterate, km: max_k |dr_k| ("dr_max_km", at node "dr_argmax"), sqrt(mean_k |dr_k|^2)
    ("dr_rms_km") and the paper's ||dR||_F / N ("dr_mean_km")."""
    dr = np.linalg.norm(R - rbar, axis=1)
    n = len(R) - 1
    return {"dr_max_km": float(dr.max()), "dr_argmax": int(np.argmax(dr)),
            "dr_rms_km": float(math.sqrt(np.mean(dr**2))),
            "dr_mean_km": float(np.linalg.norm(R - rbar) / n)}


def passes_tests(rec: dict, f: Formulation) -> bool:
    """Convergence tests of one iterate: position (by ``f.position_test``), virtual control and
    slack below their tolerances, and an "optimal" solve."""
    tol_r, tol_nu, tol_s = f.tol
    move = rec["dr_max_km"] if f.position_test == "max_node" else rec["dr_mean_km"]
    return bool(move < tol_r and rec["max_nu"] < tol_nu and rec["max_s"] < tol_s
                and rec["solver_status"] == "optimal")


def glide_violation(d: SubproblemData, cos_alpha: float) -> float:
    """Largest glide-cone violation, km, of the trajectory ``d`` was built at on the nodes of ``d``'s glide
    sets: max over them of cos(alpha) ||r_k - r_s|| - n_s . (r_k - r_s) (0 when all are inside)."""
    worst = 0.0
    for mask, rs, ns in ((d.glide0, d.r0, d.n0), (d.glidef, d.rf, d.nf)):
        D = d.rbar[mask] - rs
        if len(D):
            worst = max(worst, float(np.max(cos_alpha * np.linalg.norm(D, axis=1) - D @ ns)))
    return worst


def reach_masks(rbar: np.ndarray, p: HopProblem, f: Formulation, radius_km: float) -> tuple:
    """Glide membership "reach": (origin, target) (N+1,) bool masks of the nodes of ``rbar`` (km) that a
    step of trust radius ``radius_km`` can bring into a glide region, those within glide_radius_km +
    min(radius_km, ``f.glide_reach_km``) of the site.  The set shrinks with the radius, to the nodes
    within the region (plus ``tol_position_km``-sized steps) at convergence."""
    return glide_masks(rbar, p, f.glide_radius_km + min(float(radius_km), f.glide_reach_km))


def band_masks(rbar: np.ndarray, p: HopProblem, f: Formulation, prev: tuple | None) -> tuple:
    """Glide membership "band" (a hysteresis band): (origin, target) (N+1,) bool masks of the nodes of
    ``rbar`` (km) within glide_radius_km of the site, and of those in ``prev`` (the previous subproblem's
    set; None: none) still within glide_radius_km + ``f.glide_band_km``.  A node on the radius's edge
    then does not flip in and out of the set from one iterate to the next."""
    g0, gf = glide_masks(rbar, p, f.glide_radius_km)
    if prev is None:
        return g0, gf
    s0, sf = glide_masks(rbar, p, f.glide_radius_km + f.glide_band_km)
    return g0 | (prev[0] & s0), gf | (prev[1] & sf)


def with_glide_set(d: SubproblemData, held: tuple[np.ndarray, np.ndarray]) -> SubproblemData:
    """``d`` with the glide cones on the node masks ``held`` (origin, target), end nodes always held.  The
    clearance constraints are left as they are: valid when ``held`` contains the nodes of ``d.rbar``
    within the glide radius (a held node outside it keeps its clearance constraint)."""
    g0, gf = held[0].copy(), held[1].copy()
    g0[0] = True
    gf[-1] = True
    return dataclasses.replace(d, glide0=g0, glidef=gf)


def active_taus(d: SubproblemData, x: dict, kept: np.ndarray | None, band_km: float) -> np.ndarray:
    """(N,) kept clearance fractions after a subproblem solution ``x`` (scaled) of ``d`` (built with
    ``keep_active_points``: the adaptive point in column ``d.m - 2``, the kept slot in ``d.m - 1``): an
    interval's adaptive point whose linearized constraint is active and within ``band_km`` of binding
    replaces the interval's kept fraction; the others keep theirs (NaN: none)."""
    N = d.n
    out = np.full(N, np.nan) if kept is None else np.asarray(kept, float).copy()
    col = d.m - 2
    k = np.arange(N)
    p = N + 1 + k * d.m + col
    pos = (np.einsum("kij,kj->ki", d.Pi[k, col][:, :, 0:3], x["r"][:-1])
           + np.einsum("kij,kj->ki", d.Pi[k, col][:, :, 3:6], x["v"][:-1])
           + np.einsum("kij,kj->ki", d.Gmi[k, col], x["u"][:-1])
           + np.einsum("kij,kj->ki", d.Gpi[k, col], x["u"][1:]) + d.ci[k, col])
    margin = np.einsum("ki,ki->k", d.clear_n[p], pos) + x["s"][p] - d.clear_q[p]
    hit = d.clear_on[p] & (margin <= band_km)
    out[hit] = d.inner_tau[hit, col]
    return out


def dynamics_defect(d: SubproblemData, r_new: np.ndarray, mid_new: np.ndarray, g_nodes_hat: np.ndarray,
                    g_mid_hat: np.ndarray) -> float:
    """Nonlinear dynamics defect of a subproblem solution (scaled units, the nu norm): the gravity
    model error dg = g(p) - f_k - J_k p at the solution's nodes and midpoints (true gravity there
    g_nodes_hat, g_mid_hat in u_max units), Simpson-averaged over the interval and mapped through the
    interval's constant-input response: defect = max_k |(Gm_k + Gp_k) dg_k|."""
    J = d.J_hat
    d0 = g_nodes_hat[:-1] - d.f0 - np.einsum("kij,kj->ki", J, r_new[:-1])
    dm = g_mid_hat - d.fm - np.einsum("kij,kj->ki", J, mid_new)
    d1 = g_nodes_hat[1:] - d.f1 - np.einsum("kij,kj->ki", J, r_new[1:])
    dg = (d0 + 4.0 * dm + d1) / 6.0
    dx = np.einsum("kij,kj->ki", d.Gm + d.Gp, dg)
    return float(np.linalg.norm(dx, axis=1).max())


_NAN_FIELDS = ("fuel", "virtual", "slack", "objective", "max_nu", "max_s", "dr_mean_km", "dr_max_km",
               "dr_rms_km", "defect", "fuel_kg")


class HopSolver:
    """SCP for one :class:`HopProblem` on ``models`` with the resolved formulation ``f``.
    solver_opts: settings of the formulation's conic solver (``f.conic_solver``; Clarabel's e.g.
    ``tol_gap_abs``, ``max_iter``); observer: called with every subproblem's data before its solve
    (benchmarks collect them), or None."""

    def __init__(self, problem: HopProblem, models: HopModels, f: Formulation,
                 solver_opts: dict | None = None,
                 observer: Callable[[SubproblemData], None] | None = None) -> None:
        self.problem = problem
        self.models = models
        self.f = f
        self.solver_opts = dict(solver_opts or {})
        self.observer = observer
        self.families: list[Family] = families(f.cos_alpha, f.pointing_cos)

    # -- reference handling --------------------------------------------------------------------
    def sample(self, r: np.ndarray, v_kms: np.ndarray) -> dict:
        """Gravity at the nodes and the Hermite midpoints of (r km, v km/s), and at the Hermite
        quarter points when the formulation's gravity model is the quartic: one field call."""
        n1, n = len(r), len(r) - 1
        mid = hermite_midpoints(r, v_kms, self.problem.dt_s)
        pts = [r, mid]
        if self.f.gravity_points == 5:
            q = hermite_points(r, v_kms, self.problem.dt_s, np.array([0.25, 0.75]))
            pts.append(q.reshape(-1, 3))
        g_all, J_all = self.models.gravity.field(np.vstack(pts))
        out = {"rbar": r, "vbar": v_kms, "mid": mid, "g_nodes": np.asarray(g_all[:n1]),
               "g_mid": np.asarray(g_all[n1:n1 + n]), "J_mid": np.asarray(J_all[n1:n1 + n])}
        if self.f.gravity_points == 5:
            out.update(q_pts=q, g_q=np.asarray(g_all[n1 + n:]).reshape(n, 2, 3))
        return out

    def initial_state(self, ref: Reference) -> SCPState:
        """State from the first reference (its N must be the problem's)."""
        p = self.problem
        r = np.asarray(ref.r, float).copy()
        if len(r) != p.n_intervals + 1:
            raise ValueError(f"r_ref has {len(r)} nodes, the problem has N+1 = {p.n_intervals + 1}")
        if ref.z is None:
            zbar = np.linspace(0.0, p.zdry, p.n_intervals + 1)
        else:
            zbar = np.asarray(ref.z, float).reshape(-1) - math.log(p.m_wet_kg)
        v = np.asarray(ref.v, float) if ref.v is not None else np.gradient(r, p.t_nodes, axis=0)
        st = self.sample(r, v)
        st["zbar"] = zbar
        delta = float(ref.trust_init_km if ref.trust_init_km is not None else self.f.trust[0])
        return SCPState(ref=st, delta=delta)

    # -- one iteration -------------------------------------------------------------------------
    def step(self, state: SCPState, polish: bool = False,
             grow_first: bool = False) -> tuple[dict, bool | None]:
        """One SCP iteration from ``state`` (updated in place): returns (record, passes the
        convergence tests?) with None for a failed solve (and False for a step the "scvx" ratio test
        rejected)."""
        if self.f.trust_rule == "scvx":
            return self.step_scvx(state, polish)
        t_it = time.perf_counter()
        p, f = self.problem, self.f
        state.iteration += 1
        radius = min(state.delta, state.move_cap)
        d = build_data(p, f, state.ref, self.models.clearance, radius, state.kept_taus,
                       self._held(state, radius))
        if self.observer is not None:
            self.observer(d)
        status, solve_s, x = solve_conic(f.conic_solver, self.families, d, f.weights, self.solver_opts)
        rec: dict[str, Any] = {"iteration": state.iteration, "trust_km": radius, "solver_status": status,
                               "solve_s": solve_s, "n_glide": int((~d.cruise).sum()),
                               "n_clearance": int(d.clear_on.sum()), "polish": polish,
                               "solver_fallback": bool(x is not None and x.get("solver_fallback", False))}
        if status not in STATUS_OK or x is None:
            rec.update({k: math.nan for k in _NAN_FIELDS}, total_s=time.perf_counter() - t_it)
            if math.isfinite(state.move_cap):
                # the contraction cap made the subproblem infeasible (e.g. a node that entered a glide
                # region outside its cone): release it a step ("step") or whole ("full"), the reference
                # stays
                state.move_cap = (math.inf if f.contraction_release == "full"
                                  else state.move_cap / f.contraction_factor)
            else:
                state.delta = max(f.trust[1], state.delta * f.trust[3])
            return rec, None
        R, NU, SL, Zv = x["r"], x["nu"], x["s"], x["z"]
        rec.update(node_move(R, state.ref["rbar"]))
        new = self.sample(R.copy(), x["v"] * (1.0 / p.t0_s))
        defect = dynamics_defect(d, R, new["mid"], new["g_nodes"] / p.a0_kms2, new["g_mid"] / p.a0_kms2)
        rec.update(fuel=float(-Zv[-1]), virtual=float(np.abs(NU).sum()), slack=float(SL.sum()),
                   objective=float(x["objective"]), max_nu=float(np.linalg.norm(NU, axis=1).max()),
                   max_s=float(np.max(SL)), defect=defect,
                   fuel_kg=float(p.m_wet_kg * (1.0 - math.exp(Zv[-1]))))
        state.best = {k: x[k].copy() for k in ("r", "v", "u", "sigma", "z")}
        state.audit = None
        new["zbar"] = Zv.copy()
        state.ref = new
        if f.keep_active_points:
            state.kept_taus = active_taus(d, x, state.kept_taus, f.tol[0])
        if state.iteration > 1 or grow_first:
            state.delta = trust_update(state.delta, defect, state.prev_defect, f)
        else:
            state.delta = min(max(state.delta, f.trust[1]), f.trust[2])
        state.prev_defect = defect
        if not polish:
            if makes_progress(rec, state.best_fuel_kg, f):
                state.move_cap = math.inf
            else:
                state.move_cap = contraction_cap(state.move_cap, rec["dr_max_km"], state.prev_move,
                                                 state.iteration, f)
            state.prev_move = rec["dr_max_km"]
        rec["total_s"] = time.perf_counter() - t_it
        rec["fuel_stationary"] = fuel_stationary(rec, state.last, f)
        if rec["max_nu"] < f.tol[1] and rec["max_s"] < f.tol[2]:
            state.best_fuel_kg = min(state.best_fuel_kg, rec["fuel_kg"])
        state.last = rec
        return rec, bool(passes_tests(rec, f) or rec["fuel_stationary"])

    def step_scvx(self, state: SCPState, polish: bool = False) -> tuple[dict, bool | None]:
        """One iteration of the "scvx" trust rule: solve the subproblem about the reference, build the
        data about the candidate (the next subproblem's, if accepted) and judge the step by the ratio of
        the actual decrease of :func:`nonlinear_merit` to the decrease the subproblem predicted (its own
        objective, the linearized merit).  A rejected step leaves the reference, best iterate and data
        where they were and shrinks the radius (:func:`ratio_update`).  The first step from a reference
        that is not an iterate, and a polish pass, are accepted without the test."""
        t_it = time.perf_counter()
        p, f = self.problem, self.f
        state.iteration += 1
        radius = state.delta
        if state.data is None:
            if f.glide_membership != "position":
                state.glide_held = glide_masks(state.ref["rbar"], p, f.glide_radius_km)
            state.data = build_data(p, f, state.ref, self.models.clearance, radius, state.kept_taus,
                                    state.glide_held)
        d = dataclasses.replace(state.data, delta=radius)
        if f.glide_membership == "reach":
            d = with_glide_set(d, reach_masks(d.rbar, p, f, radius))
        if self.observer is not None:
            self.observer(d)
        status, solve_s, x = solve_conic(f.conic_solver, self.families, d, f.scvx_weights, self.solver_opts)
        rec: dict[str, Any] = {"iteration": state.iteration, "trust_km": radius, "solver_status": status,
                               "solve_s": solve_s, "n_glide": int((~d.cruise).sum()),
                               "n_clearance": int(d.clear_on.sum()), "polish": polish, "accepted": False}
        if status not in STATUS_OK or x is None:
            rec.update({k: math.nan for k in _NAN_FIELDS}, total_s=time.perf_counter() - t_it)
            if status.startswith("infeasible"):
                state.infeasible_km = max(state.infeasible_km, radius)
            state.delta = self._failed_radius(status, radius)
            return rec, None
        new, d_new, kept = self._candidate(d, x, state.kept_taus, radius, state.iteration)
        # judged on the subproblem's own clearance points (those its prediction is about); the accepted
        # candidate's merit as the next reference is on the points re-found about it
        clr_d = clearance_violation_at(self.models.clearance, d, x["r"], new["vbar"], p.dt_s, f.d_safe_km)
        merit, dyn, clr = nonlinear_merit(d_new, x["z"][-1], x["v"], x["u"], f, clr_d)
        merit_next = nonlinear_merit(d_new, x["z"][-1], x["v"], x["u"], f)[0]
        first = not math.isfinite(state.merit)
        actual, predicted = state.merit - merit, state.merit - linear_merit(x, f)
        # a step in the smallest region known to be feasible cannot be refined by shrinking it: the
        # reference violates a hard constraint (a glide cone) that only this step restores
        floor = radius <= f.scvx_trust[1] * state.infeasible_km
        if first or polish:
            accept, delta, rho = True, min(max(radius, f.scvx_trust[2]), f.trust[2]), math.nan
        else:
            accept, delta, rho = ratio_update(radius, actual, predicted, f, float(
                np.linalg.norm(x["r"] - d.rbar, axis=1).max()))
            if not accept and floor:
                accept, delta = True, radius
        self._record(rec, d, x, new)
        rec.update(merit=merit, merit_next=merit_next, merit_ref=state.merit, predicted=predicted,
                   actual=actual, rho=rho,
                   defect_l1=dyn, clearance_violation_km=clr, accepted=accept, restoration=bool(
                       accept and not first and not polish and not rho >= f.scvx_rho[0]))
        state.delta = delta
        if accept:
            state.best = {k: x[k].copy() for k in ("r", "v", "u", "sigma", "z")}
            state.audit = None
            state.ref, state.data, state.merit, state.kept_taus = new, d_new, merit_next, kept
            state.infeasible_km = 0.0
        rec["total_s"] = time.perf_counter() - t_it
        rec["glide_violation_km"] = glide_violation(d_new, f.cos_alpha)
        rec["stationary"] = merit_stationary(rec, f)
        return rec, (bool(passes_tests(rec, f) or rec["stationary"]) if accept else False)

    def _held(self, state: SCPState, radius: float) -> tuple[np.ndarray, np.ndarray] | None:
        """"contraction" rule: the (origin, target) node masks that carry the glide cones in the
        subproblem about ``state.ref`` of trust radius ``radius`` km (``f.glide_membership``; None: by
        position, the default).  "entered" accumulates the reference's by-position sets over the
        iterates (every reference of this rule is an iterate), "frozen" keeps the first one's, "band"
        keeps a node of the previous subproblem's set within the band (:func:`band_masks`; from iteration
        ``f.glide_band_start`` on, by position before)."""
        f, p = self.f, self.problem
        if f.glide_membership == "position":
            return None
        if f.glide_membership == "reach":
            return reach_masks(state.ref["rbar"], p, f, radius)
        if f.glide_membership == "band":
            prev = state.glide_held if state.iteration >= f.glide_band_start else None
            state.glide_held = band_masks(state.ref["rbar"], p, f, prev)
            return state.glide_held
        g0, gf = glide_masks(state.ref["rbar"], p, f.glide_radius_km)
        if state.glide_held is None:
            state.glide_held = (g0, gf)
        elif f.glide_membership == "entered":
            state.glide_held = (state.glide_held[0] | g0, state.glide_held[1] | gf)
        return state.glide_held

    def _failed_radius(self, status: str, radius: float) -> float:
        """"scvx" trust radius after a failed solve, km: grown when the subproblem was infeasible
        (only the hard constraints can make it so, e.g. a glide cone the trust ball about a node
        that entered the glide region does not reach), else shrunk."""
        shrink, grow, t_min = self.f.scvx_trust
        if status.startswith("infeasible"):
            return min(self.f.trust[2], radius * grow)
        return max(t_min, radius * shrink)

    def _candidate(self, d: SubproblemData, x: dict, kept: np.ndarray | None, radius: float,
                   iteration: int = 0) -> tuple[dict, SubproblemData, np.ndarray | None]:
        """(reference dict, subproblem data, kept fractions) about a subproblem solution ``x`` (of the
        given iteration: the "band" holds ``d``'s glide set for the next one from ``glide_band_start``)."""
        p, f = self.problem, self.f
        new = self.sample(x["r"].copy(), x["v"] * (1.0 / p.t0_s))
        new["zbar"] = x["z"].copy()
        kept_new = active_taus(d, x, kept, f.tol[0]) if f.keep_active_points else None
        held = None
        if f.glide_membership == "frozen":
            held = (d.glide0, d.glidef)
        elif f.glide_membership == "entered":
            g0, gf = glide_masks(new["rbar"], p, f.glide_radius_km)
            held = (d.glide0 | g0, d.glidef | gf)
        elif f.glide_membership == "band":
            held = band_masks(new["rbar"], p, f, (d.glide0, d.glidef) if iteration + 1 >= f.glide_band_start
                              else None)
        return new, build_data(p, f, new, self.models.clearance, radius, kept_new, held), kept_new

    def _record(self, rec: dict, d: SubproblemData, x: dict, new: dict) -> None:
        """The iteration record's figures of a solved subproblem (``rec`` updated in place)."""
        p = self.problem
        R, NU, SL, Zv = x["r"], x["nu"], x["s"], x["z"]
        rec.update(node_move(R, d.rbar))
        defect = dynamics_defect(d, R, new["mid"], new["g_nodes"] / p.a0_kms2, new["g_mid"] / p.a0_kms2)
        rec.update(fuel=float(-Zv[-1]), virtual=float(np.abs(NU).sum()), slack=float(SL.sum()),
                   objective=float(x["objective"]), max_nu=float(np.linalg.norm(NU, axis=1).max()),
                   max_s=float(np.max(SL)), defect=defect,
                   fuel_kg=float(p.m_wet_kg * (1.0 - math.exp(Zv[-1]))))

    # -- results -------------------------------------------------------------------------------
    def solution(self, state: SCPState, status: str, log: list, init: str) -> HopSolution:
        """HopSolution (km, s, kg) of the best iterate."""
        p = self.problem
        t = p.t_nodes
        N = p.n_intervals
        common = dict(tf_s=p.tf_s, mission_id=p.mission_id, seed=p.seed, init=init,
                      omega_rad_s=p.omega_rad_s, v_ex_kms=p.v_ex_kms, formulation=self.f.name)
        b = state.best
        if b is None:
            nanv = np.full((N + 1, 3), np.nan)
            nan1 = np.full(N + 1, np.nan)
            return HopSolution(t, state.ref["rbar"].copy(), nanv, nan1, nanv, nanv, nan1, math.nan,
                               state.iteration, False, status, log, **common)
        m = p.m_wet_kg * np.exp(b["z"])
        U = b["u"] * p.a0_kms2
        sol = HopSolution(t=t, r=b["r"], v=b["v"] * (1.0 / p.t0_s), m=m, T=m[:, None] * U, u=U,
                          sigma=b["sigma"] * p.a0_kms2, fuel_kg=float(p.m_wet_kg - m[-1]),
                          iterations=state.iteration, converged=status == "converged", status=status, log=log,
                          **common)
        from hoplib.models.geometry import signed_clearance

        clear = signed_clearance(self.models.clearance, sol.r)
        cruise = (np.linalg.norm(sol.r - p.r0, axis=1) > self.f.glide_radius_km) & (
            np.linalg.norm(sol.r - p.rf, axis=1) > self.f.glide_radius_km)
        sol.min_clearance_km = float(np.min(clear))
        sol.min_clearance_cruise_km = float(np.min(clear[cruise])) if cruise.any() else math.nan
        return sol

    def audit(self, state: SCPState) -> Audit:
        """Audit of the best iterate (cached on the state until the iterate changes)."""
        if state.audit is None:
            state.audit = audit_hop(self.solution(state, "", [], ""), self.problem, self.models, self.f)
        return state.audit


def _log_iteration(p: HopProblem, rec: dict) -> None:
    nan = math.nan
    _log.info("%s seed %s t_f %.2f h: iteration %d, %s, move max %.3g km, defect %.3g, trust %.3g km, "
              "%.2f s%s",
              p.mission_id or "-", p.seed, p.tf_s / 3600.0, rec["iteration"], rec.get("solver_status"),
              rec.get("dr_max_km", nan), rec.get("defect", nan), rec.get("trust_km", nan),
              rec.get("total_s", nan), "" if rec.get("audit_ok", True) else f", audit: {rec['audit_reason']}")


def _iterate(solver: HopSolver, state: SCPState, log: list, grow_first: bool) -> tuple[str, int]:
    """The main loop: returns (status, main iterations)."""
    f = solver.f
    fails = 0
    audit_failed = ""
    for it in range(1, f.max_iterations + 1):
        rec, ok = solver.step(state, grow_first=grow_first)
        if ok and f.gate:
            aud = solver.audit(state)
            rec.update(aud.record())
            ok = aud.ok
            audit_failed = "" if aud.ok else aud.reason
        elif ok is not None and rec.get("accepted", True):
            audit_failed = ""
        log.append(rec)
        _log_iteration(solver.problem, rec)
        if ok is None:
            fails += 1
            if fails >= 3 and state.best is None:
                return "solver_failed", it
            continue
        fails = 0
        if ok:
            return "converged", it
    if state.best is None:
        return "solver_failed", f.max_iterations
    if audit_failed:
        return ("unflyable" if audit_failed.startswith("replay") else "unsafe"), f.max_iterations
    status, why = stop_status(log, f.tol)
    if log:
        log[-1]["stop_reason"] = why
    return status, f.max_iterations


def _polish(solver: HopSolver, state: SCPState, log: list) -> None:
    """Polish passes after convergence: re-linearize at the converged trajectory.  Paper: kept
    unless the solve fails.  Safe: kept only if the pass itself passes the tests and the audit."""
    f = solver.f
    for _ in range(f.polish_passes):
        keep = (state.best, state.audit, dict(state.ref), state.delta, state.prev_defect)
        keep_scvx = (state.data, state.merit, state.kept_taus)
        rec, ok = solver.step(state, polish=True)
        if ok is not None and f.gate:
            aud = solver.audit(state) if ok else None
            if aud is not None:
                rec.update(aud.record())
            ok = bool(ok and aud is not None and aud.ok)
            rec["kept"] = ok
            if not ok:
                state.best, state.audit, state.ref, state.delta, state.prev_defect = keep
                state.data, state.merit, state.kept_taus = keep_scvx
        else:
            rec["kept"] = ok is not None
            if ok is None:
                state.best, state.audit = keep[0], keep[1]
        log.append(rec)
        if ok is None or not rec["kept"] or rec["dr_mean_km"] < 0.1 * f.tol[0]:
            break


def solve_hop(problem: HopProblem, reference: Reference, models: HopModels,
              settings: SCPSettings | Formulation, solver_opts: dict | None = None, audit: bool = True,
              observer: Callable[[SubproblemData], None] | None = None) -> HopSolution:
    """Fuel-optimal hop by SCP around ``reference``.

    problem: the hop (:class:`HopProblem`; km, s, kg); reference: the first reference
    (:class:`Reference`); models: gravity, clearance and audit shapes (:class:`HopModels`);
    settings: the ``scp`` section's :class:`hoplib.config.SCPSettings` (or a resolved
    :class:`Formulation`); solver_opts: settings of the conic solver (``scp.conic_solver``);
    audit: audit the final iterate (the "safe" formulation audits every converging iterate
    regardless); observer: see :class:`HopSolver`.  Returns a
    :class:`HopSolution` whose ``audit`` holds the dense clearance on the audit shape and the
    open-loop replay on exact gravity; ``replay_miss_km`` / ``replay_vmiss_kms`` come from it.
    """
    t_wall0 = time.perf_counter()
    f = settings if isinstance(settings, Formulation) else Formulation.from_settings(settings)
    solver = HopSolver(problem, models, f, solver_opts, observer)
    state = solver.initial_state(reference)
    log: list[dict] = []
    status, n_main = _iterate(solver, state, log, reference.trust_init_km is not None)
    if status == "converged":
        _polish(solver, state, log)
    sol = solver.solution(state, status, log, reference.init)
    sol.iterations = n_main
    if state.best is not None and (audit or state.audit is not None):
        aud = solver.audit(state)
        sol.audit = aud.record()
        sol.replay_miss_km, sol.replay_vmiss_kms = aud.replay_miss_km, aud.replay_vmiss_kms
    if log:
        log[-1]["wall_s"] = time.perf_counter() - t_wall0
    return sol
