"""Glide-cone membership and the merit stationarity test of the "scvx" trust rule (hoplib.scp.loop,
hoplib.scp.linearize) on the generated bilobed body, including the hops at glide radius 0.3 km whose
glide set creeps when it is re-found by position every iteration."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_scp_merit import PAIRS, _hop, p_fuel_bound

from hoplib.config import SCPSettings
from hoplib.scp import build_data, solve_hop
from hoplib.scp.linearize import glide_masks
from hoplib.scp.loop import HopSolver, glide_violation, merit_stationary
from hoplib.scp.settings import Formulation

GLIDE_KM = 0.3


@pytest.fixture(scope="module")
def body(bilobed_body):
    """The bilobed body of tests/conftest.py (shape, exact gravity, spin rate rad/s)."""
    return bilobed_body


@pytest.fixture(scope="module")
def held_settings(config):
    """The bilobed body's scvx settings with a 0.3 km glide radius and the "entered" glide set."""
    return SCPSettings.from_config({**config["scp"], "trust_rule": "scvx", "keep_active_points": True,
                                    "n_intervals": 60, "glide_radius_km": GLIDE_KM, "trust_init_km": 1.0,
                                    "trust_max_km": 2.0, "glide_membership": "entered"})


def test_held_glide_set_carries_the_cones_and_unheld_nodes_keep_clearance(body, config, held_settings):
    """Reference: a held set replaces the by-position glide masks (end nodes always held); a node within
    the radius that is not held keeps its clearance constraint, a held node outside it has the cone
    and its clearance constraint, a held node within it the cone only."""
    f = Formulation.from_settings(held_settings)
    p, ref = _hop(body, config, *PAIRS[0])
    solver = HopSolver(p, body["models"], f)
    st = solver.initial_state(ref)
    g0, gf = glide_masks(st.ref["rbar"], p, f.glide_radius_km)
    g0[0] = True
    inside = np.flatnonzero(g0)
    assert len(inside) >= 2
    held0 = g0.copy()
    dropped = inside[-1]
    held0[dropped] = False                  # within the radius, not held
    extra = inside[-1] + 3                  # held, outside the radius
    assert not g0[extra] and not gf[extra]
    held0[extra] = True
    d = build_data(p, f, st.ref, body["shape"], 1.0, None, (held0, gf))
    plain = build_data(p, f, st.ref, body["shape"], 1.0)
    assert np.array_equal(d.glide0, held0) and d.glide0[0] and d.glidef[-1]
    assert d.clear_on[dropped] and not plain.clear_on[dropped]
    assert d.clear_on[extra] and plain.clear_on[extra]
    assert not d.clear_on[inside[0]] and not d.clear_on[0] and not d.clear_on[p.n_intervals]
    n1 = p.n_intervals + 1
    assert np.array_equal(d.clear_on[n1:], plain.clear_on[n1:])  # interior points: by position
    # the cone violation of the reference on its own glide set
    D = d.rbar[d.glide0] - d.r0
    expect = max(0.0, float(np.max(f.cos_alpha * np.linalg.norm(D, axis=1) - D @ d.n0)))
    Df = d.rbar[d.glidef] - d.rf
    expect = max(expect, float(np.max(f.cos_alpha * np.linalg.norm(Df, axis=1) - Df @ d.nf)))
    assert glide_violation(d, f.cos_alpha) == pytest.approx(expect)
    with pytest.raises(ValueError, match="glide_membership"):
        Formulation.from_settings(dataclasses.replace(held_settings, glide_membership="sticky"))


def test_merit_stationarity_test(held_settings):
    """Reference: off at scvx_stop_rel 0; on, an accepted step with 0 <= predicted <= rel x |merit|,
    virtual control and slack below tolerance, an optimal solve and the iterate inside its glide
    cones passes; a restoration step, a rejected step, a cone violation or a larger prediction do not."""
    f = dataclasses.replace(Formulation.from_settings(held_settings), scvx_stop_rel=1e-3)
    _, tol_nu, tol_s = f.tol
    rec = {"accepted": True, "restoration": False, "polish": False, "predicted": 0.5e-3 * 0.2,
           "merit_ref": -0.2, "max_nu": 0.1 * tol_nu, "max_s": 0.1 * tol_s, "solver_status": "optimal",
           "glide_violation_km": 0.0}
    assert merit_stationary(rec, f)
    assert not merit_stationary(rec, dataclasses.replace(f, scvx_stop_rel=0.0))
    for change in ({"restoration": True}, {"accepted": False}, {"glide_violation_km": 2 * tol_s},
                   {"predicted": 2e-3 * 0.2}, {"predicted": -1e-3}, {"max_nu": 2 * tol_nu},
                   {"solver_status": "optimal_inaccurate"}, {"predicted": math.nan}):
        assert not merit_stationary({**rec, **change}, f), change


