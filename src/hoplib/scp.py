"""Sequential convex programming for one powered hop (paper Sec. II-B, III-B).

Convex subproblem: one SOCP per iteration, assembled directly as Clarabel's conic form
(:class:`ClarabelSubproblem`; index structures cached per process and N, values filled in
vectorized).  The same model as a cvxpy DPP problem (:class:`CvxpySubproblem`, checked
``is_dcp(dpp=True)``) is the test oracle: cvxpy's compile of that model costs O(variables x
parameters), about 30 s at N = 300, against ~0.1 s per solve.

* variables r_k, v_k, u_k (thrust acceleration), sigma_k, z_k = ln(m_k / m_wet), k = 0..N;
  virtual control nu_k in R^6 per interval; clearance slack s_k >= 0 per node;
* dynamics: rotating frame (Coriolis and centrifugal exact, omega about +z), gravity linearized at
  each interval's reference midpoint (cubic-Hermite midpoint of the previous iterate) with
  J_k = dg/dr there from ``gravity.field``: g(r) ~ f_k(s) + J_k r, where f_k is the quadratic in
  time through g(p) - J_k p at the interval's reference node, midpoint and node (Simpson points),
  i.e. the midpoint linearization plus the reference's own gravity variation along the interval
  (one ``field`` call at 2N+1 points per iteration);
* discretization: first-order hold (FOH) on u, exact for the linearized model.  On interval k the
  dynamics x' = A_k x + B (u + f_k(s)) (x = (r, v); A_k holds the rotation terms and J_k) with u
  linear between u_k and u_{k+1} are integrated exactly by one matrix exponential per interval
  (:func:`foh_discretize`):

      x_{k+1} = Phi_k x_k + Gm_k u_k + Gp_k u_{k+1} + c_k + nu_k
      z_{k+1} = z_k - dt (sigma_k + sigma_{k+1}) / (2 v_ex)          (sigma with the same hold)

  The paper writes the trapezoid rule; its velocity row is exact for linear-in-time acceleration,
  but the Coriolis term makes the acceleration non-linear within a thrust arc, and that O(dt^3)
  local error, amplified by the unstable near-surface dynamics, gave ~200 m open-loop replay misses
  at N = 300.  With the exact FOH transition and the Simpson gravity forcing, the replay miss at
  convergence is a few metres (what is left is the last iterate's move within the 10 m convergence
  tolerance).  The mass row integrates sigma with the same hold as u; the paper's
  z_{k+1} = z_k - dt sigma_k / v_ex would leave u_N free of mass cost.
* log-mass thrust bound ||u_k|| <= sigma_k <= T_max e^{-zbar_k} (1 - (z_k - zbar_k));
* boundary conditions r_0 = r0, v_0 = 0, z_0 = 0 (m_wet), r_N = rf, v_N = 0, z_N >= ln(m_dry/m_wet);
* pointing n0' u_0 >= c ||u_0||, nf' u_N >= c ||u_N||;
* glide-slope cones ||r_k - r_s|| cos(alpha) <= n_s'(r_k - r_s) on nodes whose reference lies within
  the glide radius of site s, nearest-facet half-spaces n_k'(r_k - c_k) >= d_safe - s_k (facet
  nearest to rbar_k) on the others (the Clarabel assembly emits only the rows of each set; the cvxpy
  oracle keeps a fixed structure with 0/1 selector parameters);
* trust region ||r_k - rbar_k|| <= delta;
* objective -z_N + W_v sum ||nu_k||_1 + W_p sum s_k.

Scaling inside the solver: length 1 km, acceleration u_max = T_max / m_wet, time
T0 = sqrt(1 km / u_max) (about 158 s), velocity 1 km / T0.  The virtual control nu, the defect and
the convergence tolerance on nu are in these scaled units (km for the position rows, km/T0 for the
velocity rows).

Trust-region rule: delta is multiplied by ``trust_shrink`` when the nonlinear dynamics defect did not
decrease, by ``trust_grow`` otherwise, and clipped to [trust_min, trust_max].  The defect
(:func:`dynamics_defect`) is the largest per-interval residual the true gravity leaves in the
transcription: the gravity-model error at the solution's nodes and midpoints mapped through the
interval's input response, in the nu norm (the virtual control the true dynamics would need).
(The virtual control of the subproblem sits at solver noise, ~1e-12, on every run, so it carries
no information for the rule.)

All public quantities are in km, s, kg; thrust in kN (= kg km/s^2).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import clarabel
import numpy as np
import scipy.sparse as sp

from hoplib.body import Shape

_log = logging.getLogger(__name__)

__all__ = [
    "HopSolution", "ClarabelSubproblem", "CvxpySubproblem", "get_subproblem", "clear_cache", "solve_hop",
    "scales", "subproblem_data", "foh_discretize", "dynamics_defect", "hermite_midpoints",
]


@dataclass
class HopSolution:
    """One hop: node histories (N+1 nodes) and the SCP record.

    t (N+1,) s; r (N+1,3) km; v (N+1,3) km/s; m (N+1,) kg; T (N+1,3) kN (kg km/s^2);
    u (N+1,3) km/s^2 (= T/m); sigma (N+1,) km/s^2 (thrust-acceleration bound, = |u| when tight);
    fuel_kg = m_wet - m_N; iterations; converged; status ("converged" | "max_iterations" |
    "solver_failed"); log: one dict per iteration (cost terms, max_nu, max_s (km), trust_km,
    dr_mean_km, defect, solver_status, solve_s, total_s); tf_s; mission_id; seed; init ("bo" | "line"
    | ...); min_clearance_km: exact signed clearance minimum over all nodes (km; the end nodes sit on
    the surface, so this is ~0); min_clearance_cruise_km: the same over nodes farther than the glide
    radius from both sites;
    replay_miss_km / replay_vmiss_kms: terminal position / velocity error of an open-loop RK4
    replay (FOH u) of the thrust history on the gravity the SCP used (NaN if not computed);
    omega_rad_s, v_ex_kms: the dynamics constants used (for replays).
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

    @property
    def z(self) -> np.ndarray:
        """(N+1,) log-mass ln(m / kg)."""
        return np.log(self.m)


