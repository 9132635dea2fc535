"""The "scvx" trust rule (hoplib.scp.loop): the ratio test on constructed cases, a rejected step that
leaves the reference where it was, the merit over accepted steps, kept clearance points, and hops on a
bilobed body that is not Eros (tests/data/make_bilobed.py), none of which needs the PDS files."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from hoplib.config import SCPSettings, Spacecraft
from hoplib.models.body import snap_site
from hoplib.models.geometry import signed_clearance
from hoplib.scp import HopProblem, Reference, build_data, solve_hop
from hoplib.scp.discretize import hermite_points
from hoplib.scp.loop import (
    MERIT_EPS,
    HopSolver,
    active_taus,
    clearance_violation,
    clearance_violation_at,
    dynamics_residuals,
    ratio_update,
)
from hoplib.scp.settings import Formulation

HERE = Path(__file__).resolve().parent
N_BODY = 60
TF_H = 1.0
#: sites on the bilobed body (requested coordinates, km; snapped to its vertices)
SITES_KM = {"A_end": (-2.2, 0.0, 0.0), "A_top": (-0.95, 0.0, 1.0), "B_top": (0.75, 0.0, 0.9),
            "B_end": (1.8, 0.0, 0.1), "neck_s": (0.0, -0.7, 0.0)}
PAIRS = [("A_top", "B_top"), ("A_end", "B_end"), ("neck_s", "B_top"), ("A_top", "A_end")]


@pytest.fixture(scope="module")
def body(bilobed_body):
    """The bilobed body of tests/conftest.py (shape, exact gravity, spin rate rad/s)."""
    return bilobed_body


@pytest.fixture(scope="module")
def settings(config):
    """Safe formulation, scvx rule with kept points, sized for a 4 km body (glide radius 0.2 km,
    trust region 1 km at first, at most 2 km)."""
    return SCPSettings.from_config({**config["scp"], "trust_rule": "scvx", "keep_active_points": True,
                                    "n_intervals": N_BODY, "glide_radius_km": 0.2, "trust_init_km": 1.0,
                                    "trust_max_km": 2.0})


def _hop(body, config, a: str, b: str, tf_h: float = TF_H) -> tuple[HopProblem, Reference]:
    """The hop a -> b and its first reference: the chord lifted 0.8 km along the mean site normal."""
    s = body["shape"]
    o, t = snap_site(s, a, SITES_KM[a]), snap_site(s, b, SITES_KM[b])
    sc = Spacecraft.from_config(config["spacecraft"])
    p = HopProblem.build((o.position, o.normal, t.position, t.normal), tf_h * 3600.0, N_BODY, sc,
                         body["omega"], f"{a}-{b}", 0)
    nrm = (o.normal + t.normal) / np.linalg.norm(o.normal + t.normal)
    lam = np.linspace(0.0, 1.0, N_BODY + 1)[:, None]
    arc = o.position + lam * (t.position - o.position) + np.sin(np.pi * lam) * 0.8 * nrm
    return p, Reference(arc, init="arc")


# ------------------------------------------------------------------------------ the ratio test
def test_ratio_test_accepts_rejects_and_sizes_the_region(settings):
    """Reference: SCvx (rho0, rho1, rho2) = (0, 0.25, 0.7); shrink 0.5 x min(radius, step), grow x2,
    clipped to [scvx_trust_min_km, trust_max_km]."""
    f = Formulation.from_settings(settings)
    assert f.trust_rule == "scvx" and f.scvx_rho == (0.0, 0.25, 0.7)
    shrink, grow, t_min = f.scvx_trust
    assert ratio_update(1.0, -0.1, 1.0, f) == (False, shrink * 1.0, pytest.approx(-0.1))  # merit rose
    assert ratio_update(1.0, -0.1, 1.0, f, step_km=0.3)[1] == pytest.approx(shrink * 0.3)
    assert ratio_update(1.0, 0.1, 1.0, f, step_km=0.3)[:2] == (True, pytest.approx(shrink * 0.3))
    assert ratio_update(1.0, 0.5, 1.0, f)[:2] == (True, 1.0)  # kept
    acc, delta, rho = ratio_update(1.0, 0.9, 1.0, f)
    assert acc and delta == pytest.approx(min(grow, f.trust[2])) and rho == pytest.approx(0.9)
    assert ratio_update(f.trust[2], 1.0, 1.0, f)[1] == f.trust[2]  # grown, clipped at the maximum
    assert ratio_update(1.5 * t_min, -1.0, 1.0, f)[1] == t_min  # shrunk, clipped at the minimum
    # no predicted decrease (round-off): accepted unless the merit rose; a negative prediction (the
    # reference violates a hard constraint of the subproblem) is a restoration step, accepted
    assert ratio_update(1.0, 0.0, 0.5 * MERIT_EPS, f)[:2] == (True, 1.0)
    assert ratio_update(1.0, -10 * MERIT_EPS, 0.5 * MERIT_EPS, f)[0] is False
    assert ratio_update(1.0, -1.0, -1.0, f)[:2] == (True, 1.0)
    paper = Formulation.from_settings(dataclasses.replace(settings, formulation="paper"))
    assert paper.trust_rule == "contraction" and not paper.keep_active_points
    with pytest.raises(ValueError, match="trust_rule"):
        Formulation.from_settings(dataclasses.replace(settings, trust_rule="fast"))
    with pytest.raises(ValueError, match="scvx_rho"):
        Formulation.from_settings(dataclasses.replace(settings, scvx_rho=(0.5, 0.25, 0.7)))


def test_merit_terms_are_exact_at_the_reference(body, config, settings):
    """The dynamics residual of a trajectory in the transcription linearized about it is zero when its
    nodes follow that transcription, and the clearance violation is the exact signed distance's."""
    f = Formulation.from_settings(settings)
    p, ref = _hop(body, config, "A_top", "B_top")
    solver = HopSolver(p, body["models"], f)
    # the chord pushed 0.5 km into the body at mid-flight: a path with a real clearance violation
    lam = np.linspace(0.0, 1.0, N_BODY + 1)[:, None]
    nrm = (p.n0 + p.nf) / np.linalg.norm(p.n0 + p.nf)
    st = solver.initial_state(Reference(p.r0 + lam * (p.rf - p.r0) - np.sin(np.pi * lam) * 0.5 * nrm))
    d = build_data(p, f, st.ref, body["shape"], 1.0)
    # nodes propagated through the FOH transition of d from rest with a constant control
    u = np.full((N_BODY + 1, 3), 0.01)
    X = np.zeros((N_BODY + 1, 6))
    X[0, :3] = p.r0
    for k in range(N_BODY):
        X[k + 1] = d.Phi[k] @ X[k] + d.Gm[k] @ u[k] + d.Gp[k] @ u[k + 1] + d.c[k]
    assert np.abs(dynamics_residuals(d, X[:, :3], X[:, 3:], u)).max() < 1e-12
    assert np.abs(dynamics_residuals(d, X[:, :3], X[:, 3:], 2 * u)).max() > 1e-6
    phi = signed_clearance(body["shape"], d.clear_p[d.clear_on])
    want = float(np.maximum(0.0, f.d_safe_km - phi).sum())
    assert want > 1.0
    assert clearance_violation(d) == pytest.approx(want, rel=1e-9, abs=1e-12)
    at = clearance_violation_at(body["shape"], d, st.ref["rbar"], st.ref["vbar"], p.dt_s, f.d_safe_km)
    assert at == pytest.approx(want, rel=1e-9, abs=1e-12)
    lifted = st.ref["rbar"] + 5.0 * nrm
    assert clearance_violation_at(body["shape"], d, lifted, st.ref["vbar"], p.dt_s, f.d_safe_km) == 0.0