@pytest.mark.parametrize("pair", PAIRS, ids=["-".join(p) for p in PAIRS])
def test_hops_with_a_held_glide_set_converge_at_glide_radius_0_3_km(body, config, held_settings, pair):
    """Reference: at glide radius 0.3 km the by-position glide set creeps (every step pulls one more
    node into a glide region outside its cone) and A_end -> B_end ends at max_iterations; with the
    "entered" set every pair converges under the tests and the audit gate."""
    f = Formulation.from_settings(held_settings)
    sol = solve_hop(*_hop(body, config, *pair), body["models"], held_settings)
    assert sol.status == "converged" and sol.converged, (pair, sol.status)
    last = [r for r in sol.log if not r["polish"]][-1]
    assert last["accepted"] and last["audit_ok"] and last["dr_max_km"] < f.tol[0]
    floor = f.d_safe_km - f.audit_margin_km
    assert sol.audit["audit_min_nominal_cruise_km"] >= floor
    assert sol.audit["audit_min_flown_cruise_km"] >= floor
    assert sol.replay_miss_km <= f.replay_tol_km
    assert 0.0 < sol.fuel_kg < p_fuel_bound(sol)


def test_reach_membership_holds_the_nodes_a_step_can_bring_in_and_lets_them_go(body, config, held_settings):
    """Reference: "reach" puts the cones on the nodes within glide_radius + min(trust radius,
    glide_reach_km) of a site: a superset of the by-position set that shrinks with the radius to it (at
    radius 0) and stops growing at glide_reach_km; the clearance constraints stay by position."""
    from hoplib.scp.loop import reach_masks, with_glide_set

    f = dataclasses.replace(Formulation.from_settings(held_settings), glide_membership="reach",
                            glide_reach_km=0.5)
    p, ref = _hop(body, config, *PAIRS[0])
    st = HopSolver(p, body["models"], f).initial_state(ref)
    rbar = st.ref["rbar"]
    dist0 = np.linalg.norm(rbar - p.r0, axis=1)
    pos = glide_masks(rbar, p, f.glide_radius_km)
    sizes = []
    for radius in (0.0, 0.1, 0.3, 0.5, 2.0):
        g0, gf = reach_masks(rbar, p, f, radius)
        assert np.array_equal(g0, dist0 <= f.glide_radius_km + min(radius, 0.5))
        assert np.all(g0 >= pos[0]) and np.all(gf >= pos[1])
        sizes.append(int(g0.sum() + gf.sum()))
    assert sizes[0] == int(pos[0].sum() + pos[1].sum()) and sizes[0] < sizes[2] < sizes[3] == sizes[4]
    plain = build_data(p, f, st.ref, body["shape"], 0.3)
    held = reach_masks(rbar, p, f, 0.3)
    d = with_glide_set(plain, held)
    assert np.array_equal(d.glide0[1:], held[0][1:]) and d.glide0[0] and d.glidef[-1]
    assert np.array_equal(d.clear_on, plain.clear_on)
    assert np.array_equal(build_data(p, f, st.ref, body["shape"], 0.3, None, held).clear_on, plain.clear_on)


@pytest.mark.parametrize("membership", ["position", "entered", "frozen", "reach"])
def test_contraction_rule_glide_sets(body, config, held_settings, membership):
    """Reference: under the contraction rule the glide set is by position (None, the default), the
    first reference's ("frozen"), the union over the iterates ("entered"), or by reach."""
    f = dataclasses.replace(Formulation.from_settings(held_settings), trust_rule="contraction",
                            glide_membership=membership)
    p, ref = _hop(body, config, *PAIRS[0])
    solver = HopSolver(p, body["models"], f)
    st = solver.initial_state(ref)
    first = solver._held(st, 0.2)
    if membership == "position":
        assert first is None
        return
    moved = dict(st.ref)
    moved["rbar"] = st.ref["rbar"].copy()
    k = int(np.flatnonzero(np.linalg.norm(moved["rbar"] - p.r0, axis=1) > f.glide_radius_km)[0])
    moved["rbar"][k] = p.r0 + 0.5 * f.glide_radius_km * p.n0  # node k enters the origin's region
    st.ref = moved
    second = solver._held(st, 0.2)
    if membership == "frozen":
        assert not second[0][k] and np.array_equal(second[0], first[0])
    elif membership == "entered":
        assert second[0][k] and np.all(second[0] >= first[0])
    else:
        assert np.array_equal(second[0], glide_masks(moved["rbar"], p, f.glide_radius_km + 0.2)[0])


def test_contraction_rule_names_why_a_bilobed_hop_does_not_converge(body, config, held_settings):
    """Reference: under the contraction rule at glide radius 0.3 km, A_end -> B_end runs out of iterations
    with the capped subproblem turning infeasible and the cap released, again and again: it ends
    "cycling" (hoplib.scp.stop), not a bare max_iterations, and its last record says so."""
    st = dataclasses.replace(held_settings, trust_rule="contraction", glide_membership="position")
    sol = solve_hop(*_hop(body, config, "A_end", "B_end"), body["models"], st)
    assert sol.status == "cycling" and not sol.converged and sol.iterations == st.max_iterations
    assert "infeasible" in sol.log[-1]["stop_reason"]