def scales(spacecraft: Any) -> tuple[float, float, float]:
    """Solver units: (time T0 s, velocity km/s, acceleration km/s^2) with length 1 km, accel u_max."""
    a0 = float(spacecraft.u_max_kms2)
    t0 = math.sqrt(1.0 / a0)
    return t0, 1.0 / t0, a0


# ----------------------------------------------------------------------------------------------
# The parametrized subproblem
# ----------------------------------------------------------------------------------------------


class CvxpySubproblem:
    """The convex SCP subproblem as a cvxpy model (DPP, Clarabel): the reference oracle for
    :class:`ClarabelSubproblem` in tests.  Compiling it costs O(variables x parameters) in cvxpy
    (about 30 s at N = 300), so the SCP loop uses the direct assembly.

    Structural constants (part of the cache key): N, omega_hat = omega T0, cos(alpha), pointing
    coefficient, W_v, W_p.  Everything else is a parameter (scaled units, see module docstring).
    """

    def __init__(self, n: int, omega_hat: float, cos_alpha: float, pointing_cos: float,
                 w_virtual: float, w_slack: float) -> None:
        import cvxpy as cp  # the oracle only: keep cvxpy's import cost out of the SCP loop

        if n < 2:
            raise ValueError(f"need at least 2 intervals, got N={n}")
        self.n = n
        N = n

        R = cp.Variable((N + 1, 3), name="r")
        V = cp.Variable((N + 1, 3), name="v")
        U = cp.Variable((N + 1, 3), name="u")
        S = cp.Variable(N + 1, name="sigma")
        Z = cp.Variable(N + 1, name="z")
        NU = cp.Variable((N, 6), name="nu")
        SL = cp.Variable(N + 1, nonneg=True, name="s")

        p = {
            "cm": cp.Parameter(nonneg=True, name="cm"),  # dt u_max / (2 v_ex)
            "zdry": cp.Parameter(name="zdry"),
            "r0": cp.Parameter(3, name="r0"),
            "rf": cp.Parameter(3, name="rf"),
            "n0": cp.Parameter(3, name="n0"),
            "nf": cp.Parameter(3, name="nf"),
            # FOH transition blocks, column by column: Phi (6 cols), Gm (3), Gp (3), offset c
            "dyn": cp.Parameter((N, 6 * 12 + 6), name="dyn"),
            "ta": cp.Parameter(N + 1, nonneg=True, name="ta"),  # e^{-zbar}
            "tb": cp.Parameter(N + 1, name="tb"),  # e^{-zbar}(1 + zbar)
            "w0": cp.Parameter((N + 1, 1), nonneg=True, name="w0"),
            "q0": cp.Parameter((N + 1, 3), name="q0"),
            "g0n": cp.Parameter((N + 1, 3), name="g0n"),
            "g0c": cp.Parameter(N + 1, name="g0c"),
            "wf": cp.Parameter((N + 1, 1), nonneg=True, name="wf"),
            "qf": cp.Parameter((N + 1, 3), name="qf"),
            "gfn": cp.Parameter((N + 1, 3), name="gfn"),
            "gfc": cp.Parameter(N + 1, name="gfc"),
            "cn": cp.Parameter((N + 1, 3), name="cn"),
            "cc": cp.Parameter(N + 1, name="cc"),
            "rbar": cp.Parameter((N + 1, 3), name="rbar"),
            "delta": cp.Parameter(nonneg=True, name="delta"),
        }
        self.p = p
        Dp = p["dyn"]
        X = cp.hstack([R, V])
        xn = Dp[:, 72:78] + NU
        for j in range(6):
            xn = xn + cp.multiply(Dp[:, 6 * j : 6 * j + 6], X[:-1, j : j + 1])
        for j in range(3):
            xn = xn + cp.multiply(Dp[:, 36 + 6 * j : 42 + 6 * j], U[:-1, j : j + 1])
            xn = xn + cp.multiply(Dp[:, 54 + 6 * j : 60 + 6 * j], U[1:, j : j + 1])
        cons = [
            X[1:] == xn,
            Z[1:] == Z[:-1] - p["cm"] * (S[:-1] + S[1:]),
            R[0] == p["r0"],
            R[N] == p["rf"],
            V[0] == 0,
            V[N] == 0,
            Z[0] == 0,
            Z[N] >= p["zdry"],
            cp.norm(U, 2, axis=1) <= S,
            S <= p["tb"] - cp.multiply(p["ta"], Z),
            pointing_cos * cp.norm(U[0]) <= p["n0"] @ U[0],
            pointing_cos * cp.norm(U[N]) <= p["nf"] @ U[N],
            cos_alpha * cp.norm(cp.multiply(p["w0"], R) - p["q0"], 2, axis=1)
            <= cp.sum(cp.multiply(p["g0n"], R), axis=1) - p["g0c"],
            cos_alpha * cp.norm(cp.multiply(p["wf"], R) - p["qf"], 2, axis=1)
            <= cp.sum(cp.multiply(p["gfn"], R), axis=1) - p["gfc"],
            cp.sum(cp.multiply(p["cn"], R), axis=1) - p["cc"] + SL >= 0,
            cp.norm(R - p["rbar"], 2, axis=1) <= p["delta"],
        ]
        fuel = -Z[N]
        virt = cp.sum(cp.abs(NU))
        slack = cp.sum(SL)
        self.terms = {"fuel": fuel, "virtual": virt, "slack": slack}
        self.problem = cp.Problem(cp.Minimize(fuel + w_virtual * virt + w_slack * slack), cons)
        if not self.problem.is_dcp(dpp=True):
            raise RuntimeError("SCP subproblem is not DPP")
        self.vars = {"r": R, "v": V, "u": U, "sigma": S, "z": Z, "nu": NU, "s": SL}
        self.w_virtual = w_virtual
        self.w_slack = w_slack

    def solve(self, d: dict, **solver_opts: Any) -> tuple[str, float, dict | None]:
        """Solve for the scaled data ``d`` (see :func:`subproblem_data`). Returns
        (status, solver seconds, solution dict or None)."""
        import cvxpy as cp

        N = self.n
        dyn = np.empty((N, 78))
        for j in range(6):
            dyn[:, 6 * j : 6 * j + 6] = d["Phi"][:, :, j]
        for j in range(3):
            dyn[:, 36 + 6 * j : 42 + 6 * j] = d["Gm"][:, :, j]
            dyn[:, 54 + 6 * j : 60 + 6 * j] = d["Gp"][:, :, j]
        dyn[:, 72:78] = d["c"]
        w0 = d["glide0"].astype(float)
        wf = d["glidef"].astype(float)
        wc = d["cruise"].astype(float)
        vals = dict(
            dyn=dyn, cm=d["cm"], zdry=d["zdry"], r0=d["r0"], rf=d["rf"], n0=d["n0"],
            nf=d["nf"], ta=d["ta"], tb=d["tb"],
            w0=w0[:, None], q0=w0[:, None] * d["r0"], g0n=w0[:, None] * d["n0"], g0c=w0 * (d["n0"] @ d["r0"]),
            wf=wf[:, None], qf=wf[:, None] * d["rf"], gfn=wf[:, None] * d["nf"], gfc=wf * (d["nf"] @ d["rf"]),
            cn=wc[:, None] * d["fn"], cc=wc * d["fcc"], rbar=d["rbar"], delta=d["delta"],
        )
        for k, val in vals.items():
            self.p[k].value = val
        opts = dict(solver_opts)
        try:
            self.problem.solve(solver=cp.CLARABEL, **opts)
            status = str(self.problem.status)
        except cp.error.SolverError as exc:
            status = f"solver_error: {exc}"[:200]
        st = self.problem.solver_stats
        solve_s = float(st.solve_time) if st is not None and st.solve_time is not None else float("nan")
        if self.vars["r"].value is None:
            return status, solve_s, None
        out = {k: np.asarray(v.value, float) for k, v in self.vars.items()}
        out["objective"] = float(self.problem.value)
        return status, solve_s, out


