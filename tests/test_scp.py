"""SCP for one hop (hoplib.scp): constraints, lossless relaxation, independent re-propagation, the
constraint families against their cvxpy twins, and the safe formulation's audit."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from hoplib.config import BodyParams, SCPSettings, Spacecraft
from hoplib.dynamics.propagation import hold_interpolate, rotating_acceleration
from hoplib.models.body import mission_catalog
from hoplib.models.geometry import signed_clearance
from hoplib.scp import (
    FAMILY_NAMES,
    Formulation,
    HopModels,
    HopProblem,
    Reference,
    build_data,
    families,
    foh_discretize,
    foh_interior,
    solve_clarabel,
    solve_cvxpy,
    solve_hop,
)
from hoplib.scp.loop import HopSolver, contraction_cap
from hoplib.scp.subproblem import assembled_violations, cvxpy_violations, layout_of

N_TEST = 60


@pytest.fixture(scope="module")
def shape(core_shape):
    """The mesh under test: the paper's Eros model, or the committed stand-in without the PDS files."""
    return core_shape


@pytest.fixture(scope="module")
def setup(shape, config):
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    sc = Spacecraft.from_config(config["spacecraft"])
    st = SCPSettings.from_config({**config["scp"], "formulation": "paper"})
    bp = BodyParams.from_config(config["body"])
    cat = mission_catalog(shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    grav = PolyhedralGravity(shape, bp.density_kg_m3)
    return {"sc": sc, "st": st, "bp": bp, "cat": cat, "grav": grav, "shape": shape,
            "models": HopModels(grav, shape)}


def _line(m, n):
    r0, rf = m.origin.position, m.target.position
    return r0 + np.linspace(0.0, 1.0, n + 1)[:, None] * (rf - r0)


def _problem(setup, m, tf_h, n):
    return HopProblem.build((m.origin.position, m.origin.normal, m.target.position, m.target.normal),
                            tf_h * 3600.0, n, setup["sc"], setup["bp"].omega_rad_s, m.id, 0)


@pytest.fixture(scope="module")
def m03(setup):
    """M03 (P1 -> P4) at 1.5 h from the straight line, N = 60, exact polyhedral gravity, paper formulation."""
    m = setup["cat"]["M03"]
    sol = solve_hop(_problem(setup, m, 1.5, N_TEST), Reference(_line(m, N_TEST), init="line"),
                    setup["models"], setup["st"])
    return m, sol


def test_converges_with_complete_log(m03):
    """Reference: the convergence rule of Sec. III-B applied to the recorded iterations."""
    _, sol = m03
    assert sol.status == "converged" and sol.converged and sol.formulation == "paper"
    main = [rec for rec in sol.log if not rec["polish"]]
    assert sol.iterations == len(main) <= 25
    assert len(sol.log) == len(main) + 1 and sol.log[-1]["polish"]  # one polish pass by default
    last = main[-1]
    assert last["dr_mean_km"] < 1e-2 and last["max_nu"] < 1e-3 and last["max_s"] < 1e-3
    assert sol.log[-1]["solver_status"] == "optimal" and sol.log[-1]["dr_mean_km"] < 1e-2
    keys = {"fuel", "virtual", "slack", "max_nu", "max_s", "trust_km", "dr_mean_km", "dr_max_km", "dr_rms_km",
            "defect", "solver_status", "solve_s", "total_s"}
    assert all(keys <= set(rec) for rec in sol.log)
    # the three position measures of one iterate are ordered: mean-Frobenius <= RMS <= max
    assert all(r["dr_mean_km"] <= r["dr_rms_km"] + 1e-15 <= r["dr_max_km"] + 2e-15 for r in sol.log)
    # trust rule: 20 km first, then x0.7 when the defect did not decrease, x1.2 otherwise, in [0.5, 15]
    tr = [rec["trust_km"] for rec in main]
    de = [rec["defect"] for rec in main]
    assert tr[0] == 20.0 and (len(tr) < 2 or tr[1] == 15.0)
    for i in range(1, len(tr) - 1):
        f = 0.7 if de[i] >= de[i - 1] else 1.2
        assert tr[i + 1] == pytest.approx(min(max(tr[i] * f, 0.5), 15.0), rel=1e-12)
    # every solve is audited, in the paper formulation too
    assert {"audit_ok", "audit_min_flown_cruise_km", "replay_miss_km"} <= set(sol.audit)


def test_replay_with_dop853_on_exact_polyhedron(m03, setup):
    """Reference: scipy DOP853 (rtol 1e-10) of the optimized FOH thrust acceleration on the exact
    polyhedral gravity, open loop from the departure site; and the audit's own RK4 replay miss.

    Measured below 4 m / 4 mm/s; asserted 20 m and 1 cm/s, against ~9.8 km travelled."""
    _, sol = m03
    grav = setup["grav"]
    om = setup["bp"].omega_rad_s
    uf = hold_interpolate(sol.t, sol.u)
    g, J = np.empty(3), np.empty((3, 3))

    def f(tt, x):
        grav.kernel(*grav.kernel_args, x[0], x[1], x[2], g, J)
        return np.concatenate([x[3:6], rotating_acceleration(x[:3], x[3:6], om) + g + uf(tt)])

    x = np.concatenate([sol.r[0], sol.v[0]])
    for k in range(len(sol.t) - 1):
        x = solve_ivp(f, (sol.t[k], sol.t[k + 1]), x, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
    assert np.linalg.norm(x[:3] - sol.r[-1]) < 0.020
    assert np.linalg.norm(x[3:]) < 1e-5
    assert abs(sol.replay_miss_km - np.linalg.norm(x[:3] - sol.r[-1])) < 0.005


def test_constraints_hold(m03, setup):
    """Reference: the OCP constraints of Sec. II-B evaluated on the solution, exact clearance from
    hoplib.models.geometry (point-triangle distances)."""
    m, sol = m03
    st, sc = setup["st"], setup["sc"]
    r0, rf = m.origin.position, m.target.position
    assert np.allclose(sol.r[0], r0, atol=1e-9) and np.allclose(sol.r[-1], rf, atol=1e-9)
    assert np.abs(sol.v[0]).max() < 1e-12 and np.abs(sol.v[-1]).max() < 1e-12
    assert sol.m[0] == pytest.approx(sc.m_wet_kg, abs=1e-9) and sol.m[-1] >= sc.m_dry_kg - 1e-9
    assert np.linalg.norm(sol.T, axis=1).max() <= sc.thrust_max_kN * (1 + 1e-6)
    for k, n in ((0, m.origin.normal), (-1, m.target.normal)):
        assert n @ sol.u[k] >= st.pointing_cos * np.linalg.norm(sol.u[k]) - 1e-12
    ca = math.cos(math.radians(st.glide_slope_deg))
    for site in (m.origin, m.target):
        d = sol.r - site.position
        near = np.linalg.norm(d, axis=1) < st.glide_radius_km - 0.05
        assert near.sum() >= 2
        assert np.all(ca * np.linalg.norm(d[near], axis=1) <= d[near] @ site.normal + 1e-7)
    cruise = (np.linalg.norm(sol.r - r0, axis=1) > st.glide_radius_km + 0.05) & (
        np.linalg.norm(sol.r - rf, axis=1) > st.glide_radius_km + 0.05)
    assert cruise.sum() > N_TEST // 2
    clear = signed_clearance(setup["shape"], sol.r[cruise])
    assert clear.min() >= st.d_safe_km - 0.005
    assert sol.min_clearance_cruise_km <= clear.min() + 1e-12
    assert sol.min_clearance_km == pytest.approx(signed_clearance(setup["shape"], sol.r).min())


def test_relaxation_tight_and_rocket_equation(m03, setup):
    """Reference: lossless convexification (|u| = sigma wherever sigma > 0) and the rocket equation
    m_f = m_wet exp(-Delta V / v_ex) with Delta V the trapezoid of |u| (the FOH sigma hold)."""
    _, sol = m03
    sc = setup["sc"]
    un = np.linalg.norm(sol.u, axis=1)
    on = sol.sigma > 1e-3 * sc.u_max_kms2
    assert on.any()
    assert np.max(np.abs(un[on] - sol.sigma[on])) < 1e-6 * sc.u_max_kms2
    dv = np.trapezoid(un, sol.t)
    assert sol.m[-1] == pytest.approx(sc.m_wet_kg * math.exp(-dv / sc.v_ex_kms), rel=1e-7)
    assert sol.fuel_kg == pytest.approx(sc.m_wet_kg - sol.m[-1], abs=1e-12)
    assert np.allclose(sol.T, sol.m[:, None] * sol.u, rtol=1e-12, atol=0)


def _data(setup, formulation_name, n=16, interior=2):
    """Subproblem data of M08 at 1.5 h on a straight-line reference (N = n)."""
    m = setup["cat"]["M08"]
    st = dataclasses.replace(setup["st"], formulation=formulation_name, interior_points=interior)
    f = Formulation.from_settings(st)
    solver = HopSolver(_problem(setup, m, 1.5, n), setup["models"], f)
    state = solver.initial_state(Reference(_line(m, n)))
    return f, build_data(solver.problem, f, state.ref, setup["shape"], 20.0)


@pytest.mark.parametrize("name", ["paper", "safe"])
def test_families_match_cvxpy_twins_one_by_one(setup, name):
    """Reference: each family's cvxpy twin (the constraints written as cvxpy expressions), compared
    through the total cone violation of that family at random points of the variable space and at
    the Clarabel solution (safe: interior FOH clearance points and gradient half-spaces)."""
    f, d = _data(setup, name)
    fams = families(f.cos_alpha, f.pointing_cos)
    assert [fam.name for fam in fams] == list(FAMILY_NAMES)
    rng = np.random.default_rng(7)
    lay = layout_of(d)
    for _ in range(3):
        x = rng.normal(size=lay.size)
        a, b = assembled_violations(fams, d, x), cvxpy_violations(fams, d, x)
        for fam in FAMILY_NAMES:
            assert a[fam] == pytest.approx(b[fam], rel=1e-9, abs=1e-12), fam
            assert a[fam] > 0 or fam in ("boundary",) or b[fam] == 0
    status, _, sol = solve_clarabel(fams, d, f.weights)
    assert status == "optimal"
    viol = cvxpy_violations(fams, d, sol["x"])
    assert max(viol.values()) < 1e-6


@pytest.mark.parametrize("name", ["paper", "safe"])
def test_clarabel_assembly_matches_cvxpy_model(setup, name):
    """Reference: the whole subproblem written in cvxpy (the families' twins), solved by Clarabel
    through cvxpy, at N = 16 on a straight-line reference."""
    f, d = _data(setup, name)
    fams = families(f.cos_alpha, f.pointing_cos)
    s1, _, x1 = solve_clarabel(fams, d, f.weights)
    s2, x2 = solve_cvxpy(fams, d, f.weights)
    assert s1 == s2 == "optimal"
    assert x1["objective"] == pytest.approx(x2["objective"], rel=1e-6, abs=1e-9)
    assert np.abs(x1["z"][-1] - x2["z"][-1]) < 1e-7
    assert np.abs(x1["r"] - x2["r"]).max() < 1e-3


def _augmented_ode(Jh, off, a1, a2, w, h, u0, u1, x0, tau):
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 0:3] = Jh + np.diag([w * w, w * w, 0.0])
    A[3, 4], A[4, 3] = 2 * w, -2 * w

    def f(t, x):
        u = u0 + (u1 - u0) * t / h
        return A @ x + np.concatenate([np.zeros(3), u + off + a1 * t + a2 * t * t])

    return A, solve_ivp(f, (0, tau * h), x0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]


def test_foh_discretization_against_expm_and_ode():
    """Reference: scipy.linalg.expm for Phi; DOP853 of x' = A x + B (u(t) + f(s)) with linear u(t)
    and quadratic forcing f(s) = off + a1 s + a2 s^2, at the node and at interior fractions."""
    rng = np.random.default_rng(3)
    Jh = rng.normal(size=(2, 3, 3)) * 0.01
    Jh = 0.5 * (Jh + Jh.transpose(0, 2, 1))
    off = rng.normal(size=(2, 3)) * 0.1
    a1, a2 = rng.normal(size=(2, 3)) * 0.2, rng.normal(size=(2, 3)) * 0.5
    w, h = 0.05, 0.3
    Phi, Gm, Gp, c = foh_discretize(Jh, off, w, h, a1, a2)
    (P1, M1, Q1, c1), (Pi, Gmi, Gpi, ci) = foh_interior(Jh, off, w, h, 3, (a1, a2, None))
    for k in range(2):
        u0, u1, x0 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=6)
        A, ref = _augmented_ode(Jh[k], off[k], a1[k], a2[k], w, h, u0, u1, x0, 1.0)
        assert np.allclose(Phi[k], scipy.linalg.expm(A * h), atol=1e-13)
        assert np.allclose(Phi[k] @ x0 + Gm[k] @ u0 + Gp[k] @ u1 + c[k], ref, atol=1e-11)
        assert np.allclose(P1[k] @ x0 + M1[k] @ u0 + Q1[k] @ u1 + c1[k], ref, atol=1e-11)
        for j, tau in enumerate((0.25, 0.5, 0.75)):
            _, rj = _augmented_ode(Jh[k], off[k], a1[k], a2[k], w, h, u0, u1, x0, tau)
            assert np.allclose(Pi[k, j] @ x0 + Gmi[k, j] @ u0 + Gpi[k, j] @ u1 + ci[k, j], rj, atol=1e-11)


