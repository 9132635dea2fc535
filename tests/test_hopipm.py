"""The hop interior-point method (hoplib.scp.ipm, ``scp.conic_solver: hopipm``) against Clarabel on
the SCP's own subproblems (stand-in body without the PDS files), on an infeasible and on degenerate
subproblems, and on a small second-order cone program with a known solution."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp

from hoplib.config import BodyParams, SCPSettings, Spacecraft
from hoplib.models.body import mission_catalog
from hoplib.scp import Formulation, HopModels, HopProblem, Reference, families, solve_hop
from hoplib.scp.families import Layout
from hoplib.scp.ipm import IPMSettings, solve_socp
from hoplib.scp.subproblem import (
    assemble,
    assembled_violations,
    cone_rows,
    layout_of,
    solve_clarabel,
    solve_conic,
    solve_hopipm,
)

N = 24


@pytest.fixture(scope="module")
def captured(core_shape, config):
    """The subproblems of one Clarabel SCP solve of M08 at 1.5 h (N = 24) per formulation:
    list of (formulation, families, weights, data)."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    bp = BodyParams.from_config(config["body"])
    cat = mission_catalog(core_shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    m = cat["M08"]
    models = HopModels(PolyhedralGravity(core_shape, bp.density_kg_m3), core_shape)
    out = []
    for name in ("safe", "paper"):
        st = dataclasses.replace(SCPSettings.from_config(config["scp"]), formulation=name,
                                 conic_solver="clarabel", n_intervals=N)
        f = Formulation.from_settings(st)
        prob = HopProblem.build((m.origin.position, m.origin.normal, m.target.position, m.target.normal),
                                1.5 * 3600.0, N, Spacecraft.from_config(config["spacecraft"]), bp.omega_rad_s,
                                m.id, 0)
        seen: list = []
        solve_hop(prob, Reference(np.linspace(m.origin.position, m.target.position, N + 1)), models, f,
                  audit=False, observer=seen.append)
        fams = families(f.cos_alpha, f.pointing_cos)
        out += [(name, fams, f.weights, d) for d in seen]
    assert len(out) >= 4
    return out


def test_matches_clarabel_on_scp_subproblems(captured):
    """Reference: Clarabel (defaults) on the same assembled subproblem.  Wherever Clarabel ends
    "optimal", the method ends "optimal" on its own (no fallback), with the objective within 1e-6
    relative, the final log-mass within 1e-6 and every node position within 5 m, and its
    point satisfies every family's rows to Clarabel's level (total violation below 1e-6)."""
    n_opt = 0
    for _name, fams, w, d in captured:
        c_status, _, c = solve_clarabel(fams, d, w)
        status, _, x = solve_hopipm(fams, d, w, {"fallback": False})
        if c_status != "optimal":
            continue
        n_opt += 1
        assert status == "optimal" and x is not None and not x["solver_fallback"]
        assert x["ipm_iterations"] > 0
        assert abs(x["objective"] - c["objective"]) <= 1e-6 * max(1.0, abs(c["objective"]))
        assert abs(x["z"][-1] - c["z"][-1]) <= 1e-6
        # km: 5 m (Clarabel's own default answer is up to 1.2 m from its 1e-12 answer on these)
        assert np.abs(x["r"] - c["r"]).max() <= 5e-3
        viol = assembled_violations(fams, d, x["x"])
        assert max(viol.values()) <= 1e-6, viol
    assert n_opt >= 4


def test_dual_is_a_certificate_of_optimality(captured):
    """At the method's optimum the dual z satisfies A'z + q = 0 and the gap q'x + b'z vanishes
    (both relative to the data's size), and z lies in the dual cones."""
    name, fams, w, d = captured[-1]
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    q = lay.objective(*w)
    status, _, x = solve_hopipm(fams, d, w, {"fallback": False})
    assert status == "optimal"
    z = x["dual"]
    m0, n_l, _ = cone_rows(asm)
    assert np.abs(asm.A.T @ z + q).max() <= 1e-7 * np.abs(q).max()
    assert abs(q @ x["x"] + asm.b @ z) <= 1e-7 * max(1.0, abs(x["objective"]))
    assert z[m0:m0 + n_l].min() >= -1e-9
    zq = z[m0 + n_l:].reshape(-1, 4)
    assert (zq[:, 0] - np.linalg.norm(zq[:, 1:], axis=1)).min() >= -1e-9


def test_infeasible_subproblem_gives_a_certificate(captured):
    """A zero trust radius with a trust centre off the straight line: r_k is pinned to rbar_k, and
    the boundary rows r_0 = r0 cannot hold when rbar_0 is moved away from r0.  The method ends
    "infeasible" with y, b'y = -1 and A'y ~ 0 (a Farkas certificate: no x with A x + s = b, s in K);
    Clarabel agrees that the subproblem is infeasible."""
    _name, fams, w, d = captured[0]
    rbar = np.array(d.rbar, float).copy()
    rbar[0] = rbar[0] + 0.5
    d = dataclasses.replace(d, rbar=rbar, delta=0.01)
    c_status, _, _ = solve_clarabel(fams, d, w)
    assert c_status == "infeasible"
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    m0, n_l, n_soc = cone_rows(asm)
    res = solve_socp(asm.A, asm.b, lay.objective(*w), (m0, n_l, n_soc), lay, d.m)
    assert res.status == "infeasible"
    y = res.z
    assert asm.b @ y == pytest.approx(-1.0)
    assert np.abs(asm.A.T @ y).max() <= 1e-6
    # y in the dual cone: nonnegative rows >= 0, each SOC(4) part in the cone
    assert y[m0:m0 + n_l].min() >= -1e-9
    yq = y[m0 + n_l:].reshape(-1, 4)
    assert (yq[:, 0] - np.linalg.norm(yq[:, 1:], axis=1)).min() >= -1e-9
    # through the registry: not optimal, so Clarabel solves it again and says infeasible too
    status, _, out = solve_conic("hopipm", fams, d, w)
    assert status == "infeasible"


def test_degenerate_duplicated_rows(captured):
    """Every equality row and every cone written twice (a rank-deficient equality block and
    duplicated cones): the same optimum as Clarabel's on the original problem, "optimal"."""
    _name, fams, w, d = captured[1]
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    m0, n_l, n_soc = cone_rows(asm)
    A = asm.A.tocsr()
    eq, nn, so = slice(0, m0), slice(m0, m0 + n_l), slice(m0 + n_l, A.shape[0])
    A2 = sp.vstack([A[eq], A[eq], A[nn], A[nn], A[so], A[so]]).tocsc()
    b2 = np.concatenate([asm.b[eq], asm.b[eq], asm.b[nn], asm.b[nn], asm.b[so], asm.b[so]])
    q = lay.objective(*w)
    res = solve_socp(A2, b2, q, (2 * m0, 2 * n_l, 2 * n_soc), lay, d.m)
    c_status, _, c = solve_clarabel(fams, d, w)
    assert c_status == "optimal"
    assert res.status == "optimal"
    assert abs(q @ res.x - c["objective"]) <= 1e-6 * max(1.0, abs(c["objective"]))


def test_zero_trust_radius_at_a_feasible_centre(captured):
    """Trust radius 0 about Clarabel's own optimal positions: every r_k is pinned (the trust cones
    hold with s on their boundary apex, a degenerate optimum without a strictly feasible point).
    The method reaches Clarabel's objective to 1e-6 relative, "optimal" or "optimal_inaccurate"
    wherever Clarabel does."""
    _name, fams, w, d = captured[1]
    _, _, c = solve_clarabel(fams, d, w)
    d0 = dataclasses.replace(d, rbar=c["r"].copy(), delta=0.0)
    c_status, _, c0 = solve_clarabel(fams, d0, w)
    status, _, x = solve_hopipm(fams, d0, w, {"fallback": False})
    if c_status in ("optimal", "optimal_inaccurate"):
        assert status in ("optimal", "optimal_inaccurate")
        assert abs(x["objective"] - c0["objective"]) <= 1e-6 * max(1.0, abs(c0["objective"]))


def test_analytic_socp():
    """Reference: min -x1 - x2 s.t. ||(x1, x2, x3)|| <= 1, x3 = 0.5, x1 >= 0 (the cone written as
    one SOC(4) with a constant head).  On the disc of radius sqrt(1 - 0.25) the linear objective is
    least at x1 = x2 = sqrt(0.75 / 2) (the direction of (1, 1)), objective -sqrt(1.5)."""
    # rows: zero (x3 = 0.5), nonneg (-x1 <= 0), SOC (1, -x1, -x2, -x3)
    A = sp.csc_matrix(np.array([[0, 0, 1.0], [-1.0, 0, 0], [0, 0, 0], [-1.0, 0, 0], [0, -1.0, 0],
                                [0, 0, -1.0]]))
    b = np.array([0.5, 0.0, 1.0, 0.0, 0.0, 0.0])
    q = np.array([-1.0, -1.0, 0.0])
    res = solve_socp(A, b, q, (1, 1, 1), Layout(0, 0), 1, IPMSettings(equilibrate_iters=0))
    assert res.status == "optimal"
    a = np.sqrt(0.375)
    np.testing.assert_allclose(res.x, [a, a, 0.5], atol=1e-4)  # x error ~ sqrt(gap) on a curved boundary
    assert q @ res.x == pytest.approx(-np.sqrt(1.5), abs=1e-8)
    # the dual closes the gap: q'x + b'z = 0
    assert abs(q @ res.x + b @ res.z) <= 1e-7


def test_fallback_counted_on_a_forced_failure(captured):
    """With one interior-point iteration allowed the method cannot end "optimal": the registry
    hands the subproblem to Clarabel, whose answer comes back marked solver_fallback True."""
    _name, fams, w, d = captured[0]
    status, _, x = solve_conic("hopipm", fams, d, w, {"max_iter": 1})
    c_status, _, c = solve_clarabel(fams, d, w)
    assert status == c_status
    assert x["solver_fallback"] is True and x["ipm_status"] != "optimal"
    assert x["objective"] == c["objective"]
    with pytest.raises(AttributeError):
        solve_conic("hopipm", fams, d, w, {"no_such_setting": 1})





def test_scp_solve_with_hopipm_matches_clarabel(core_shape, config):
    """The whole SCP solve of M08 at 1.5 h (N = 24, paper formulation) with scp.conic_solver hopipm:
    the same status and iteration count as with Clarabel, the fuel within 1 g, and every iteration
    record carries solver_fallback (a bool; their sum is the job's fallback count)."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    bp = BodyParams.from_config(config["body"])
    cat = mission_catalog(core_shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    m = cat["M08"]
    models = HopModels(PolyhedralGravity(core_shape, bp.density_kg_m3), core_shape)
    sols = {}
    for solver in ("clarabel", "hopipm"):
        st = dataclasses.replace(SCPSettings.from_config(config["scp"]), formulation="paper",
                                 conic_solver=solver, n_intervals=N)
        prob = HopProblem.build((m.origin.position, m.origin.normal, m.target.position, m.target.normal),
                                1.5 * 3600.0, N, Spacecraft.from_config(config["spacecraft"]), bp.omega_rad_s,
                                m.id, 0)
        sols[solver] = solve_hop(prob, Reference(np.linspace(m.origin.position, m.target.position, N + 1)),
                                 models, Formulation.from_settings(st), audit=False)
    a, b = sols["clarabel"], sols["hopipm"]
    assert b.status == a.status and b.iterations == a.iterations
    assert abs(b.fuel_kg - a.fuel_kg) <= 1e-3
    assert all(isinstance(r["solver_fallback"], bool) for r in b.log)
    assert not any(r["solver_fallback"] for r in a.log)


def _random_kkt(rng, n_var, n_row, density, delta):
    """A random quasi-definite K = [[delta I, A'], [A, -H]] (A n_row x n_var of the given density, H
    diagonal in [0.1, 2]): (K, its upper triangle U with sorted indices, the pivot signs)."""
    A = sp.random(n_row, n_var, density=density, random_state=rng, format="csc")
    K = sp.bmat([[sp.eye(n_var) * delta, A.T], [A, -sp.diags(rng.uniform(0.1, 2.0, n_row))]]).tocsc()
    U = sp.triu(K).tocsc()
    U.sort_indices()
    return K, U, np.r_[np.ones(n_var), -np.ones(n_row)]


def test_static_factorization_equals_the_tree_walking_one():
    """Reference: the up-looking LDL' of Davis (2006, Ch. 4) that walks the elimination tree
    (:func:`ldl_numeric`).  The factorization on the precomputed pattern of L
    (:func:`ldl_numeric_static`) makes the same updates in another order: the same L, D to rounding,
    the same regularized pivots, and L D L' reproduces the quasi-definite matrix."""
    from hoplib.scp.ipm_ldl import ldl_numeric, ldl_numeric_static, ldl_pattern, ldl_symbolic

    K, U, signs = _random_kkt(np.random.default_rng(3), 40, 25, 0.15, 1e-3)
    N = K.shape[0]
    Kp, Ki = U.indptr.astype(np.int64), U.indices.astype(np.int64)
    parent, Lp = ldl_symbolic(N, Kp, Ki)
    Li0, Lx0, D0, nr0 = ldl_numeric(N, Kp, Ki, U.data, parent, Lp, signs, 1e-13, 2e-7)
    Li, Rp, Rc, Rq = ldl_pattern(N, Kp, Ki, parent, Lp)
    Lx, D, nr = ldl_numeric_static(N, Kp, Ki, U.data, Lp, Li, Rp, Rc, Rq, signs, 1e-13, 2e-7)
    L0 = sp.csc_matrix((Lx0, Li0, Lp), shape=(N, N)) + sp.eye(N)
    L = sp.csc_matrix((Lx, Li, Lp), shape=(N, N)) + sp.eye(N)
    assert nr == nr0
    np.testing.assert_allclose(D, D0, rtol=1e-12)
    assert abs(L - L0).max() < 1e-12
    np.testing.assert_allclose((L @ sp.diags(D) @ L.T).toarray(), K.toarray(), atol=1e-12)
    assert np.all(np.diff(Li[Lp[0]:Lp[1]]) > 0)  # rows ascending within a column


def _newton_pair(A, cones, lay, m_interior, rng, st):
    """The Newton systems of A, condensed and not (:mod:`hoplib.scp.ipm_kkt`), factored for one random
    interior NT scaling with the settings st: (uncondensed, condensed, w2_l, W2)."""
    from hoplib.scp.ipm import NewtonSystem
    from hoplib.scp.ipm_cones import nt_scaling, soc_square
    from hoplib.scp.ipm_kkt import kkt_structure

    m0, n_l, n_soc = cones
    n, m = A.shape[1], A.shape[0]

    def soc_point():
        v = rng.standard_normal((n_soc, 4))
        v[:, 0] = np.linalg.norm(v[:, 1:], axis=1) * rng.uniform(1.01, 3.0, n_soc)
        return v

    s_l, z_l = rng.uniform(1e-3, 1.0, n_l), rng.uniform(1e-3, 1.0, n_l)
    w_l, W, _, _, _ = nt_scaling(s_l, z_l, soc_point(), soc_point())
    w2_l, W2 = w_l * w_l, soc_square(W)
    out = []
    for condense in (False, True):
        ks = kkt_structure(A, m0, n_l, n_soc, lay, m_interior, condense)
        nt = NewtonSystem(A, ks, cones, st, np.zeros(n), np.zeros(m))
        nt.factor(w2_l, W2)
        out.append(nt)
    return out[0], out[1], w2_l, W2


def test_condensed_newton_system_gives_the_same_direction(captured):
    """Reference: the Newton system with every row in it, and a dense solve of the unregularized
    K0 = [[0, A'], [A, -W'W]].  Condensing the nonnegative rows of one or two entries out of the
    factored system (all the slack, bound and clearance-slack rows of the hop) leaves a smaller system
    (fewer unknowns, fewer entries of L) whose one solve (no refinement) is the same direction of
    the regularized system to 1e-10 relative (a regularization of 1e-4, so that the comparison is
    not of rounding errors amplified by the condition), and whose refined solve at the default
    regularization is K0's to 1e-10."""
    _name, fams, _w, d = captured[0]
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    A = sp.csc_matrix(asm.A)
    A.sort_indices()
    cones = cone_rows(asm)
    n, m = A.shape[1], A.shape[0]
    rng = np.random.default_rng(7)
    full, cond, w2_l, W2 = _newton_pair(A, cones, lay, d.m, rng, IPMSettings(static_reg=1e-4, refine_steps=0))
    n_short = int((np.diff(A.tocsr().indptr)[cones[0]:cones[0] + cones[1]] <= 2).sum())
    assert n_short > 0 and len(cond.ks.crow) == n_short
    assert len(cond.ks.perm) == n + m - n_short and len(full.ks.perm) == n + m
    assert cond.ks.nnz_l < full.ks.nnz_l
    rx, rz = rng.standard_normal(n), rng.standard_normal(m)
    d_full = np.concatenate(full.solve(rx, rz))
    d_cond = np.concatenate(cond.solve(rx, rz))
    assert np.abs(d_cond - d_full).max() <= 1e-10 * np.abs(d_full).max()
    m0, n_l, _ = cones
    H = sp.block_diag([sp.csc_matrix((m0, m0)), sp.diags(w2_l), *W2]).tocsc()
    K0 = sp.bmat([[None, A.T], [A, -H]]).toarray()
    exact = np.linalg.solve(K0, np.concatenate([rx, rz]))
    _, cond, _, _ = _newton_pair(A, cones, lay, d.m, np.random.default_rng(7), IPMSettings())
    d_ref = np.concatenate(cond.solve(rx, rz))
    assert np.abs(d_ref - exact).max() <= 1e-10 * np.abs(exact).max()


def test_condensed_and_full_newton_systems_solve_alike(captured):
    """Reference: the method with the full Newton system (``condense=False``) and Clarabel.  With the
    short nonnegative rows condensed out (the default) every captured subproblem ends with the same
    status, the objective within 1e-8 relative of the full system's and 1e-6 of Clarabel's."""
    for _name, fams, w, d in captured:
        lay = layout_of(d)
        asm = assemble(fams, lay, d)
        q = lay.objective(*w)
        args = (asm.A, asm.b, q, cone_rows(asm), lay, d.m)
        a = solve_socp(*args, settings=IPMSettings(condense=False))
        b = solve_socp(*args)
        assert a.status == b.status
        c_status, _, c = solve_clarabel(fams, d, w)
        if b.status == "optimal":
            assert abs(q @ b.x - q @ a.x) <= 1e-8 * max(1.0, abs(q @ a.x))
            if c_status == "optimal":
                assert abs(q @ b.x - c["objective"]) <= 1e-6 * max(1.0, abs(c["objective"]))


def test_refinement_tolerance_far_and_near():
    """The refined solves stop at refine_far_tol while mu >= refine_far_mu (the first iterations),
    then at min(refine_cap, refine_mu mu), at least refine_tol; refine_far_mu inf: the second rule
    throughout."""
    from hoplib.scp.ipm import refinement_tol

    st = IPMSettings()
    assert refinement_tol(st, 1e3) == refinement_tol(st, st.refine_far_mu) == st.refine_far_tol
    assert refinement_tol(st, 0.5 * st.refine_far_mu) == st.refine_cap
    assert refinement_tol(st, 1e-7) == pytest.approx(st.refine_mu * 1e-7)
    assert refinement_tol(st, 1e-15) == st.refine_tol
    assert refinement_tol(dataclasses.replace(st, refine_far_mu=np.inf), 1e3) == st.refine_cap


def test_loose_refinement_far_from_the_optimum_keeps_the_answers(captured):
    """Reference: the method refining at min(refine_cap, refine_mu mu) throughout (refine_far_mu
    inf).  With the looser refinement of the first iterations (the default) every captured subproblem
    ends with the same status, the objective within 1e-6 relative, in fewer triangular solves over
    all of them."""
    passes = [0, 0]
    for _name, fams, w, d in captured:
        lay = layout_of(d)
        asm = assemble(fams, lay, d)
        q = lay.objective(*w)
        args = (asm.A, asm.b, q, cone_rows(asm), lay, d.m)
        a = solve_socp(*args, settings=IPMSettings(refine_far_mu=np.inf))
        b = solve_socp(*args)
        passes[0] += a.n_passes
        passes[1] += b.n_passes
        assert a.status == b.status
        if b.status == "optimal":
            assert abs(q @ b.x - q @ a.x) <= 1e-6 * max(1.0, abs(q @ a.x))
    assert passes[1] < passes[0]


def test_compiled_iteration_helpers():
    """Reference: the numpy expressions they replace in the iteration loop.  scaling_at gives
    nt_scaling's scaling and W'W, advance the step with s = 0 on the zero rows, finite_direction
    False on a NaN entry; the triangular solves (the diagonal fused into the forward pass) give the
    dense solve of L D L'."""
    from hoplib.scp.ipm_cones import nt_scaling, soc_square
    from hoplib.scp.ipm_ldl import ldl_numeric_static, ldl_pattern, ldl_solve, ldl_symbolic
    from hoplib.scp.ipm_step import advance, finite_direction, scaling_at

    rng = np.random.default_rng(5)
    m0, n_l, k = 3, 5, 4
    m = m0 + n_l + 4 * k

    def point():
        v = rng.uniform(0.1, 1.0, m)
        q = v[m0 + n_l:].reshape(k, 4)
        q[:, 0] = np.linalg.norm(q[:, 1:], axis=1) + rng.uniform(0.1, 1.0, k)
        return v

    s, z = point(), point()
    got = scaling_at(s, z, m0, n_l)
    want = nt_scaling(s[m0:m0 + n_l], z[m0:m0 + n_l], s[m0 + n_l:].reshape(k, 4), z[m0 + n_l:].reshape(k, 4))
    for a, b in zip(got[:5], want, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(got[5], want[0] ** 2)
    np.testing.assert_array_equal(got[6], soc_square(want[1]))
    x, dx = rng.standard_normal(7), rng.standard_normal(7)
    ds, dz = rng.standard_normal(m), rng.standard_normal(m)
    want_x, want_s, want_z = x + 0.3 * dx, s + 0.3 * ds, z + 0.3 * dz
    want_s[:m0] = 0.0
    advance(x, s, z, dx, ds, dz, 0.3, m0)
    for a, b in ((x, want_x), (s, want_s), (z, want_z)):
        np.testing.assert_array_equal(a, b)
    assert finite_direction(dx, dz, 0.1, 0.2)
    dz[2] = np.nan
    assert not finite_direction(dx, dz, 0.1, 0.2)
    assert not finite_direction(dx, np.zeros(m), np.inf, 0.0)
    K, U, signs = _random_kkt(rng, 30, 20, 0.2, 1e-2)
    N = K.shape[0]
    Kp, Ki = U.indptr.astype(np.int64), U.indices.astype(np.int64)
    parent, Lp = ldl_symbolic(N, Kp, Ki)
    Li, Rp, Rc, Rq = ldl_pattern(N, Kp, Ki, parent, Lp)
    Lx, D, _ = ldl_numeric_static(N, Kp, Ki, U.data, Lp, Li, Rp, Rc, Rq, signs, 1e-13, 2e-7)
    rhs = rng.standard_normal(N)
    np.testing.assert_allclose(ldl_solve(N, Lp, Li, Lx, D, rhs), np.linalg.solve(K.toarray(), rhs), rtol=1e-9,
                               atol=1e-9)


def test_refactoring_writes_every_scaled_entry(captured):
    """Reference: a Newton system made fresh for the second scaling.  The entries of K that are A's
    are written once, when the system is made; factoring again for another scaling rewrites all the
    others (diagonals, cone blocks, condensed terms), so that the values and the factor are the fresh
    system's, bit for bit."""
    _name, fams, _w, d = captured[0]
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    A = sp.csc_matrix(asm.A)
    A.sort_indices()
    cones = cone_rows(asm)
    _, used, _, _ = _newton_pair(A, cones, lay, d.m, np.random.default_rng(1), IPMSettings())
    _, fresh, w2_l, W2 = _newton_pair(A, cones, lay, d.m, np.random.default_rng(2), IPMSettings())
    used.factor(w2_l, W2)
    np.testing.assert_array_equal(used.Kx, fresh.Kx)
    np.testing.assert_array_equal(used.D, fresh.D)
    np.testing.assert_array_equal(used.Lx, fresh.Lx)
