"""Rotating-frame dynamics and open-loop propagation (hoplib.dynamics)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hoplib.dynamics.propagation import Propagation, hold_interpolate, propagate, rotating_acceleration

OMEGA = 3.312e-4  # rad/s, paper Table II
V_EX = 220.0 * 9.80665 / 1000.0  # km/s


class ZeroField:
    def field(self, P):
        P = np.atleast_2d(P)
        return np.zeros_like(P), np.zeros((len(P), 3, 3))


class PointMass:
    """Point-mass field mu/r^2 at the origin (analytic g and J)."""

    def __init__(self, mu):
        self.mu = mu

    def field(self, P):
        P = np.atleast_2d(P)
        r = np.linalg.norm(P, axis=1)
        g = -self.mu * P / r[:, None] ** 3
        J = self.mu * (3 * P[:, :, None] * P[:, None, :] / r[:, None, None] ** 5
                       - np.eye(3)[None] / r[:, None, None] ** 3)
        return g, J


def test_rotating_acceleration_matches_cross_products():
    """Reference: -2 w x v - w x (w x r) with numpy cross products."""
    rng = np.random.default_rng(1)
    r, v = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    w = np.array([0.0, 0.0, OMEGA])
    ref = -2 * np.cross(w, v) - np.cross(w, np.cross(w, r))
    assert np.allclose(rotating_acceleration(r, v, OMEGA), ref, rtol=1e-14, atol=1e-20)


def test_inertially_fixed_point_rotates_backwards():
    """Reference (analytic): with no force a point at rest in the inertial frame appears in the
    rotating frame as r(t) = Rz(-omega t) r0, starting with v0 = -w x r0."""
    r0 = np.array([12.0, -3.0, 2.0])
    v0 = -np.cross([0, 0, OMEGA], r0)
    t = np.linspace(0.0, 4 * 3600.0, 121)
    R, V, M = propagate(r0, v0, 250.0, t, np.zeros((len(t), 3)), ZeroField(),
                        Propagation(OMEGA, V_EX, substeps=2))
    th = -OMEGA * t
    ref = np.stack([np.cos(th) * r0[0] - np.sin(th) * r0[1], np.sin(th) * r0[0] + np.cos(th) * r0[1],
                    np.full_like(t, r0[2])], axis=1)
    # RK4 global error ~ (omega dt)^4 / 120 * omega t * |r| = (0.02)^4 / 120 * 4.8 * 12 km ~ 8e-8 km
    assert np.max(np.linalg.norm(R - ref, axis=1)) < 5e-7
    assert np.all(M == 250.0)


def test_mass_follows_rocket_equation():
    """Reference (analytic): constant |u| gives m(t) = m0 exp(-|u| t / v_ex)."""
    t = np.linspace(0.0, 3600.0, 61)
    u = np.tile([3e-5, -2e-5, 1e-5], (len(t), 1))
    _, _, M = propagate(np.array([20.0, 0, 0]), np.zeros(3), 250.0, t, u, ZeroField(),
                        Propagation(OMEGA, V_EX))
    ref = 250.0 * np.exp(-np.linalg.norm(u[0]) * t / V_EX)
    assert np.max(np.abs(M - ref)) < 1e-9


def test_thrust_and_acceleration_controls_agree():
    """Reference: thrust T = m(t) u replayed as control="thrust" equals the acceleration replay."""
    t = np.linspace(0.0, 1800.0, 31)
    u = np.tile([4e-5, 0.0, 0.0], (len(t), 1))
    R1, V1, M1 = propagate(np.array([20.0, 0, 0]), np.zeros(3), 250.0, t, u, PointMass(4.46e-4),
                           Propagation(OMEGA, V_EX, substeps=8))
    T = M1[:, None] * u
    R2, _, M2 = propagate(np.array([20.0, 0, 0]), np.zeros(3), 250.0, t, T, PointMass(4.46e-4),
                          Propagation(OMEGA, V_EX, substeps=8, control="thrust"))
    # the thrust replay interpolates T linearly while m(t) is exponential: relative acceleration error
    # (lambda h)^2 s(1-s)/2 with lambda h = |u| h / v_ex = 1.1e-3 -> ~1e-7 of the ~65 km thrust
    # displacement, i.e. ~7e-6 km
    assert np.max(np.linalg.norm(R1 - R2, axis=1)) < 2e-5
    assert np.max(np.abs(M1 - M2)) < 5e-6  # same ~1e-7 relative error on the 8 kg burnt


@pytest.fixture(scope="module")
def shape(core_shape):
    """The mesh under test: the paper's Eros model, or the committed stand-in without the PDS files."""
    return core_shape


