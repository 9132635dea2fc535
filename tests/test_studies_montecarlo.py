"""Closed-loop Monte Carlo kernel (paper Sec. IV-D)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

from hoplib.config import schema_defaults
from hoplib.dynamics import tracker as tk
from hoplib.studies import montecarlo as mc


def _settings(**kw) -> tk.TrackerSettings:
    """Tracker settings: the schema's defaults (their only home) with ``kw`` overriding."""
    return tk.TrackerSettings.from_config({**schema_defaults("montecarlo"), **kw})


@njit(cache=True)
def _zero_kernel(dummy, x, y, z, g, J):
    for i in range(3):
        g[i] = 0.0
        for j in range(3):
            J[i, j] = 0.0


@njit(cache=True)
def _pm_kernel(mu, x, y, z, g, J):
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    r3 = r2 * r
    g[0] = -mu * x / r3
    g[1] = -mu * y / r3
    g[2] = -mu * z / r3
    for i in range(3):
        for j in range(3):
            J[i, j] = mu * (3.0 * (x, y, z)[i] * (x, y, z)[j] / (r3 * r2) - (1.0 if i == j else 0.0) / r3)


@njit(cache=True)
def _sphere_bounded(radius, cx, cy, cz, x, y, z, cutoff):
    return math.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) - radius


ZERO = SimpleNamespace(kernel=_zero_kernel, kernel_args=(0.0,))
QUIET = _settings(runs=4, sigma_r0_km=0.0, sigma_actuation=0.0, substeps=5)


def _sol(t, r, v, u, m):
    return SimpleNamespace(t=t, r=r, v=v, u=u, m=m)


def _fly(sol, gravity, omega, settings, runs=1, surface=None, tmax=1e3, dr0=None):
    ref = tk.reference_from_solution(sol)
    n = ref.n_intervals * settings.substeps
    if dr0 is None:
        dr0, xi = tk.draw_dispersions("M01", 0, runs, n, settings)
    else:
        xi = np.zeros((len(dr0), n))
    return tk.simulate(ref, gravity, tk.TrackingProblem(omega, tmax, settings, 0.8), dr0, xi, surface)


def test_exact_discrete_solution_zero_miss():
    """Reference = constant thrust in free space, r = r0 + u t^2/2, v = u t: it satisfies the
    trapezoidal SCP discretization exactly, so with zero noise and zero dispersion the miss is only
    the RK4 truncation error of the closed loop: sub-millimetre, and shrinking like dt^4
    (halving the step divides it by ~16)."""
    N, tf = 20, 600.0
    t = np.linspace(0.0, tf, N + 1)
    a = np.array([1e-6, -2e-6, 5e-7])
    r0 = np.array([1.0, 2.0, 3.0])
    r = r0 + 0.5 * a * t[:, None] ** 2
    v = a * t[:, None]
    u = np.tile(a, (N + 1, 1))
    sol = _sol(t, r, v, u, np.full(N + 1, 250.0))
    ref = tk.reference_from_solution(sol)
    T = np.linspace(0.0, tf, 77)
    np.testing.assert_allclose(tk.reference_at(ref, T)[:, :3], r0 + 0.5 * a * T[:, None] ** 2, atol=1e-13)
    out = _fly(sol, ZERO, 0.0, QUIET, runs=3)
    assert np.all(out["miss_m"] < 1e-3)
    assert np.all(out["vterm_mms"] < 1e-2)
    fine = _fly(sol, ZERO, 0.0, _settings(runs=1, sigma_r0_km=0.0, sigma_actuation=0.0,
                                                    substeps=10), runs=1)
    assert 12.0 < out["miss_m"][0] / fine["miss_m"][0] < 20.0


def test_replay_of_continuous_solution_rotating_point_mass():
    """Rotating frame + point-mass gravity: nodes sampled from an independent DOP853 integration
    (rtol 1e-12) with first-order-hold thrust; the closed-loop replay without noise must land within
    a centimetre and 1 mm/s (the Hermite reference differs from the truth only by interpolation
    error; the paper's closed-loop scale is metres and tens of mm/s)."""
    mu, om = 4.463e-4, 3.312e-4
    N, tf = 60, 3600.0
    t = np.linspace(0.0, tf, N + 1)
    rng = np.random.default_rng(5)
    u = rng.normal(0.0, 2e-6, (N + 1, 3))

    def rhs(tt, x):
        k = min(int(tt / (tf / N)), N - 1)
        s = tt / (tf / N) - k
        uu = (1 - s) * u[k] + s * u[k + 1]
        r, v = x[:3], x[3:]
        g = -mu * r / np.linalg.norm(r) ** 3
        w = np.array([0.0, 0.0, om])
        acc = -2 * np.cross(w, v) - np.cross(w, np.cross(w, r)) + g + uu
        return np.concatenate([v, acc])

    x0 = np.array([12.0, 1.0, 0.5, 0.0, 0.0, 0.0])
    sol = solve_ivp(rhs, (0, tf), x0, method="DOP853", t_eval=t, rtol=1e-12, atol=1e-14,
                    max_step=tf / N / 4)
    r, v = sol.y[:3].T.copy(), sol.y[3:].T.copy()
    grav = SimpleNamespace(kernel=_pm_kernel, kernel_args=(mu,))
    out = _fly(_sol(t, r, v, u, np.full(N + 1, 250.0)), grav, om, QUIET, runs=1)
    print(out["miss_m"][0], out["vterm_mms"][0])
    assert out["miss_m"][0] < 1e-2
    assert out["vterm_mms"][0] < 1.0