# ------------------------------------------------------------------------ one rejected step
def test_rejected_step_leaves_the_reference_and_shrinks_the_radius(body, config, settings):
    """Reference: after one accepted step, the reference's merit is set between the next candidate's
    linearized merit L and its true merit J (J > L: the step leaves a true dynamics defect), so the
    predicted decrease is positive and the actual one negative (rho = -1): the step must be rejected,
    the reference, best iterate and data left as they were, and the radius shrunk."""
    f = Formulation.from_settings(settings)
    p, ref = _hop(body, config, "A_end", "B_end")
    solver = HopSolver(p, body["models"], f)
    st = solver.initial_state(ref)
    rec1, _ = solver.step(st)
    assert rec1["accepted"]
    probe = copy.deepcopy(st)
    rec2, _ = solver.step(probe)
    J, L = rec2["merit"], rec2["merit_ref"] - rec2["predicted"]
    assert J > L + 1e-9
    st.merit = 0.5 * (J + L)
    before = (st.ref["rbar"].copy(), st.best["r"].copy(), st.data, st.delta)
    rec, ok = solver.step(st)
    assert not rec["accepted"] and ok is False and rec["rho"] == pytest.approx(-1.0, rel=1e-6)
    assert np.array_equal(st.ref["rbar"], before[0]) and np.array_equal(st.best["r"], before[1])
    assert st.data is before[2]
    assert st.delta == pytest.approx(f.scvx_trust[0] * min(before[3], rec["dr_max_km"]))
    # the next step solves the same subproblem in the smaller region
    radius = st.delta
    rec3, _ = solver.step(st)
    assert rec3["trust_km"] == radius < rec["trust_km"] and rec3["dr_max_km"] <= radius * (1 + 1e-6)
    assert rec3["merit_ref"] == st.merit or rec3["accepted"]


