"""t_f sweep and utopia-point selection (hoplib.mission.sweep, paper Sec. III-C)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hoplib.mission.sweep as sw
from hoplib.config import BodyParams, SCPSettings, Spacecraft
from hoplib.mission.selection import select_utopia, utopia_distances
from hoplib.models.body import mission_catalog
from hoplib.scp import HopModels, HopProblem, HopSolution, Reference


def _utopia(t, m, m_wet, m_dry):
    """The utopia choice among points that all converged."""
    return select_utopia(t, m, np.ones(np.size(t), bool), m_wet, m_dry).index


def test_utopia_select_hand_computed_front():
    """Reference: hand computation.  t = [1.5, 2, 3, 4] h, m = [248, 248.5, 248.6, 248.65] kg,
    w_m = 250/30: tbar = [0, .2, .6, 1], mbar = [0, 10/13, 12/13, 1],
    d = [sqrt(w_m), sqrt(.04 + w_m (3/13)^2), sqrt(.36 + w_m (1/13)^2), 1] = [2.887, .6956, .6398, 1]."""
    t = [1.5, 2.0, 3.0, 4.0]
    m = [248.0, 248.5, 248.6, 248.65]
    wm = 250.0 / 30.0
    d = utopia_distances(t, m, 250.0, 220.0)
    ref = [math.sqrt(wm), math.sqrt(0.04 + wm * (3 / 13) ** 2), math.sqrt(0.36 + wm * (1 / 13) ** 2), 1.0]
    assert np.allclose(d, ref, rtol=1e-12)
    assert _utopia(t, m, 250.0, 220.0) == 2
    # a dominated point (later and heavier fuel) is never selected
    assert _utopia(t + [4.5], m + [248.0], 250.0, 220.0) != 4
    # deterministic and order-independent up to the permutation
    perm = [3, 1, 0, 2]
    assert perm[_utopia(np.take(t, perm), np.take(m, perm), 250.0, 220.0)] == 2
    assert _utopia(t, m, 250.0, 220.0) == _utopia(t, m, 250.0, 220.0)


def test_utopia_bad_input():
    """Reference: the documented argument contract."""
    with pytest.raises(ValueError, match="equal-length"):
        _utopia([1.0, 2.0], [249.0], 250.0, 220.0)
    with pytest.raises(ValueError, match="finite"):
        _utopia([1.0, 2.0], [249.0, np.nan], 250.0, 220.0)
    with pytest.raises(ValueError, match="m_wet"):
        _utopia([1.0, 2.0], [249.0, 248.0], 220.0, 250.0)


def _fake(n, tf_s, converged):
    t = np.linspace(0, tf_s, n + 1)
    r = np.linspace([0, 0, 0], [1, 2, 3], n + 1) + tf_s * 1e-6
    v = np.full((n + 1, 3), 1e-3)
    m = np.linspace(250.0, 248.0 + tf_s / 3600.0 * 0.1, n + 1)
    return HopSolution(t, r, v, m, np.zeros((n + 1, 3)), np.zeros((n + 1, 3)), np.zeros(n + 1),
                       250.0 - m[-1], 3, converged, "converged" if converged else "max_iterations",
                       [], tf_s)


def test_sweep_warm_start_chain_and_fallback(monkeypatch):
    """Reference: the warm-start rules of Sec. III-C, checked on the references handed to the solver
    (a recording stand-in for solve_hop): ascending t_f, first from the warm start, next from the
    previous converged solution rescaled (positions kept, v * tf_old/tf_new, log-mass kept), and
    after a failure from the last converged one."""
    calls = []

    def fake_solve(problem, ref, models, settings, solver_opts=None):
        tf_s = problem.tf_s
        calls.append((tf_s, np.array(ref.r), None if ref.z is None else np.array(ref.z),
                      None if ref.v is None else np.array(ref.v), ref.init))
        return _fake(len(ref.r) - 1, tf_s, converged=(tf_s != 2.0 * 3600.0))

    monkeypatch.setattr(sw, "solve_hop", fake_solve)
    ws = np.linspace([0, 0, 0], [1, 1, 1], 11)
    sc = {"m_wet_kg": 250.0, "m_dry_kg": 220.0, "thrust_max_kN": 0.01, "isp_s": 220.0, "g0_m_s2": 9.80665}
    sites = (np.zeros(3), np.array([0, 0, 1.0]), np.ones(3), np.array([0, 0, 1.0]))
    prob = HopProblem.build(sites, 3600.0, 10, sc, 3e-4)
    res = sw.sweep(prob, Reference(ws, init="bo"), None, None, [3.0, 1.5, 2.0])
    assert [c[0] for c in calls] == [5400.0, 7200.0, 10800.0]
    assert [c[4] for c in calls] == ["bo", "bo+sweep", "bo+sweep"]
    assert np.array_equal(calls[0][1], ws) and calls[0][2] is None
    first = _fake(10, 5400.0, True)
    for k in (1, 2):  # 2.0 h did not converge: 3.0 h also starts from 1.5 h
        assert np.allclose(calls[k][1], first.r)
        assert np.allclose(calls[k][2], np.log(first.m))
        assert np.allclose(calls[k][3], first.v * 5400.0 / calls[k][0])
    assert np.isnan(res.distances[1]) and res.selected in (0, 2)
    ok = [0, 2]
    mf = [res.solutions[i].m[-1] for i in ok]
    assert res.selected == ok[_utopia(res.tf_h[ok], mf, 250.0, 220.0)]


def test_chained_starts_take_the_settings_first_trust_radius(monkeypatch):
    """Reference: ``first.trust_init_km`` is the first radius of the solves started from ``first`` only
    (here the first two: 1.0 h does not converge); a time-rescaled start takes the settings' (None)."""
    seen = []

    def fake_solve(problem, ref, models, settings, solver_opts=None):
        seen.append((ref.init, ref.trust_init_km))
        return _fake(len(ref.r) - 1, problem.tf_s, converged=problem.tf_s != 3600.0)

    monkeypatch.setattr(sw, "solve_hop", fake_solve)
    sc = {"m_wet_kg": 250.0, "m_dry_kg": 220.0, "thrust_max_kN": 0.01, "isp_s": 220.0, "g0_m_s2": 9.80665}
    sites = (np.zeros(3), np.array([0, 0, 1.0]), np.ones(3), np.array([0, 0, 1.0]))
    prob = HopProblem.build(sites, 3600.0, 10, sc, 3e-4)
    first = Reference(np.linspace([0, 0, 0], [1, 1, 1], 11), init="bo", trust_init_km=0.5)
    sw.chain_solves(prob, [1.0, 1.5, 2.0, 3.0], None, None, "bo", first=first)
    assert seen == [("bo", 0.5), ("bo", 0.5), ("bo+sweep", None), ("bo+sweep", None)]


