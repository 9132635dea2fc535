"""A primal–dual interior-point method for the hop subproblem's conic family: linear objective,
rows of the zero, nonnegative and SOC(4) cones (``scp.conic_solver: hopipm``).

Problem (Clarabel's form, P = 0):  min q'x  s.t.  A x + s = b,  s in K = {0}^m0 x R+^l x SOC(4)^k.

Method: the homogeneous self-dual embedding (variables x, s, z, tau, kappa; Andersen, Roos and
Terlaky, *On implementing a primal-dual interior-point method for conic quadratic optimization*,
Math. Prog. 95, 2003), so that one run ends either at an optimum (tau > 0) or at an infeasibility
certificate (tau -> 0): y = z with A'y = 0, b'y < 0.  Mehrotra predictor–corrector steps with
Nesterov–Todd scaling (:mod:`hoplib.scp.ipm_cones`); each step factors the quasi-definite Newton
system once (:mod:`hoplib.scp.ipm_kkt`, :mod:`hoplib.scp.ipm_ldl`: stage order of the hop, the
nonnegative rows of one or two entries condensed out, static and dynamic regularization, iterative
refinement against the unregularized system) and solves it
three times: the embedding's constant right-hand side with the predictor's, then the corrector's
(:func:`hoplib.scp.ipm_step.newton_step`, one compiled call; the residuals and stopping measures are
one more, :func:`hoplib.scp.ipm_residuals.embedding_residuals`).

Conditioning: the problem is equilibrated inside the solver (modified Ruiz scaling of the rows and
columns of A, one factor per cone), and every stopping test is made on the unscaled quantities, so
that the tolerances mean what Clarabel's mean (:class:`IPMSettings`): relative or absolute gap
|q'x + b'z| below 1e-8, primal residual ||A x + s - b||_inf below 1e-8 max(1, ||b|| + ||x|| + ||s||),
dual residual ||A'z + q||_inf below 1e-8 max(1, ||q|| + ||x|| + ||z||); and one test Clarabel does
not make: the objective error the residuals allow, |r_d'x| + |r_p'z|, absolute or relative, below
tol_obj = 1e-7 (with penalty weights of 1e5 in q a dual residual within the relative 1e-8 above
still moved the objective of a subproblem by 1e-3 relative; at 1e-8, the gap's own tolerance, the
last iterations chase a bound that the rounding of the Newton step barely lets fall, and 3 of the 75
captured subproblems of the solver benchmark end "optimal_inaccurate").  "optimal_inaccurate" at
5e-5 when the iterations end (limit, or no progress) before the full tolerances.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import scipy.sparse as sp

from hoplib.scp.families import Layout
from hoplib.scp.ipm_cones import (
    ruiz,
    soc_min_eig,
)
from hoplib.scp.ipm_kkt import KKTStructure, kkt_structure
from hoplib.scp.ipm_ldl import kkt_solve_refined, kkt_values, kkt_values_init, ldl_numeric_static
from hoplib.scp.ipm_residuals import embedding_residuals
from hoplib.scp.ipm_step import advance, finite_direction, newton_step, scaling_at

__all__ = ["IPMSettings", "IPMResult", "NewtonSystem", "solve_socp", "equilibrate", "refinement_tol"]


@dataclasses.dataclass
class IPMSettings:
    """Stopping tolerances (Clarabel's names and defaults) and the method's constants.

    max_iter: interior-point iterations; tol_* (tol_obj included): see the module doc; reduced_tol: the
    "optimal_inaccurate" level of gap and feasibility; static_reg: delta of the regularized Newton
    system (relative to 1 after equilibration; 1e-9: at Clarabel's 1e-8 the 75 captured subproblems of
    the solver benchmark took 15 % more iterations and 30 % more refinement passes, with the same
    statuses); dyn_eps, dyn_delta: a pivot of the wrong sign or below
    dyn_eps in magnitude becomes sign * dyn_delta; refine_steps: iterative-refinement passes at
    most (refinement stops at a residual of refine_tol (1 + |rhs|_inf), or when a pass gains less than
    a factor 2; in an iteration of complementarity mu (equilibrated units) the refinement stops
    already at a residual of min(refine_cap, refine_mu mu) (1 + |rhs|_inf), when that is above
    refine_tol: an inexact Newton step while the point is far from the optimum, the full accuracy
    near it; refine_mu 0: refine_tol throughout; a cap of 1e-8 let the first subproblem of M13 at
    N = 600 take 78 iterations instead of 45); in the first iterations, while mu >= refine_far_mu,
    at refine_far_tol instead (there, with the embedding's point far from the optimum's scale, a
    refinement pass gained only a factor 2 to 4, and the iterations of mu >= 1e-3 took 8.6 passes
    against 3 to 7 after them; with 1e-7 from mu = 0.1 on the 75 captured subproblems of the solver
    benchmark: 4.8 passes per iteration instead of 6.5, 4 % more iterations, the same statuses;
    refine_far_mu np.inf: the rule above throughout; see :func:`refinement_tol`);
    equilibrate_iters: Ruiz passes (0: none); step_fraction: fraction of the largest step to the
    cone boundary; retry_reg_factor: static regularization of the second run after a numerical
    error (1: no second run); condense: eliminate the nonnegative rows of one or two entries from
    the Newton system before it is factored (:mod:`hoplib.scp.ipm_kkt`); verbose: print one line per
    iteration (gap, residuals, tau, kappa, step)."""

    max_iter: int = 200
    tol_gap_abs: float = 1e-8
    tol_gap_rel: float = 1e-8
    tol_feas: float = 1e-8
    tol_obj: float = 1e-7
    tol_infeas_abs: float = 1e-8
    tol_infeas_rel: float = 1e-8
    reduced_tol: float = 5e-5
    static_reg: float = 1e-9
    dyn_eps: float = 1e-13
    dyn_delta: float = 2e-7
    refine_steps: int = 10
    refine_tol: float = 1e-13
    refine_mu: float = 1e-4
    refine_cap: float = 1e-9
    equilibrate_iters: int = 10
    step_fraction: float = 0.99
    retry_reg_factor: float = 10.0
    condense: bool = True
    refine_far_mu: float = 0.1
    refine_far_tol: float = 1e-7
    verbose: bool = False


@dataclasses.dataclass
class IPMResult:
    """status (Clarabel's status words); x, s, z: primal point, slack and dual (unscaled; at an
    infeasibility certificate x, s are NaN and z is y with A'y ~ 0, b'y = -1); iterations; seconds
    (set-up + solve); factor_s, solve_s: time in factorization and in the refined solves; n_reg:
    regularized pivots over the run; n_solves, n_passes: refined solves and the triangular solves
    they made; end: how the (last) run ended before the status was read off ("optimal",
    "infeasible", "max_iterations", "numerical_error", "insufficient_progress")."""

    status: str
    x: np.ndarray
    s: np.ndarray
    z: np.ndarray
    iterations: int
    seconds: float
    factor_s: float
    n_reg: int
    solve_s: float = 0.0
    n_solves: int = 0
    n_passes: int = 0
    end: str = ""


def equilibrate(A: sp.csc_matrix, m0: int, n_nonneg: int, n_soc: int,
                iters: int) -> tuple[np.ndarray, np.ndarray]:
    """Ruiz scaling of A: (D (n,) column factors, E (m,) row factors, equal over each cone's 4 rows)
    with E A D of unit-order row and column infinity norms; factors bounded to [1e-4, 1e4]."""
    m = A.shape[0]
    cone_of = np.concatenate([np.arange(m0 + n_nonneg), m0 + n_nonneg + np.repeat(np.arange(n_soc), 4)])
    return ruiz(A.shape[1], m, A.indptr.astype(np.int64), A.indices.astype(np.int64), np.abs(A.data),
                cone_of.astype(np.int64), m0 + n_nonneg + n_soc, iters)

class NewtonSystem:
    """Factor and solve the Newton system for the current scaling (scaled problem): the factor is of
    K with static_reg added to every pivot (+ on the variables, - on the rows, the inequality rows
    included, so that a vanishing W'W of an active row never reaches a pivot); the solves are refined
    against the unregularized K.  qs, bs: the equilibrated objective and right-hand side (the
    embedding's constant right-hand side of every step)."""

    def __init__(self, As: sp.csc_matrix, ks: KKTStructure, cones: tuple[int, int, int], st: IPMSettings,
                 qs: np.ndarray, bs: np.ndarray):
        m0, l, k = cones
        self.A, self.qs, self.bs = As, qs, bs
        self.ks, self.m0, self.l, self.k, self.st = ks, m0, l, k, st
        self.N = len(ks.perm)  # the factored system's size
        self.vals = np.empty(ks.n + As.nnz + m0 + l + 10 * k + 1)  # workspace of kkt_values
        self.Kx, self.dyn = kkt_values_init(self.vals, ks.src, ks.n, As.data)  # A's entries once
        self.Cx = As.data[ks.Cq]
        self.cl = ks.crow - m0  # the condensed rows among the nonnegative ones
        self.tol = st.refine_tol
        self.factor_s = 0.0
        self.solve_s = 0.0
        self.n_reg = 0
        self.n_solves = 0
        self.n_passes = 0

    def factor(self, w2_l: np.ndarray, W2: np.ndarray) -> None:
        """Factor K for the scaling W'W: w2_l (l,) nonnegative diagonal, W2 (k,4,4) cone blocks.
        A factor that is not finite (pivots cancelling to rounding near the optimum, where W'W
        spans twenty orders of magnitude) is made again with the static regularization 100 and
        then 10^4 times larger: the refined solves are against the unregularized K all the same."""
        t = time.perf_counter()
        self.w2_l, self.W2 = w2_l, W2
        ks = self.ks
        self.Li = ks.Li
        for grow in (1.0, 1e2, 1e4):
            reg = self.st.static_reg * grow
            self.hc = kkt_values(self.vals, self.Kx, self.dyn, ks.src, ks.n, self.A.nnz, self.m0, w2_l, W2,
                                 reg, self.cl, ks.ct_dst, ks.ct_row, ks.ct_a, ks.ct_b, self.A.data)
            self.cs = (ks.ipos, ks.Cp, ks.Cj, self.Cx, self.hc, ks.lpos, ks.qpos)
            self.Lx, self.D, nr = ldl_numeric_static(self.N, ks.Kp, ks.Ki, self.Kx, ks.Lp, ks.Li, ks.Rp,
                                                     ks.Rc, ks.Rq, ks.signs, self.st.dyn_eps,
                                                     self.st.dyn_delta)
            self.n_reg += nr
            if np.isfinite(self.D).all():
                break
        self.factor_s += time.perf_counter() - t

    def solve(self, rx: np.ndarray, rz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dx, dz) with K (dx, dz) = (rx, rz), refined against the unregularized K."""
        t = time.perf_counter()
        ks, n, A = self.ks, self.ks.n, self.A
        sol, _, passes = kkt_solve_refined(ks.Lp, self.Li, self.Lx, self.D, ks.order, self.cs, A.indptr,
                                           ks.Arow, A.data, self.w2_l, self.W2, np.concatenate([rx, rz]),
                                           self.st.refine_steps, self.tol)
        self.n_solves += 1
        self.n_passes += passes
        self.solve_s += time.perf_counter() - t
        return sol[:n], sol[n:]

    def step(self, scaling: tuple, point: tuple, res: tuple, mu: float) -> tuple:
        """The predictor–corrector direction for the factored scaling (:func:`ipm_step.newton_step`):
        scaling (w_l, W, W^-1, lam_l, lam_q) of :func:`nt_scaling`; point (s, z, tau, kappa); res the
        residuals (rx, rz, rt); mu the complementarity.  Returns (dx, dz, ds, dtau, dkappa, alpha);
        its three refined solves are counted."""
        t = time.perf_counter()
        ks, A = self.ks, self.A
        w_l, W, Wi, lam_l, lam_q = scaling
        s, z, tau, kappa = point
        rx, rz, rt = res
        dx, dz, ds, dtau, dk, alpha, passes = newton_step(
            ks.n, self.m0, self.l, ks.order, ks.Lp, self.Li, self.Lx, self.D, self.cs, A.indptr, ks.Arow,
            A.data, self.w2_l, self.W2, w_l, W, Wi, lam_l, lam_q, s, z, tau, kappa, rx, rz, rt, self.qs,
            self.bs, mu, self.st.refine_steps, self.tol, self.st.step_fraction)
        self.n_solves += 3
        self.n_passes += passes
        self.solve_s += time.perf_counter() - t
        return dx, dz, ds, dtau, dk, alpha


def refinement_tol(st: IPMSettings, mu: float) -> float:
    """The relative residual at which the refined solves of an iteration of complementarity mu
    (equilibrated units) stop (:class:`IPMSettings`: refine_far_tol while mu >= refine_far_mu, then
    min(refine_cap, refine_mu mu), at least refine_tol)."""
    if mu >= st.refine_far_mu:
        return st.refine_far_tol
    return max(st.refine_tol, min(st.refine_cap, st.refine_mu * mu))


def _shift_into_cone(v: np.ndarray, m0: int, l: int) -> np.ndarray:
    """v with its inequality part shifted by (1 - a) e into the interior, a its smallest
    eigenvalue (unchanged if already inside by 1e-8); the zero-cone part unchanged."""
    v = v.copy()
    lo = min(np.min(v[m0:m0 + l], initial=np.inf), soc_min_eig(v[m0 + l:].reshape(-1, 4)))
    if lo < 1e-8:
        a = 1.0 - lo
        v[m0:m0 + l] += a
        v[m0 + l::4] += a
    return v


_RETRY = ("numerical_error", "insufficient_progress")
_RANK = {"optimal": 0, "infeasible": 0, "optimal_inaccurate": 1}  # a better status ranks lower


def _initial_point(nt: NewtonSystem, qs: np.ndarray,
                   bs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, s, z): least-squares primal and dual points for W = I, shifted into the cones."""
    n, m, m0, l, k = len(qs), len(bs), nt.m0, nt.l, nt.k
    nt.factor(np.ones(l), np.broadcast_to(np.eye(4), (k, 4, 4)).copy())
    x, y = nt.solve(np.zeros(n), bs)
    s = _shift_into_cone(-y, m0, l)
    _, z = nt.solve(-qs, np.zeros(m))
    z = _shift_into_cone(z, m0, l)
    s[:m0] = 0.0
    return x, s, z


def _tests(meas: np.ndarray, nb: float, nq: float) -> tuple[float, float, float, float, float]:
    """(feasibility, gap, relative gap, objective error, relative objective error) of the unscaled
    measures ``meas`` of :func:`embedding_residuals`; nb, nq: |b|_inf and |q|_inf."""
    pcost, dcost, res_p, res_d, obj_err = (float(v) for v in meas[1:6])
    gap = abs(pcost - dcost)
    den = max(1.0, min(abs(pcost), abs(dcost)))
    feas = max(res_p / max(1.0, nb + meas[6] + meas[7]), res_d / max(1.0, nq + meas[6] + meas[8]))
    return feas, gap, gap / den, obj_err, obj_err / den


def _verdict(meas: np.ndarray, nb: float, nq: float, st: IPMSettings) -> tuple[bool, bool, bool]:
    """The stopping tests (see the module doc): (optimal at the full tolerances, within the
    "optimal_inaccurate" level, an infeasibility certificate: y = E z with b'y < 0 and A'y ~ 0)."""
    feas, gap, gap_rel, obj_err, obj_rel = _tests(meas, nb, nq)
    optimal = feas <= st.tol_feas and (gap <= st.tol_gap_abs or gap_rel <= st.tol_gap_rel) and (
        obj_err <= st.tol_obj or obj_rel <= st.tol_obj)
    r = st.reduced_tol
    reduced = feas <= r and (gap <= r or gap_rel <= r) and (obj_err <= r or obj_rel <= r)
    by = meas[9]
    infeasible = by < -st.tol_infeas_abs * max(1.0, meas[10]) and meas[11] <= -st.tol_infeas_rel * by
    return bool(optimal), bool(reduced), bool(infeasible)


def _measures_text(meas: np.ndarray, nb: float, nq: float) -> str:
    """One verbose line of the stopping measures."""
    feas, gap, gap_rel, obj_err, _ = _tests(meas, nb, nq)
    return (f"p {meas[1]:+.8e} d {meas[2]:+.8e} gap {gap:.1e} rel {gap_rel:.1e} feas {feas:.1e} "
            f"objerr {obj_err:.1e}")


def solve_socp(A: sp.csc_matrix, b: np.ndarray, q: np.ndarray, cones: tuple[int, int, int],
               lay: Layout | None, m_interior: int, settings: IPMSettings | None = None) -> IPMResult:
    """Solve min q'x s.t. A x + s = b, s in {0}^m0 x R+^n_nonneg x SOC(4)^n_soc (rows in that order;
    cones = (m0, n_nonneg, n_soc); lay, m_interior: the hop layout and interior clearance points per
    interval, for the elimination order).  See the module doc for the method and the status words.
    A run that ends in a numerical error or without progress (e.g. on duplicated rows, whose pivots cancel
    to the regularization; or a degenerate optimum without a strictly feasible point), even with an
    "optimal_inaccurate" point in hand, is run once more with ``retry_reg_factor`` times the static
    regularization, and the second run's answer is kept unless its status is worse; the result reports
    both runs' iterations and seconds."""
    st = settings or IPMSettings()
    m0, n_nonneg, n_soc = (int(c) for c in cones)
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite step ends the run, reported
        res = _solve_once(A, b, q, m0, n_nonneg, n_soc, lay, m_interior, st)
    if res.end in _RETRY and st.retry_reg_factor > 1.0:
        with np.errstate(over="ignore", invalid="ignore"):
            again = _solve_once(A, b, q, m0, n_nonneg, n_soc, lay, m_interior,
                                dataclasses.replace(st, static_reg=st.static_reg * st.retry_reg_factor))
        again.iterations += res.iterations
        again.seconds += res.seconds
        again.factor_s += res.factor_s
        for k in ("n_reg", "solve_s", "n_solves", "n_passes"):
            setattr(again, k, getattr(again, k) + getattr(res, k))
        if _RANK.get(again.status, 3) <= _RANK.get(res.status, 3):
            res = again
        else:
            for k in ("iterations", "seconds", "factor_s", "n_reg", "solve_s", "n_solves", "n_passes"):
                setattr(res, k, getattr(again, k))
    return res


def _solve_once(A: sp.csc_matrix, b: np.ndarray, q: np.ndarray, m0: int, n_nonneg: int, n_soc: int,
                lay: Layout | None, m_interior: int, st: IPMSettings) -> IPMResult:
    """One run of the method (see :func:`solve_socp`)."""
    t0 = time.perf_counter()
    l, k = n_nonneg, n_soc
    n, m = A.shape[1], A.shape[0]
    A = sp.csc_matrix(A)
    A.sort_indices()
    D, E = equilibrate(A, m0, l, k, st.equilibrate_iters)
    As = A.copy()  # E A D, entry by entry (the same pattern, indices sorted)
    As.data *= E[A.indices] * np.repeat(D, np.diff(A.indptr))
    bs, qs = E * b, D * q
    ks = kkt_structure(As, m0, l, k, lay, m_interior, st.condense)
    nt = NewtonSystem(As, ks, (m0, l, k), st, qs, bs)
    nb, nq = np.abs(b).max(initial=0.0), np.abs(q).max(initial=0.0)

    x, s, z = _initial_point(nt, qs, bs)
    tau = kappa = 1.0
    status, it = "max_iterations", 0
    best_inacc = None

    def unscaled(x, s, z, tau):
        return D * x / tau, s / E / tau, E * z / tau

    for it in range(st.max_iter + 1):
        rx, rz, meas = embedding_residuals(As.indptr, As.indices, As.data, x, s, z, tau, kappa, qs, bs, D, E)
        rt = meas[0]
        optimal, reduced, infeasible = _verdict(meas, nb, nq, st)
        if st.verbose:
            print(f"{it:3d} {_measures_text(meas, nb, nq)} tau {tau:.1e} kappa {kappa:.1e} reg {nt.n_reg}")
        if optimal:
            status = "optimal"
            break
        if reduced:
            best_inacc = unscaled(x, s, z, tau)
        if infeasible:
            status = "infeasible"
            break
        if it == st.max_iter:
            break
        # Nesterov–Todd scaling
        w_l, W, Wi, lam_l, lam_q, w2_l, W2 = scaling_at(s, z, m0, l)
        sq, zq = s[m0 + l:], z[m0 + l:]
        mu = (s[m0:m0 + l] @ z[m0:m0 + l] + float(np.sum(sq * zq)) + tau * kappa) / (l + k + 1)
        nt.tol = refinement_tol(st, mu)
        nt.factor(w2_l, W2)
        scaling = (w_l, W, Wi, lam_l, lam_q)
        dx, dz, ds, dtau, dk, alpha = nt.step(scaling, (s, z, tau, kappa), (rx, rz, rt), mu)
        if not finite_direction(dx, dz, dtau, dk):
            status = "numerical_error"
            break
        if not math.isfinite(alpha) or alpha < 1e-10:
            status = "insufficient_progress"
            break
        advance(x, s, z, dx, ds, dz, alpha, m0)  # in place: best_inacc holds copies
        tau, kappa = tau + alpha * dtau, kappa + alpha * dk
    seconds = time.perf_counter() - t0
    if status == "infeasible":
        yv = E * z
        yv = yv / -(b @ yv)
        nan = np.full(n, np.nan)
        return IPMResult(status, nan, np.full(m, np.nan), yv, it, seconds, nt.factor_s, nt.n_reg, nt.solve_s,
                         nt.n_solves, nt.n_passes, status)
    xu, su, zu = unscaled(x, s, z, tau)
    end = status
    if status != "optimal" and best_inacc is not None:
        status = "optimal_inaccurate"
        xu, su, zu = best_inacc
    return IPMResult(status, xu, su, zu, it, seconds, nt.factor_s, nt.n_reg, nt.solve_s, nt.n_solves,
                     nt.n_passes, end)