# ----------------------------------------------------------------------- kept clearance points
def test_kept_point_enters_the_set_at_its_fraction(body, config, settings):
    """With keep_active_points the extra slot of an interval holds its kept fraction (absent: not in the
    set); its constraint point is the reference's Hermite position there; an active adaptive point
    becomes the kept one."""
    f = Formulation.from_settings(settings)
    p, ref = _hop(body, config, "A_top", "B_top")
    st = HopSolver(p, body["models"], f).initial_state(ref)
    kept = np.full(N_BODY, np.nan)
    kept[[5, 30]] = (0.1, 0.9)
    d = build_data(p, f, st.ref, body["shape"], 1.0, kept)
    m = d.m
    assert m == f.interior_points + 2
    assert d.inner_tau[5, m - 1] == 0.1 and d.inner_tau[30, m - 1] == 0.9
    slot = N_BODY + 1 + np.arange(N_BODY) * m + (m - 1)
    cruise = d.clear_on[N_BODY + 1:].reshape(N_BODY, m)[:, 0]
    assert not d.clear_on[slot[np.isnan(kept)]].any()
    assert d.clear_on[slot[[5, 30]]].tolist() == cruise[[5, 30]].tolist()
    want = hermite_points(st.ref["rbar"], st.ref["vbar"], p.dt_s, np.array([0.1]))[5, 0]
    assert np.allclose(d.clear_p[slot[5]], want)
    # a solution where every adaptive point binds: each interval keeps its adaptive fraction
    x = {"r": st.ref["rbar"], "v": st.ref["vbar"] * p.t0_s, "u": np.zeros((N_BODY + 1, 3)),
         "s": np.zeros(len(d.clear_q))}
    k = np.arange(N_BODY)
    ad = N_BODY + 1 + k * m + (m - 2)
    pos = (np.einsum("kij,kj->ki", d.Pi[k, m - 2][:, :, 0:3], x["r"][:-1])
           + np.einsum("kij,kj->ki", d.Pi[k, m - 2][:, :, 3:6], x["v"][:-1]) + d.ci[k, m - 2])
    d_bind = dataclasses.replace(d, clear_q=d.clear_q.copy())
    d_bind.clear_q[ad] = np.einsum("ki,ki->k", d.clear_n[ad], pos)
    new = active_taus(d_bind, x, kept, f.tol[0])
    on = d.clear_on[ad]
    assert np.allclose(new[on], d.inner_tau[on, m - 2])
    assert np.array_equal(np.isnan(new[~on]), np.isnan(kept[~on]))


# ------------------------------------------------------------------- hops on the bilobed body
@pytest.fixture(scope="module")
def hops(body, config, settings):
    return {pair: solve_hop(*_hop(body, config, *pair), body["models"], settings) for pair in PAIRS}


@pytest.mark.parametrize("pair", PAIRS, ids=["-".join(p) for p in PAIRS])
def test_hops_on_a_bilobed_body_converge_safe_and_flyable(hops, settings, pair):
    """Reference: converged under the tests of the safe formulation (largest node move, virtual control,
    slack, optimal solve) and the audit gate (dense clearance of nominal and replay >= d_safe - margin
    outside the glide regions, replay within 20 m / 20 mm/s)."""
    sol = hops[pair]
    f = Formulation.from_settings(settings)
    assert sol.status == "converged" and sol.converged, (pair, sol.status)
    last = [r for r in sol.log if not r["polish"]][-1]
    assert last["accepted"] and last["dr_max_km"] < f.tol[0] and last["max_nu"] < f.tol[1]
    assert last["max_s"] < f.tol[2] and last["solver_status"] == "optimal" and last["audit_ok"]
    floor = f.d_safe_km - f.audit_margin_km
    assert sol.audit["audit_min_nominal_cruise_km"] >= floor
    assert sol.audit["audit_min_flown_cruise_km"] >= floor
    assert sol.replay_miss_km <= f.replay_tol_km
    assert 0.0 < sol.fuel_kg < p_fuel_bound(sol)


def p_fuel_bound(sol) -> float:
    """A loose physical bound on a hop's fuel on a 4 km body, kg: 10 m/s of Delta-V."""
    return float(sol.m[0] * (1.0 - math.exp(-0.010 / sol.v_ex_kms)))


@pytest.mark.parametrize("pair", PAIRS, ids=["-".join(p) for p in PAIRS])
def test_merit_decreases_over_accepted_steps(hops, pair):
    """Every accepted step judged by the ratio test lowers the merit on the subproblem's clearance
    points (rho >= rho0 = 0 with a positive prediction); each step's reference merit is the merit of
    the last accepted step on the points re-found about it; rejected steps leave it unchanged."""
    log = [r for r in hops[pair].log if not r["polish"] and r["solver_status"] == "optimal"]
    last = None
    for r in log:
        if last is not None:
            assert r["merit_ref"] == last
        if r["accepted"] and not r["restoration"] and math.isfinite(r["rho"]):
            assert r["merit"] <= r["merit_ref"] and r["predicted"] > 0
        if r["accepted"]:
            last = r["merit_next"]
    assert any(r["accepted"] and math.isfinite(r["rho"]) for r in log) or len(log) <= 3