_CLARABEL_DEFAULTS: dict[str, Any] = {}

class ClarabelSubproblem:
    """The convex SCP subproblem assembled directly as Clarabel's  min q'x  s.t.  A x + s = b, s in K.

    Same model as :class:`CvxpySubproblem` (tests check the two agree).  The index pattern of the
    dynamics blocks depends only on N and is built once per process (cached); per iteration only the
    numeric values are filled in, vectorized.  Glide-slope cones are emitted only for the glide
    nodes and half-spaces only for cruise nodes (no selector rows, so no degenerate cones).

    Variable vector (scaled units): r (N+1,3) | v (N+1,3) | u (N+1,3) | sigma (N+1) | z (N+1) |
    nu (N,6) | s (N+1) | t (N,6) with t >= |nu| (the 1-norm epigraph).
    """

    def __init__(self, n: int, omega_hat: float, cos_alpha: float, pointing_cos: float,
                 w_virtual: float, w_slack: float) -> None:
        if n < 2:
            raise ValueError(f"need at least 2 intervals, got N={n}")
        self.n = N = n
        self.cos_alpha = cos_alpha
        self.pointing_cos = pointing_cos
        self.omega_hat = omega_hat
        n1 = N + 1
        self.oR, self.oV, self.oU = 0, 3 * n1, 6 * n1
        self.oS, self.oZ = 9 * n1, 10 * n1
        self.oNU = 11 * n1
        self.oSL = self.oNU + 6 * N
        self.oT = self.oSL + n1
        self.nx = self.oT + 6 * N
        q = np.zeros(self.nx)
        q[self.oZ + N] = -1.0
        q[self.oT:] = w_virtual
        q[self.oSL:self.oSL + n1] = w_slack
        self.q = q
        self.P = sp.csc_matrix((self.nx, self.nx))

    # -- helpers ---------------------------------------------------------------------------------
    def _solution(self, x: np.ndarray) -> dict:
        N, n1 = self.n, self.n + 1
        return {
            "r": x[self.oR:self.oR + 3 * n1].reshape(n1, 3),
            "v": x[self.oV:self.oV + 3 * n1].reshape(n1, 3),
            "u": x[self.oU:self.oU + 3 * n1].reshape(n1, 3),
            "sigma": x[self.oS:self.oS + n1],
            "z": x[self.oZ:self.oZ + n1],
            "nu": x[self.oNU:self.oNU + 6 * N].reshape(N, 6),
            "s": x[self.oSL:self.oSL + n1],
        }

    def assemble(self, d: dict) -> tuple[sp.csc_matrix, np.ndarray, list]:
        """Build (A, b, cones) for the scaled data ``d``."""
        N, n1 = self.n, self.n + 1
        cm = float(d["cm"])
        rows: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        vals: list[np.ndarray] = []
        bvec: list[np.ndarray] = []

        def ent(r: np.ndarray, c: np.ndarray, v) -> None:
            r = np.asarray(r).ravel()
            rows.append(r)
            cols.append(np.asarray(c).ravel())
            v = np.asarray(v, float)
            vals.append(v.ravel() if v.size == r.size else np.broadcast_to(v, r.shape).ravel())

        oR, oV, oU, oS, oZ, oNU, oSL, oT = (self.oR, self.oV, self.oU, self.oS, self.oZ, self.oNU,
                                            self.oSL, self.oT)
        row = 0
        # ---- zero cone: dynamics rows x_{k+1} - Phi x_k - Gm u_k - Gp u_{k+1} - nu_k = c_k,
        # x = (r, v); rows 6k + i
        Phi, Gm, Gp = d["Phi"], d["Gm"], d["Gp"]
        kN = np.arange(N)
        r6 = row + 6 * kN[:, None] + np.arange(6)[None]  # (N,6)
        R63 = np.broadcast_to(r6[:, :, None], (N, 6, 3))
        c3 = 3 * kN[:, None, None] + np.arange(3)[None, None, :]  # (N,1,3)
        ent(r6[:, :3], oR + 3 * (kN[:, None] + 1) + np.arange(3)[None], 1.0)
        ent(r6[:, 3:], oV + 3 * (kN[:, None] + 1) + np.arange(3)[None], 1.0)
        ent(R63, np.broadcast_to(oR + c3, (N, 6, 3)), -Phi[:, :, :3])
        ent(R63, np.broadcast_to(oV + c3, (N, 6, 3)), -Phi[:, :, 3:])
        ent(R63, np.broadcast_to(oU + c3, (N, 6, 3)), -Gm)
        ent(R63, np.broadcast_to(oU + 3 + c3, (N, 6, 3)), -Gp)
        ent(r6, oNU + 6 * kN[:, None] + np.arange(6)[None], -1.0)
        bvec.append(np.asarray(d["c"], float).ravel())
        row += 6 * N
        # ---- mass rows: z_{k+1} - z_k + cm (sigma_k + sigma_{k+1}) = 0
        k = np.arange(N)
        ent(row + k, oZ + k + 1, 1.0)
        ent(row + k, oZ + k, -1.0)
        ent(row + k, oS + k, cm)
        ent(row + k, oS + k + 1, cm)
        bvec.append(np.zeros(N))
        row += N
        # ---- boundary conditions
        e3 = np.arange(3)
        ent(row + e3, oR + e3, 1.0)
        ent(row + 3 + e3, oR + 3 * N + e3, 1.0)
        ent(row + 6 + e3, oV + e3, 1.0)
        ent(row + 9 + e3, oV + 3 * N + e3, 1.0)
        ent(np.array([row + 12]), np.array([oZ]), 1.0)
        bvec.append(np.concatenate([d["r0"], d["rf"], np.zeros(7)]))
        row += 13
        n_zero = row
        # ---- nonnegative cone (b - A x >= 0)
        ent(np.array([row]), np.array([oZ + N]), -1.0)  # z_N >= zdry
        bvec.append(np.array([-float(d["zdry"])]))
        row += 1
        kk = np.arange(n1)
        ent(row + kk, oS + kk, 1.0)  # sigma_k + ta_k z_k <= tb_k
        ent(row + kk, oZ + kk, d["ta"])
        bvec.append(np.asarray(d["tb"], float))
        row += n1
        cr = np.flatnonzero(d["cruise"])
        nc = len(cr)
        if nc:
            rr = row + np.arange(nc)
            ent(np.repeat(rr, 3), oR + 3 * cr[:, None] + e3[None], -np.asarray(d["fn"])[cr])
            ent(rr, oSL + cr, -1.0)
            bvec.append(-np.asarray(d["fcc"], float)[cr])
            row += nc
        ent(row + kk, oSL + kk, -1.0)  # s >= 0
        bvec.append(np.zeros(n1))
        row += n1
        m6 = np.arange(6 * N)
        ent(row + m6, oNU + m6, 1.0)  # nu - t <= 0
        ent(row + m6, oT + m6, -1.0)
        ent(row + 6 * N + m6, oNU + m6, -1.0)  # -nu - t <= 0
        ent(row + 6 * N + m6, oT + m6, -1.0)
        bvec.append(np.zeros(12 * N))
        row += 12 * N
        n_nonneg = row - n_zero
        # ---- second-order cones (4 rows each: t, x1..x3)
        n_soc = 0
        # thrust: (sigma_k, u_k)
        rr = row + 4 * kk
        ent(rr, oS + kk, -1.0)
        ent(rr[:, None] + 1 + e3[None], oU + 3 * kk[:, None] + e3[None], -1.0)
        bvec.append(np.zeros(4 * n1))
        row += 4 * n1
        n_soc += n1
        # pointing at the first and last node: (n'u, c u)
        c = self.pointing_cos
        for node, nrm in ((0, d["n0"]), (N, d["nf"])):
            ent(np.full(3, row), oU + 3 * node + e3, -np.asarray(nrm, float))
            ent(row + 1 + e3, oU + 3 * node + e3, -c)
            bvec.append(np.zeros(4))
            row += 4
            n_soc += 1
        # glide slope: (n_s'(r_k - r_s), cos(alpha) (r_k - r_s))
        ca = self.cos_alpha
        for mask, rs, ns in ((d["glide0"], d["r0"], d["n0"]), (d["glidef"], d["rf"], d["nf"])):
            g = np.flatnonzero(mask)
            ng = len(g)
            if not ng:
                continue
            rs = np.asarray(rs, float)
            ns = np.asarray(ns, float)
            rr = row + 4 * np.arange(ng)
            ent(np.repeat(rr, 3), oR + 3 * g[:, None] + e3[None], np.broadcast_to(-ns, (ng, 3)))
            ent(rr[:, None] + 1 + e3[None], oR + 3 * g[:, None] + e3[None], -ca)
            bb = np.empty((ng, 4))
            bb[:, 0] = -ns @ rs
            bb[:, 1:] = -ca * rs
            bvec.append(bb.ravel())
            row += 4 * ng
            n_soc += ng
        # trust region: (delta, r_k - rbar_k)
        rr = row + 4 * kk
        ent(rr[:, None] + 1 + e3[None], oR + 3 * kk[:, None] + e3[None], -1.0)
        bb = np.empty((n1, 4))
        bb[:, 0] = float(d["delta"])
        bb[:, 1:] = -np.asarray(d["rbar"], float)
        bvec.append(bb.ravel())
        row += 4 * n1
        n_soc += n1
        A = sp.csc_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(row, self.nx)
        )
        b = np.concatenate(bvec)
        cones = [clarabel.ZeroConeT(n_zero), clarabel.NonnegativeConeT(n_nonneg)]
        cones += [clarabel.SecondOrderConeT(4)] * n_soc
        return A, b, cones

    def solve(self, d: dict, **solver_opts: Any) -> tuple[str, float, dict | None]:
        """Assemble and solve for the scaled data ``d``. Returns (status, solver seconds, solution
        dict (r, v, u, sigma, z, nu, s scaled; objective) or None)."""
        A, b, cones = self.assemble(d)
        st = clarabel.DefaultSettings()
        st.verbose = False
        for k, val in {**_CLARABEL_DEFAULTS, **solver_opts}.items():
            setattr(st, k, val)
        try:
            solver = clarabel.DefaultSolver(self.P, self.q, A, b, cones, st)
            res = solver.solve()
        except Exception as exc:  # noqa: BLE001 - a failed solve is recorded, never raised
            return f"solver_error: {exc}"[:200], float("nan"), None
        status = _STATUS.get(str(res.status), str(res.status))
        x = np.asarray(res.x, float)
        if x.size != self.nx or not np.all(np.isfinite(x)):
            return status, float(res.solve_time), None
        out = self._solution(x)
        out["objective"] = float(self.q @ x)
        return status, float(res.solve_time), out