def test_sweep_end_to_end_small(core_shape, config):
    """Reference: each sweep point equals a direct solve_hop from the documented reference
    (so the chain is reproducible), and the selection equals utopia_select on the converged points.
    N = 30 on the exact polyhedral gravity, M03 at 1.5 and 2.0 h."""
    shape = core_shape  # the paper's mesh, or the stand-in body without the PDS files
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.scp import solve_hop

    sc = Spacecraft.from_config(config["spacecraft"])
    st = SCPSettings.from_config(config["scp"])
    bp = BodyParams.from_config(config["body"])
    m = mission_catalog(shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)["M03"]
    grav = PolyhedralGravity(shape, bp.density_kg_m3)
    ws = np.linspace(m.origin.position, m.target.position, 31)
    sites = (m.origin.position, m.origin.normal, m.target.position, m.target.normal)
    prob = HopProblem.build(sites, 5400.0, 30, sc, bp.omega_rad_s, "M03")
    models = HopModels(grav, shape)
    res = sw.sweep(prob, Reference(ws, init="line"), models, st, [1.5, 2.0])
    assert [s.tf_s for s in res.solutions] == [5400.0, 7200.0]
    a = res.solutions[0]
    if a.converged:
        r, v, z = sw.rescale_reference(a, 7200.0)
    else:
        r, v, z = ws, None, None
    b = solve_hop(prob.with_tf(7200.0), Reference(r, v, z, "line+sweep"), models, st)
    assert np.array_equal(b.r, res.solutions[1].r) and b.fuel_kg == res.solutions[1].fuel_kg
    ok = [i for i, s in enumerate(res.solutions) if s.converged]
    mf = [res.solutions[i].m[-1] for i in ok]
    assert res.selected == ok[_utopia(res.tf_h[ok], mf, sc.m_wet_kg, sc.m_dry_kg)]