def test_rk4_foh_matches_dop853_on_exact_polyhedron(shape):
    """Reference: scipy DOP853 (rtol 1e-11) with the same piecewise-linear thrust on the exact
    polyhedral gravity, integrated interval by interval (kinks of the FOH at the nodes)."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    grav = PolyhedralGravity(shape)
    rng = np.random.default_rng(7)
    n = 20
    t = np.linspace(0.0, 1800.0, n + 1)
    u = rng.uniform(-1, 1, size=(n + 1, 3)) * 3e-5
    r0 = np.array([20.0, 1.0, 2.0])
    v0 = np.array([-2e-3, 1e-3, 0.0])
    R, V, M = propagate(r0, v0, 250.0, t, u, grav, Propagation(OMEGA, V_EX, substeps=4))
    uf = hold_interpolate(t, u)

    g, J = np.empty(3), np.empty((3, 3))

    def f(tt, x):
        grav.kernel(*grav.kernel_args, x[0], x[1], x[2], g, J)  # the same field, one point at a time
        a = rotating_acceleration(x[:3], x[3:6], OMEGA) + g + uf(tt)
        return np.concatenate([x[3:6], a])

    x = np.concatenate([r0, v0])
    for k in range(n):
        x = solve_ivp(f, (t[k], t[k + 1]), x, method="DOP853", rtol=1e-11, atol=1e-14).y[:, -1]
    # RK4 with 22.5 s steps: local error ~ (dt/T_dyn)^5 with T_dyn ~ 1/sqrt(|J|) ~ 2000 s, far below 1 mm
    assert np.linalg.norm(R[-1] - x[:3]) < 1e-6
    assert np.linalg.norm(V[-1] - x[3:]) < 1e-9


def test_batch_propagation_equals_single():
    """Reference: propagating two trajectories at once equals propagating them one by one."""
    t = np.linspace(0.0, 1200.0, 21)
    u = np.tile([1e-5, 2e-5, 0.0], (len(t), 1))
    pm = PointMass(4.46e-4)
    r0 = np.array([[20.0, 0, 0], [0, 18.0, 1.0]])
    v0 = np.zeros((2, 3))
    Rb, _, _ = propagate(r0, v0, np.array([250.0, 240.0]), t, u, pm, Propagation(OMEGA, V_EX))
    for i in range(2):
        Ri, _, _ = propagate(r0[i], v0[i], [250.0, 240.0][i], t, u, pm, Propagation(OMEGA, V_EX))
        assert np.allclose(Rb[:, i], Ri, rtol=0, atol=1e-13)


class _PointByPoint:
    """A gravity object with ``field`` only, evaluating the point kernel in Python, point by point."""

    def __init__(self, grav):
        self.grav = grav

    def field(self, P):
        P = np.atleast_2d(P)
        g, J = np.empty((len(P), 3)), np.empty((len(P), 3, 3))
        for i, p in enumerate(P):
            self.grav.kernel(*self.grav.kernel_args, p[0], p[1], p[2], g[i], J[i])
        return g, J


@pytest.mark.parametrize("hold,control,dense", [("foh", "acceleration", True), ("foh", "thrust", False),
                                                ("zoh", "acceleration", False), ("zoh", "thrust", True)])
def test_compiled_kernel_loop_equals_python_stages(shape, hold, control, dense, monkeypatch):
    """Reference: the generic stage-by-stage RK4 (Python, one ``field`` call per stage) on the same
    point kernel; the compiled single-trajectory loop must give the same numbers."""
    from hoplib.dynamics import propagation as dynamics
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    calls = []
    compiled = dynamics._propagate_polyhedron

    def counted(*args):
        calls.append(1)
        return compiled(*args)

    from hoplib.models.gravity.polyhedron import point_field

    monkeypatch.setitem(dynamics._PROPAGATORS, point_field, counted)  # the registered specialization

    grav = PolyhedralGravity(shape)
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1500.0, 16)
    u = rng.uniform(-1, 1, size=(len(t), 3)) * 3e-5 * (250.0 if control == "thrust" else 1.0)
    prop = Propagation(OMEGA, V_EX, substeps=3, hold=hold, control=control, dense=dense)
    r0, v0 = np.array([19.0, 2.0, 1.0]), np.array([-1e-3, 2e-3, 1e-4])
    fast = propagate(r0, v0, 250.0, t, u, grav, prop)
    slow = propagate(r0, v0, 250.0, t, u, _PointByPoint(grav), prop)
    assert fast[0].shape == ((len(t) - 1) * 3 + 1 if dense else len(t), 3)
    assert len(calls) == 1  # the compiled loop ran for the kernel-carrying gravity, not for the wrapper
    for a, b in zip(fast, slow, strict=True):
        assert np.allclose(a, b, rtol=1e-14, atol=1e-15)
    two = propagate(np.stack([r0, r0 + 0.5]), np.stack([v0, v0]), 250.0, t, u, grav, prop)
    assert np.array_equal(two[0][:, 0], fast[0])


def test_hold_interpolate_and_errors():
    """Reference: hand-computed FOH / ZOH values."""
    t = np.array([0.0, 10.0, 20.0])
    vals = np.array([[0.0], [10.0], [0.0]])
    assert hold_interpolate(t, vals)(5.0)[0] == pytest.approx(5.0)
    assert hold_interpolate(t, vals)(15.0)[0] == pytest.approx(5.0)
    assert hold_interpolate(t, vals, "zoh")(15.0)[0] == 10.0
    with pytest.raises(ValueError, match="hold"):
        hold_interpolate(t, vals, "spline")
    with pytest.raises(ValueError, match="u_nodes"):
        propagate(np.zeros(3), np.zeros(3), 1.0, t, np.zeros((2, 3)), ZeroField(), Propagation(OMEGA, V_EX))
    with pytest.raises(ValueError, match="substeps"):
        Propagation(OMEGA, V_EX, substeps=0)
    with pytest.raises(ValueError, match="control"):
        Propagation(OMEGA, V_EX, control="force")
    with pytest.raises(ValueError, match="hold"):
        Propagation(OMEGA, V_EX, hold="spline")