@pytest.mark.parametrize("tf", [60.0, 150.0, 400.0])
def test_pd_error_decays_like_damped_oscillator(tf):
    """Free space, stationary reference, initial offset e0: the tracking error obeys
    e'' + K_v e' + K_p e = 0 (zeta = K_v / (2 sqrt K_p) ~ 0.79); compare with the closed form."""
    kp, kv = 1e-3, 5e-2
    N = 30
    t = np.linspace(0.0, tf, N + 1)
    z = np.zeros((N + 1, 3))
    e0 = np.array([0.010, -0.004, 0.002])
    out = _fly(_sol(t, z, z, z, np.full(N + 1, 250.0)), ZERO, 0.0, QUIET, dr0=e0[None, :])
    wn = math.sqrt(kp)
    zeta = kv / (2 * wn)
    assert zeta == pytest.approx(0.79, abs=0.005)
    wd = wn * math.sqrt(1 - zeta**2)
    env = math.exp(-zeta * wn * tf)
    ex = env * (math.cos(wd * tf) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * tf))
    dex = -env * wn / math.sqrt(1 - zeta**2) * math.sin(wd * tf)
    np.testing.assert_allclose(out["r_end"][0], e0 * ex, rtol=1e-6, atol=1e-8 * 0.01)
    np.testing.assert_allclose(out["v_end"][0], e0 * dex, rtol=1e-6, atol=1e-10 * 0.01)


def _line_solution(N=40, tf=2000.0):
    t = np.linspace(0.0, tf, N + 1)
    a, b = np.array([-3.0, 0.2, 0.0]), np.array([3.0, 0.2, 0.0])
    r = a + (b - a) * (t / tf)[:, None]
    v = np.tile((b - a) / tf, (N + 1, 1))
    return _sol(t, r, v, np.zeros((N + 1, 3)), np.full(N + 1, 250.0))


def test_determinism_and_seed_dependence():
    """Same (mission, seed) -> identical statistics; another seed -> different draws; run i's draws
    do not depend on how many runs are requested."""
    s = _settings(runs=16, substeps=2)
    sol = _line_solution()
    a = mc.run_trajectory(sol, "M03", 4, ZERO, tk.TrackingProblem(0.0, 1.0, s, 0.8))
    b = mc.run_trajectory(sol, "M03", 4, ZERO, tk.TrackingProblem(0.0, 1.0, s, 0.8))
    c = mc.run_trajectory(sol, "M03", 5, ZERO, tk.TrackingProblem(0.0, 1.0, s, 0.8))
    assert a == b
    assert a["miss_mean_m"] != c["miss_mean_m"]
    d1, x1 = tk.draw_dispersions("M03", 4, 16, 80, s)
    d2, x2 = tk.draw_dispersions("M03", 4, [3, 7], 80, s)
    np.testing.assert_array_equal(d1[[3, 7]], d2)
    np.testing.assert_array_equal(x1[[3, 7]], x2)
    assert abs(np.std(x1) - 0.02) < 0.003


def test_audit_catches_dip_into_sphere():
    """A chord through a 1 km sphere at closest approach 0.2 km from its centre: the audited min
    clearance is the analytic 0.2 - 1 = -0.8 km (up to the step sampling)."""
    surf = SimpleNamespace(bounded_kernel=_sphere_bounded, kernel_args=(1.0, 0.0, 0.0, 0.0))
    sol = _line_solution(N=60)
    out = _fly(sol, ZERO, 0.0, QUIET, runs=1, surface=surf)
    assert out["min_clearance_m"][0] == pytest.approx(-800.0, abs=1.0)