_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "max_iterations",
    "MaxTime": "max_time",
    "NumericalError": "numerical_error",
    "InsufficientProgress": "insufficient_progress",
}


_CACHE: dict[tuple, Any] = {}


def get_subproblem(n: int, omega_hat: float, cos_alpha: float, pointing_cos: float,
                   w_virtual: float, w_slack: float, backend: str = "clarabel") -> Any:
    """Per-process cache of subproblems keyed by backend, N and the structural constants
    (omega T0, cos(alpha), pointing coefficient, W_v, W_p).  backend: "clarabel" (direct
    assembly, used by the SCP loop) or "cvxpy" (DPP model, the test oracle)."""
    if backend not in ("clarabel", "cvxpy"):
        raise ValueError(f"backend must be 'clarabel' or 'cvxpy', got {backend!r}")
    key = (backend, int(n), round(float(omega_hat), 15), round(float(cos_alpha), 15), float(pointing_cos),
           float(w_virtual), float(w_slack))
    spb = _CACHE.get(key)
    if spb is None:
        cls = ClarabelSubproblem if backend == "clarabel" else CvxpySubproblem
        spb = cls(*key[1:])
        _CACHE[key] = spb
    return spb


def clear_cache() -> None:
    """Forget all subproblems built by this process."""
    _CACHE.clear()