def test_deterministic_and_failures_recorded(setup):
    """Reference: identical inputs give bit-identical outputs; a solver stopped after 2 interior-point
    iterations is recorded, the trust region shrinks, and the run ends as "solver_failed" (Clarabel: hopipm
    would hand the subproblem to its Clarabel fallback)."""
    m = setup["cat"]["M08"]
    st = dataclasses.replace(setup["st"], max_iterations=3, conic_solver="clarabel")
    prob, ref = _problem(setup, m, 1.5, 24), Reference(_line(m, 24))
    a = solve_hop(prob, ref, setup["models"], st, audit=False)
    b = solve_hop(prob, ref, setup["models"], st, audit=False)
    assert np.array_equal(a.r, b.r) and np.array_equal(a.u, b.u) and a.fuel_kg == b.fuel_kg
    bad = solve_hop(prob, ref, setup["models"], st, solver_opts={"max_iter": 2})
    assert bad.status == "solver_failed" and not bad.converged and bad.audit == {}
    assert len(bad.log) == 3 and all(rec["solver_status"] == "max_iterations" for rec in bad.log)
    assert [rec["trust_km"] for rec in bad.log] == pytest.approx([20.0, 14.0, 9.8])


def test_bad_input_is_named(setup):
    """Reference: the documented argument contract."""
    m = setup["cat"]["M08"]
    with pytest.raises(ValueError, match="r_ref"):
        Reference(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="tf_s"):
        _problem(setup, m, -1.0, 10)
    with pytest.raises(ValueError, match="z_ref"):
        Reference(_line(m, 10), z=np.zeros(3))
    with pytest.raises(ValueError, match="nodes"):
        solve_hop(_problem(setup, m, 1.0, 12), Reference(_line(m, 10)), setup["models"], setup["st"])
    with pytest.raises(ValueError, match="formulation"):
        Formulation.from_settings(dataclasses.replace(setup["st"], formulation="fast"))
    with pytest.raises(TypeError, match="SCPSettings"):  # a raw config section is not settings
        Formulation.from_settings(dataclasses.asdict(setup["st"]))
    with pytest.raises(TypeError, match="SCPSettings"):
        solve_hop(_problem(setup, m, 1.0, 10), Reference(_line(m, 10)), setup["models"],
                  dataclasses.asdict(setup["st"]))