def test_audit_on_eros_matches_exact_clearance(core_shape):
    """Eros, zero noise (the run replays the reference).  (a) Straight chord P1 -> P3 (it runs
    inside the body): the audit reports a penetration, and since deep points only get a certified
    bound, exact_min <= audited <= -cutoff.  (b) A descent along a vertex normal to 60 m above the
    surface: under the 150 m threshold the audit is the exact point-triangle distance of
    hoplib.models.geometry.signed_clearance at the step ends."""
    shape = core_shape  # the paper's mesh, or the stand-in body without the PDS files
    from hoplib.models.geometry import signed_clearance, surface_index

    surf = surface_index(shape)
    st = _settings(runs=1, sigma_r0_km=0.0, sigma_actuation=0.0, substeps=2)
    N, tf = 30, 3000.0
    t = np.linspace(0.0, tf, N + 1)
    T = np.arange(1, N * 2 + 1) * (tf / N / 2)

    def line(a, b):
        r = a + (b - a) * (t / tf)[:, None]
        v = np.tile((b - a) / tf, (N + 1, 1))
        return _sol(t, r, v, np.zeros((N + 1, 3)), np.full(N + 1, 250.0))

    P1 = np.array([-0.116, -3.076, 0.942])
    P3 = np.array([15.032, -3.657, 0.466])
    sol = line(P1, P3)
    out = _fly(sol, ZERO, 0.0, st, runs=1, surface=surf)
    ref = tk.reference_from_solution(sol)
    pts = tk.reference_at(ref, T)[tk.step_cruise_mask(ref, 2, 0.8), :3]
    exact = signed_clearance(shape, pts).min() * 1e3
    assert exact <= out["min_clearance_m"][0] <= -150.0

    k = int(np.argmax(shape.vertices[:, 2]))
    top, n = shape.vertices[k], shape.vertex_normals[k]
    sol = line(top + 2.0 * n, top + 0.06 * n)
    ref = tk.reference_from_solution(sol)
    out = tk.simulate(ref, ZERO, tk.TrackingProblem(0.0, 1e3, st, 0.0), np.zeros((1, 3)),
                      np.zeros((1, 2 * N)), surf)
    pts = tk.reference_at(ref, T)[tk.step_cruise_mask(ref, 2, 0.0), :3]  # all but the final node
    exact = signed_clearance(shape, pts).min() * 1e3
    assert 60.0 < exact < 150.0
    assert out["min_clearance_m"][0] == pytest.approx(exact, abs=1e-6)


def test_saturation_and_bad_input():
    """A command far above T_max/m is clipped (saturated fraction 1); malformed input is refused."""
    sol = _line_solution(N=10)
    ref = tk.reference_from_solution(sol)
    s = _settings(runs=1, substeps=1, sigma_actuation=0.0, sigma_r0_km=0.0)
    out = tk.simulate(ref, ZERO, tk.TrackingProblem(0.0, 1e-12, s, 0.8), np.array([[1.0, 0.0, 0.0]]),
                      np.zeros((1, 10)))
    assert out["sat_frac"][0] == 1.0
    with pytest.raises(ValueError, match="xi must be"):
        tk.simulate(ref, ZERO, tk.TrackingProblem(0.0, 1.0, s, 0.8), np.zeros((1, 3)), np.zeros((1, 7)))
    bad = _line_solution(N=10)
    bad.t = bad.t.copy()
    bad.t[3] += 1.0
    with pytest.raises(ValueError, match="uniformly spaced"):
        tk.reference_from_solution(bad)
    with pytest.raises(ValueError, match="no number"):
        tk.mission_number("Mxx")


def test_a_failing_trajectory_is_a_row_not_a_lost_study():
    """Reference: a trajectory with non-uniform node times, which reference_from_solution refuses.  The
    study keeps the good trajectory's runs, gives the bad one a row with status 'error' and the reason,
    and the campaign summary counts it."""
    from hoplib.io import Trajectory

    good_sol = _line_solution()
    n = len(good_sol.t)

    def traj(t, mission):
        return Trajectory(t=t, r=good_sol.r, v=good_sol.v, m=good_sol.m, T=np.zeros((n, 3)), u=good_sol.u,
                          sigma=np.zeros(n), clearance=np.full(n, 1.0), cruise=np.ones(n, bool),
                          meta={"mission": mission, "seed": 0})

    bad_t = good_sol.t.copy()
    bad_t[3] += 0.5 * (bad_t[4] - bad_t[3])
    problem = tk.TrackingProblem(0.0, 1e3, _settings(runs=2, substeps=2), 0.8)
    per, runs = mc.run_study([traj(good_sol.t, "M01"), traj(bad_t, "M02")], ZERO, None, None, problem)
    assert list(per["status"]) == ["ok", "error"]
    assert per.loc[1, "error"].startswith("ValueError: ") and "uniformly spaced" in per.loc[1, "error"]
    assert per.loc[0, "error"] == "" and per.loc[0, "runs"] == 2 and np.isnan(per.loc[1, "runs"])
    assert list(runs["mission"]) == ["M01", "M01"]
    summ, _ = mc.aggregate(per, runs)
    assert summ["trajectories_failed"] == 1 and summ["runs_total"] == 2
    summ_all_failed, _ = mc.aggregate(per.iloc[[1]], runs.iloc[:0])
    assert summ_all_failed["trajectories_failed"] == 1 and np.isnan(summ_all_failed["miss_p997_m"])