# ----------------------------------------------------------------------------------------------
# SCP loop
# ----------------------------------------------------------------------------------------------


def _get(obj: Any, name: str, default: Any = None) -> Any:
    if isinstance(obj, dict):
        return obj.get(name, default)
    return getattr(obj, name, default)


def expm_batch(M: np.ndarray, terms: int = 16) -> np.ndarray:
    """Matrix exponential of a stack (..., n, n): scaling and squaring with a Taylor series
    (the SCP matrices have norm < 1 after scaling, so a few squarings at most)."""
    nrm = float(np.abs(M).sum(axis=-1).max()) if M.size else 0.0
    sq = max(0, math.ceil(math.log2(nrm / 0.5))) if nrm > 0.5 else 0
    X = M / 2.0**sq
    n = M.shape[-1]
    E = np.broadcast_to(np.eye(n), M.shape).copy()
    T = E.copy()
    for k in range(1, terms + 1):
        T = T @ X / k
        E = E + T
    for _ in range(sq):
        E = E @ E
    return E


def foh_discretize(J_hat: np.ndarray, off_hat: np.ndarray, omega_hat: float, h: float,
                   a1_hat: np.ndarray | None = None, a2_hat: np.ndarray | None = None):
    """Exact first-order-hold discretization of the linearized rotating-frame dynamics.

    Per interval k (scaled units):  x' = A_k x + B (u(t) + f_k(s)),  x = (r, v),
    A_k = [[0, I], [Omega^2-term + J_k, Coriolis]],  B = [0; I], u(t) linear between u_k and u_{k+1},
    known gravity forcing f_k(s) = off_k + a1_k s + a2_k s^2 (s time in the interval; a1 = a2 = 0
    when not given).  Returns Phi (N,6,6), Gm (N,6,3), Gp (N,6,3), c (N,6) with
    x_{k+1} = Phi x_k + Gm u_k + Gp u_{k+1} + c  (exact for this model).
    """
    N = len(J_hat)
    w = omega_hat
    M = np.zeros((N, 18, 18))
    M[:, 0:3, 3:6] = np.eye(3)
    M[:, 3:6, 0:3] = J_hat
    M[:, 3, 0] += w * w
    M[:, 4, 1] += w * w
    M[:, 3, 4] += 2 * w
    M[:, 4, 3] -= 2 * w
    M[:, 3:6, 6:9] = np.eye(3)  # B w   (w = du * s)
    M[:, 3:6, 9:12] = np.eye(3)  # B u0
    M[:, 6:9, 12:15] = np.eye(3)  # w' = du
    M[:, 3:6, 15] = off_hat  # constant forcing (state 15 = 1)
    M[:, 16, 15] = 1.0  # state 16 = s
    M[:, 17, 16] = 1.0  # state 17 = s^2 / 2
    if a1_hat is not None:
        M[:, 3:6, 16] = a1_hat
    if a2_hat is not None:
        M[:, 3:6, 17] = 2.0 * np.asarray(a2_hat)
    E = expm_batch(M * h)
    Phi = E[:, 0:6, 0:6]
    Edu = E[:, 0:6, 12:15] / h
    Gm = E[:, 0:6, 9:12] - Edu
    Gp = Edu
    c = E[:, 0:6, 15]
    return Phi, Gm, Gp, c