def test_contraction_cap_engages_on_a_stalled_move_and_then_halves(setup):
    """The safe formulation's contraction rule (scp.loop.contraction_cap): no cap before
    contraction_start or while the largest node move shrinks by contraction_ratio; the first stalled
    move caps the radius at contraction_factor x move; once engaged the cap shrinks every
    iteration, so the moves of an oscillating iteration go to zero geometrically.  Paper: off."""
    safe = Formulation.from_settings(dataclasses.replace(
        setup["st"], formulation="safe", contraction_start=6, contraction_ratio=0.9, contraction_factor=0.5))
    assert contraction_cap(math.inf, 0.055, 0.057, 5, safe) == math.inf  # too early
    assert contraction_cap(math.inf, 0.040, 0.057, 7, safe) == math.inf  # still contracting
    cap = contraction_cap(math.inf, 0.055, 0.057, 7, safe)  # stalled: 55 m >= 0.9 x 57 m
    assert cap == pytest.approx(0.0275)
    moves, cap_k = [], cap
    for it in range(8, 14):  # the subproblem's trust region holds every move at the cap
        moves.append(cap_k)
        cap_k = contraction_cap(cap_k, cap_k, moves[-1], it, safe)
    assert np.allclose(np.diff(np.log(moves)), math.log(0.5))
    assert moves[-1] < safe.tol[0]  # below the 10 m position test after six iterations
    assert contraction_cap(0.02, 0.5, 0.03, 9, safe) == pytest.approx(0.01)  # a larger move cannot lift it
    paper = Formulation.from_settings(setup["st"])
    assert paper.contraction_start == 0
    assert contraction_cap(math.inf, 0.055, 0.057, 20, paper) == math.inf