def hermite_midpoints(r: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """(N,3) km: cubic-Hermite midpoints of the intervals of nodes r (N+1,3) km, v (N+1,3) km/s,
    step dt s: (r_k + r_{k+1})/2 + (v_k - v_{k+1}) dt/8."""
    return 0.5 * (r[:-1] + r[1:]) + (v[:-1] - v[1:]) * (dt / 8.0)


def subproblem_data(
    rbar: np.ndarray, zbar: np.ndarray, g_mid: np.ndarray, J_mid: np.ndarray, r0: np.ndarray,
    rf: np.ndarray, n0: np.ndarray, nf: np.ndarray, fn: np.ndarray, fc: np.ndarray, h: float, t0: float,
    a0: float, v_ex: float, zdry: float, d_safe: float, glide_r: float, delta: float, omega_hat: float,
    mid: np.ndarray | None = None, g_nodes: np.ndarray | None = None,
) -> dict:
    """Scaled data of one subproblem.

    Reference: rbar (N+1,3) km, zbar (N+1,) ln(m/m_wet); gravity g_mid (N,3) km/s^2 and J_mid (N,3,3)
    1/s^2 at the interval midpoints ``mid`` (N,3) km (default: the chord midpoints of rbar); sites
    r0, rf km and unit normals n0, nf; nearest facets of the reference nodes (fn normals, fc
    centroids km); h = dt/T0; T0 s; a0 = u_max km/s^2; v_ex km/s; zdry = ln(m_dry/m_wet); d_safe,
    glide radius and trust radius km; omega_hat = omega T0.

    Gravity model on interval k: g(r) ~ f_k(s) + J_k r with J_k = J_mid,k and f_k the quadratic in
    time through g(p) - J_k p at p = rbar_k, mid_k, rbar_{k+1} when ``g_nodes`` (N+1,3) km/s^2
    (gravity at the reference nodes) is given: the linearization at the midpoint plus the
    reference's own gravity variation along the interval (Simpson points).  Without it, f_k is
    constant (g_mid - J mid), the plain midpoint linearization.
    """
    if mid is None:
        mid = 0.5 * (rbar[:-1] + rbar[1:])
    g_hat = np.asarray(g_mid, float) / a0
    J_hat = np.asarray(J_mid, float) * t0 * t0
    fm = g_hat - np.einsum("kij,kj->ki", J_hat, mid)
    if g_nodes is None:
        f0 = f1 = fm
        a1 = a2 = None
    else:
        gn = np.asarray(g_nodes, float) / a0
        f0 = gn[:-1] - np.einsum("kij,kj->ki", J_hat, rbar[:-1])
        f1 = gn[1:] - np.einsum("kij,kj->ki", J_hat, rbar[1:])
        a1 = (-3.0 * f0 + 4.0 * fm - f1) / h
        a2 = (2.0 * f0 - 4.0 * fm + 2.0 * f1) / (h * h)
    glide0 = np.linalg.norm(rbar - r0, axis=1) <= glide_r
    glidef = np.linalg.norm(rbar - rf, axis=1) <= glide_r
    glide0[0] = True
    glidef[-1] = True
    ea = np.exp(-zbar)
    Phi, Gm, Gp, c = foh_discretize(J_hat, f0, omega_hat, h, a1, a2)
    return {
        "h": h, "cm": h * t0 * a0 / (2.0 * v_ex), "zdry": zdry,
        "r0": r0, "rf": rf, "n0": n0, "nf": nf,
        "Phi": Phi, "Gm": Gm, "Gp": Gp, "c": c, "J_hat": J_hat, "f0": f0, "fm": fm, "f1": f1,
        "ta": ea, "tb": ea * (1.0 + zbar),
        "glide0": glide0, "glidef": glidef, "cruise": ~(glide0 | glidef),
        "fn": fn, "fcc": np.einsum("ij,ij->i", fn, fc) + d_safe,
        "rbar": rbar, "delta": delta,
    }


def dynamics_defect(d: dict, r_new: np.ndarray, mid_new: np.ndarray, g_nodes_hat: np.ndarray,
                    g_mid_hat: np.ndarray) -> float:
    """Nonlinear dynamics defect of a subproblem solution (scaled units, the nu norm).

    The transcription is exact for the gravity model f_k(s) + J_k r under FOH u, so the residual
    the true dynamics leave is the model error at the solution: dg = g(p) - f_k - J_k p at the
    solution's nodes and midpoints p (r_new (N+1,3), mid_new (N,3) km; true gravity there g_nodes_hat,
    g_mid_hat in u_max units), Simpson-averaged over the interval and mapped through the interval's
    constant-input response (Gm + Gp): defect = max_k |(Gm_k + Gp_k) dg_k|."""
    J = d["J_hat"]
    d0 = g_nodes_hat[:-1] - d["f0"] - np.einsum("kij,kj->ki", J, r_new[:-1])
    dm = g_mid_hat - d["fm"] - np.einsum("kij,kj->ki", J, mid_new)
    d1 = g_nodes_hat[1:] - d["f1"] - np.einsum("kij,kj->ki", J, r_new[1:])
    dg = (d0 + 4.0 * dm + d1) / 6.0
    dx = np.einsum("kij,kj->ki", d["Gm"] + d["Gp"], dg)
    return float(np.linalg.norm(dx, axis=1).max())


_OK = ("optimal", "optimal_inaccurate")


def solve_hop(
    r0: np.ndarray,
    rf: np.ndarray,
    n0: np.ndarray,
    nf: np.ndarray,
    tf_s: float,
    r_ref: np.ndarray,
    z_ref: np.ndarray | None,
    gravity: Any,
    shape: Shape,
    spacecraft: Any,
    settings: Any,
    omega: float,
    trust_init_km: float | None = None,
    v_ref: np.ndarray | None = None,
    mission_id: str = "",
    seed: int | None = None,
    init: str = "",
    replay: bool = True,
    solver_opts: dict | None = None,
    polish: int = 1,
) -> HopSolution:
    """Fuel-optimal hop from r0 to rf in tf_s seconds by SCP around the reference r_ref.

    r0, rf: (3,) km departure / arrival sites; n0, nf: (3,) outward unit site normals.
    tf_s: time of flight, s.  r_ref: (N+1,3) km position reference (N = len(r_ref) - 1, the paper's
    N = 300 is ``settings.n_intervals``; the reference decides N).  z_ref: (N+1,) log-mass
    reference ln(m/kg), or None for the straight line ln m_wet -> ln m_dry.  v_ref: (N+1,3) km/s
    reference velocities, used only to place the first iteration's interval midpoints (cubic
    Hermite); default: finite differences of r_ref.
    gravity: any object with ``field(P) -> (g km/s^2, J 1/s^2)``; shape: the polyhedron (km) used for
    the nearest-facet half-spaces and the exact clearance.  spacecraft: ``Spacecraft`` (m_wet_kg,
    m_dry_kg, thrust_max_kN, isp_s, g0_m_s2) or an equivalent dict; settings: ``SCPSettings`` or the
    config ``scp`` dict.  omega: rotation rate about +z, rad/s.  trust_init_km: first trust radius
    (default settings.trust_init_km).  replay: also replay the thrust open-loop (RK4, FOH u) on
    ``gravity`` and store the terminal miss.  polish: after convergence, this many extra
    subproblems re-linearized at the converged trajectory (gravity model and nearest facets from the
    final geometry; recorded in the log with ``polish=True``, not counted in ``iterations``; a failed
    polish keeps the converged iterate).  The convergence test allows the last iterate to move ~10 m
    from its reference, and the unstable near-surface dynamics amplify that model error into
    tens of metres of open-loop replay miss; one polish pass cuts it to about a metre.
    solver_opts: Clarabel settings (e.g. ``tol_gap_abs``), plus ``backend`` ("clarabel" | "cvxpy").
    """
    from hoplib.geometry import nearest_facet, signed_clearance

    t_wall0 = time.perf_counter()
    r0 = np.asarray(r0, float).reshape(3)
    rf = np.asarray(rf, float).reshape(3)
    n0 = np.asarray(n0, float).reshape(3)
    nf = np.asarray(nf, float).reshape(3)
    n0 = n0 / np.linalg.norm(n0)
    nf = nf / np.linalg.norm(nf)
    r_ref = np.asarray(r_ref, float)
    if r_ref.ndim != 2 or r_ref.shape[1] != 3 or len(r_ref) < 3:
        raise ValueError(f"r_ref must be (N+1, 3) km with N >= 2, got shape {r_ref.shape}")
    if not np.all(np.isfinite(r_ref)):
        raise ValueError("r_ref contains non-finite values")
    if not (np.isfinite(tf_s) and tf_s > 0):
        raise ValueError(f"tf_s must be a positive number of seconds, got {tf_s}")
    N = len(r_ref) - 1

    m_wet = float(_get(spacecraft, "m_wet_kg"))
    m_dry = float(_get(spacecraft, "m_dry_kg"))
    t_max = float(_get(spacecraft, "thrust_max_kN"))
    v_ex = float(_get(spacecraft, "isp_s")) * float(_get(spacecraft, "g0_m_s2", 9.80665)) / 1000.0
    if not (m_wet > m_dry > 0 and t_max > 0 and v_ex > 0):
        raise ValueError("spacecraft needs m_wet_kg > m_dry_kg > 0, thrust_max_kN > 0, isp_s > 0")
    a0 = t_max / m_wet
    t0 = math.sqrt(1.0 / a0)
    vs = 1.0 / t0
    h = tf_s / N / t0
    omega_hat = omega * t0
    zdry = math.log(m_dry / m_wet)

    S = settings
    cos_alpha = math.cos(math.radians(float(_get(S, "glide_slope_deg"))))
    solver_opts = dict(solver_opts or {})
    backend = solver_opts.pop("backend", "clarabel")
    sub = get_subproblem(N, omega_hat, cos_alpha, float(_get(S, "pointing_cos")),
                         float(_get(S, "w_virtual")), float(_get(S, "w_slack")), backend=backend)
    d_safe = float(_get(S, "d_safe_km"))
    glide_r = float(_get(S, "glide_radius_km"))
    t_min, t_maxr = float(_get(S, "trust_min_km")), float(_get(S, "trust_max_km"))
    shrink, grow = float(_get(S, "trust_shrink")), float(_get(S, "trust_grow"))
    tol_r, tol_nu, tol_s = (float(_get(S, "tol_position_km")), float(_get(S, "tol_virtual")),
                            float(_get(S, "tol_slack_km")))
    max_it = int(_get(S, "max_iterations"))
    delta = float(trust_init_km if trust_init_km is not None else _get(S, "trust_init_km"))

    if z_ref is None:
        zbar = np.linspace(0.0, zdry, N + 1)
    else:
        z_ref = np.asarray(z_ref, float).reshape(-1)
        if len(z_ref) != N + 1:
            raise ValueError(f"z_ref must have N+1 = {N + 1} entries, got {len(z_ref)}")
        zbar = z_ref - math.log(m_wet)
    rbar = r_ref.copy()
    dt = tf_s / N
    t_nodes = np.linspace(0.0, tf_s, N + 1)
    if v_ref is not None:
        vbar = np.asarray(v_ref, float)
        if vbar.shape != rbar.shape:
            raise ValueError(f"v_ref must be (N+1,3) = {rbar.shape} km/s, got {vbar.shape}")
    else:
        vbar = np.gradient(rbar, t_nodes, axis=0)

    def sample(rr: np.ndarray, vv: np.ndarray):
        """Gravity at the nodes and the Hermite midpoints of (rr, vv): one field call."""
        mm = hermite_midpoints(rr, vv, dt)
        g_all, J_all = gravity.field(np.vstack([rr, mm]))
        return mm, np.asarray(g_all[: N + 1]), np.asarray(g_all[N + 1 :]), np.asarray(J_all[N + 1 :])

    mid, g_nodes, g_mid, J_mid = sample(rbar, vbar)
    log: list[dict] = []
    status = "max_iterations"
    converged = False
    state: dict[str, Any] = {"rbar": rbar, "zbar": zbar, "mid": mid, "g_nodes": g_nodes, "g_mid": g_mid,
                             "J_mid": J_mid, "delta": delta, "prev_defect": math.inf, "best": None}

    def iterate(it: int, polish_pass: bool) -> tuple[dict, bool | None]:
        """One SCP iteration from the current reference; returns (record, converged?) with None for
        a failed solve.  Updates the reference, the trust radius and the best iterate."""
        t_it = time.perf_counter()
        rb, zb, dl = state["rbar"], state["zbar"], state["delta"]
        _, fn, fc, _ = nearest_facet(shape, rb)
        d = subproblem_data(rb, zb, state["g_mid"], state["J_mid"], r0, rf, n0, nf, fn, fc, h, t0, a0, v_ex,
                            zdry, d_safe, glide_r, dl, omega_hat, mid=state["mid"], g_nodes=state["g_nodes"])
        solver_status, solve_s, x = sub.solve(d, **solver_opts)
        rec: dict[str, Any] = {"iteration": it, "trust_km": dl, "solver_status": solver_status,
                               "solve_s": solve_s, "n_glide": int((~d["cruise"]).sum()),
                               "polish": polish_pass}
        if solver_status not in _OK or x is None:
            rec.update(fuel=math.nan, virtual=math.nan, slack=math.nan, objective=math.nan,
                       max_nu=math.nan, max_s=math.nan, dr_mean_km=math.nan, defect=math.nan,
                       fuel_kg=math.nan, total_s=time.perf_counter() - t_it)
            state["delta"] = max(t_min, dl * shrink)
            return rec, None
        R, V, U, Sg, Zv, NU, SL = (x[k] for k in ("r", "v", "u", "sigma", "z", "nu", "s"))
        dr_mean = float(np.linalg.norm(R - rb) / N)
        max_nu = float(np.linalg.norm(NU, axis=1).max())
        max_s = float(np.max(SL))
        mid_n, gn_n, gm_n, Jm_n = sample(R, V * vs)
        defect = dynamics_defect(d, R, mid_n, gn_n / a0, gm_n / a0)
        rec.update(
            fuel=float(-Zv[-1]), virtual=float(np.abs(NU).sum()), slack=float(SL.sum()),
            objective=float(x["objective"]), max_nu=max_nu, max_s=max_s, dr_mean_km=dr_mean, defect=defect,
            fuel_kg=float(m_wet * (1.0 - math.exp(Zv[-1]))),
        )
        state.update(best={"R": R.copy(), "V": V.copy(), "U": U.copy(), "S": Sg.copy(), "Z": Zv.copy()},
                     rbar=R.copy(), zbar=Zv.copy(), mid=mid_n, g_nodes=gn_n, g_mid=gm_n, J_mid=Jm_n)
        # trust-region update keyed on the nonlinear defect
        if it > 1 or trust_init_km is not None:
            dl = dl * (shrink if defect >= state["prev_defect"] else grow)
        state["delta"] = min(max(dl, t_min), t_maxr)
        state["prev_defect"] = defect
        rec["total_s"] = time.perf_counter() - t_it
        ok = dr_mean < tol_r and max_nu < tol_nu and max_s < tol_s and solver_status == "optimal"
        return rec, ok

    fails = 0
    n_iter = 0
    for it in range(1, max_it + 1):
        rec, ok = iterate(it, False)
        log.append(rec)
        n_iter = it
        nan = float("nan")
        _log.info("%s seed %s t_f %.2f h: iteration %d, %s, dr %.3g km, defect %.3g, trust %.3g km, %.2f s",
                  mission_id or "-", seed, tf_s / 3600.0, it, rec.get("solver_status"),
                  rec.get("dr_mean_km", nan), rec.get("defect", nan), rec.get("trust_km", nan),
                  rec.get("total_s", nan))
        if ok is None:
            fails += 1
            if fails >= 3 and state["best"] is None:
                status = "solver_failed"
                break
            continue
        fails = 0
        if ok:
            status = "converged"
            converged = True
            break
    else:
        status = "max_iterations" if state["best"] is not None else "solver_failed"
    if state["best"] is None:
        status = "solver_failed"
    if converged:
        for j in range(int(polish)):
            keep = state["best"]
            rec, ok = iterate(n_iter + 1 + j, True)
            log.append(rec)
            if ok is None:  # a failed polish keeps the converged iterate
                state["best"] = keep
                break
            if rec["dr_mean_km"] < 0.1 * tol_r:  # settled: further passes change nothing
                break
    best = state["best"]

    t = t_nodes
    if best is None:
        nanv = np.full((N + 1, 3), np.nan)
        return HopSolution(t, r_ref.copy(), nanv, np.full(N + 1, np.nan), nanv, nanv,
                           np.full(N + 1, np.nan), math.nan, n_iter, False, status, log, tf_s,
                           mission_id, seed, init, omega_rad_s=omega, v_ex_kms=v_ex)
    R, V, U, Sg, Zv = best["R"], best["V"] * vs, best["U"] * a0, best["S"] * a0, best["Z"]
    m = m_wet * np.exp(Zv)
    clear = signed_clearance(shape, R)
    cruise = (np.linalg.norm(R - r0, axis=1) > glide_r) & (np.linalg.norm(R - rf, axis=1) > glide_r)
    sol = HopSolution(
        t=t, r=R, v=V, m=m, T=m[:, None] * U, u=U, sigma=Sg, fuel_kg=float(m_wet - m[-1]),
        iterations=n_iter, converged=converged, status=status, log=log, tf_s=float(tf_s),
        mission_id=mission_id, seed=seed, init=init,
        min_clearance_km=float(np.min(clear)),
        min_clearance_cruise_km=float(np.min(clear[cruise])) if cruise.any() else math.nan,
        omega_rad_s=float(omega), v_ex_kms=v_ex,
    )
    if replay:
        from hoplib.dynamics import replay as _replay

        sol.replay_miss_km, sol.replay_vmiss_kms, _, _ = _replay(sol, gravity)
    if log:
        log[-1]["wall_s"] = time.perf_counter() - t_wall0
    return sol