def test_audit_flags_a_glide_node_outside_its_cone(m03, setup):
    """Reference: the audit's glide-cone check (scp.audit.glide_cone_violation) is max over the nodes
    within the glide radius of cos(alpha) |r - r_s| - n_s . (r - r_s); a node moved sideways out of
    its cone inside the region fails the audit by that amount and names it, while the same displacement
    outside the region is not a cone violation."""
    from hoplib.scp.audit import audit_hop, glide_cone_violation

    m, sol = m03
    f = Formulation.from_settings(dataclasses.replace(setup["st"], formulation="safe"))
    p = _problem(setup, m, 1.5, N_TEST)
    base = glide_cone_violation(sol.r, p, f.glide_radius_km, f.cos_alpha)
    assert base <= f.audit_glide_tol_km
    d = sol.r - p.r0
    near = np.flatnonzero((np.linalg.norm(d, axis=1) <= f.glide_radius_km) & (np.arange(len(d)) > 0))
    k = int(near[len(near) // 2])
    dist = float(np.linalg.norm(d[k]))
    side = np.cross(p.n0, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    r = sol.r.copy()
    r[k] = p.r0 + 0.5 * dist * side + 0.1 * dist * p.n0  # 0.5 dist off-axis: far outside a 45-60 deg cone
    expect = f.cos_alpha * np.linalg.norm(r[k] - p.r0) - (r[k] - p.r0) @ p.n0
    assert expect > 0.01
    assert glide_cone_violation(r, p, f.glide_radius_km, f.cos_alpha) == pytest.approx(max(base, expect))
    aud = audit_hop(dataclasses.replace(sol, r=r), p, setup["models"], f)
    assert not aud.ok and "outside its cone" in aud.reason
    assert aud.record()["audit_max_glide_violation_km"] == pytest.approx(max(base, expect))
    loose = dataclasses.replace(f, audit_glide_tol_km=1.0)
    assert "cone" not in audit_hop(dataclasses.replace(sol, r=r), p, setup["models"], loose).reason
    far = sol.r.copy()
    mid = len(far) // 2
    far[mid] = far[mid] + 0.01 * side  # a cruise node: no cone
    assert glide_cone_violation(far, p, f.glide_radius_km, f.cos_alpha) == pytest.approx(base)


def test_a_solve_out_of_iterations_names_why(setup):
    """Reference: a solve stopped at max_iterations (here 2, from the straight line) is not left a bare
    "max_iterations": its status is one of hoplib.scp.stop's, its reason in the last log record."""
    from hoplib.scp import STOP_STATUSES

    m = setup["cat"]["M03"]
    st = dataclasses.replace(setup["st"], max_iterations=2)
    ref = Reference(_line(m, N_TEST), init="line")
    sol = solve_hop(_problem(setup, m, 1.5, N_TEST), ref, setup["models"], st)
    assert not sol.converged and sol.status in STOP_STATUSES and sol.iterations == 2
    assert sol.log[-1]["stop_reason"]
