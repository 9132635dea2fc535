"""Rotating-frame translational dynamics and open-loop propagation (paper Sec. II-A).

Frame: asteroid-fixed, rotating at rate ``omega`` (rad/s) about +z.  State: position r (km),
velocity v (km/s), mass m (kg).  Control: thrust acceleration u = T/m (km/s^2).  Gravity comes from
any object with ``field(P) -> (g (n,3) km/s^2, J (n,3,3) 1/s^2)`` (grid or exact polyhedron).

Equations of motion::

    r' = v
    v' = -2 w x v - w x (w x r) + g(r) + u
    m' = -m |u| / v_ex            (equivalently z = ln m, z' = -|u| / v_ex)

The SCP transcription (:mod:`hoplib.scp`) assumes u(t) piecewise linear between nodes
(first-order hold, FOH); :func:`propagate` replays a node history with the same hold.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numba import njit

from hoplib.models.gravity.grid.kernels import grid_point
from hoplib.models.gravity.polyhedron import point_accel, point_field

__all__ = [
    "GravityField",
    "rotating_acceleration",
    "hold_interpolate",
    "Propagation",
    "propagate",
    "propagate_body",
    "register_propagator",
    "replay",
]


class GravityField(Protocol):
    def field(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def rotating_acceleration(r: np.ndarray, v: np.ndarray, omega: float) -> np.ndarray:
    """Coriolis + centrifugal acceleration -2 w x v - w x (w x r), w = omega z-hat.

    r (..., 3) km, v (..., 3) km/s, omega rad/s -> (..., 3) km/s^2.
    """
    r = np.asarray(r, float)
    v = np.asarray(v, float)
    out = np.empty(np.broadcast_shapes(r.shape, v.shape))
    w2 = omega * omega
    out[..., 0] = 2.0 * omega * v[..., 1] + w2 * r[..., 0]
    out[..., 1] = -2.0 * omega * v[..., 0] + w2 * r[..., 1]
    out[..., 2] = 0.0
    return out


def hold_interpolate(t_nodes: np.ndarray, values: np.ndarray, hold: str = "foh") -> Callable[[float], Any]:
    """Return f(t) interpolating node ``values`` (N+1, ...) at times ``t_nodes`` (N+1,) s.

    hold="foh": piecewise linear (the SCP discretization's assumption);
    hold="zoh": value of the interval's left node (right-continuous steps).
    """
    t_nodes = np.asarray(t_nodes, float)
    values = np.asarray(values, float)
    if hold not in ("foh", "zoh"):
        raise ValueError(f"hold must be 'foh' or 'zoh', got {hold!r}")
    if len(t_nodes) != len(values):
        raise ValueError(f"t_nodes has {len(t_nodes)} entries but values has {len(values)}")
    n = len(t_nodes) - 1

    def f(t: float) -> np.ndarray:
        k = int(np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, n - 1))
        if hold == "zoh":
            return values[k]
        tau = (t - t_nodes[k]) / (t_nodes[k + 1] - t_nodes[k])
        return (1.0 - tau) * values[k] + tau * values[k + 1]

    return f


@njit(fastmath=False, error_model="numpy", inline="always")
def propagate_body(kernel, kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh, thrust, dense,
                    R, V, M):  # pragma: no cover - compiled
    """Single-trajectory RK4 of :func:`propagate` in one compiled loop: the gravity point kernel
    ``kernel(*kargs, x, y, z, g_out, J_out)`` is called directly (no Python call per stage).  Same
    arithmetic, stage by stage, as :func:`_rk4_interval`; fills R, V (n_out,3) and M (n_out,).
    Not cached itself (a dispatcher in a signature changes its cache key in every process, numba
    issue 6264): the cached specializations below fix the kernel as a global, and inline this body
    (called, not inlined, a kernel passed as an argument makes them uncacheable "dynamic globals")."""
    g = np.empty(3)
    J = np.empty((3, 3))
    ks = np.empty((4, 7))
    x = np.empty(7)
    y = np.empty(7)
    ust = np.empty((3, 3))
    for c in range(3):
        x[c] = r0[c]
        x[3 + c] = v0[c]
    x[6] = m0
    for c in range(3):
        R[0, c] = x[c]
        V[0, c] = x[3 + c]
    M[0] = x[6]
    n_int = t_nodes.shape[0] - 1
    w2 = omega * omega
    out = 0
    for k in range(n_int):
        dt = (t_nodes[k + 1] - t_nodes[k]) / substeps
        for j in range(substeps):
            if foh:
                s0 = j / substeps
                s1 = (j + 1) / substeps
                for c in range(3):
                    ust[0, c] = (1 - s0) * u_nodes[k, c] + s0 * u_nodes[k + 1, c]
                    ust[2, c] = (1 - s1) * u_nodes[k, c] + s1 * u_nodes[k + 1, c]
            else:
                for c in range(3):
                    ust[0, c] = u_nodes[k, c]
                    ust[2, c] = u_nodes[k, c]
            for c in range(3):
                ust[1, c] = 0.5 * (ust[0, c] + ust[2, c])
            for st in range(4):
                if st == 0:
                    for i in range(7):
                        y[i] = x[i]
                    ui = 0
                elif st < 3:
                    for i in range(7):
                        y[i] = x[i] + 0.5 * dt * ks[st - 1, i]
                    ui = 1
                else:
                    for i in range(7):
                        y[i] = x[i] + dt * ks[2, i]
                    ui = 2
                kernel(*kargs, y[0], y[1], y[2], g, J)
                if thrust:
                    a0 = ust[ui, 0] / y[6]
                    a1 = ust[ui, 1] / y[6]
                    a2 = ust[ui, 2] / y[6]
                else:
                    a0 = ust[ui, 0]
                    a1 = ust[ui, 1]
                    a2 = ust[ui, 2]
                ks[st, 0] = y[3]
                ks[st, 1] = y[4]
                ks[st, 2] = y[5]
                ks[st, 3] = (2.0 * omega * y[4] + w2 * y[0]) + g[0] + a0
                ks[st, 4] = (-2.0 * omega * y[3] + w2 * y[1]) + g[1] + a1
                ks[st, 5] = 0.0 + g[2] + a2
                ks[st, 6] = -y[6] * np.sqrt(a0 * a0 + a1 * a1 + a2 * a2) / v_ex
            for i in range(7):
                x[i] = x[i] + dt / 6.0 * (ks[0, i] + 2 * ks[1, i] + 2 * ks[2, i] + ks[3, i])
            if dense or j == substeps - 1:
                out += 1
                for c in range(3):
                    R[out, c] = x[c]
                    V[out, c] = x[3 + c]
                M[out] = x[6]


@njit(cache=True, fastmath=False, error_model="numpy")
def _propagate_polyhedron(kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh, thrust, dense,
                          R, V, M):  # pragma: no cover - compiled
    propagate_body(point_accel, kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh, thrust,
                    dense, R, V, M)


@njit(cache=True, fastmath=False, error_model="numpy")
def _propagate_grid(kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh, thrust, dense,
                    R, V, M):  # pragma: no cover - compiled
    propagate_body(grid_point, kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh, thrust,
                    dense, R, V, M)


#: cached compiled single-trajectory propagators by gravity point kernel (the exact polyhedron's, the
#: gravity grid's; other fields register theirs with :func:`register_propagator`); the polyhedron's
#: flies :func:`point_accel`, the acceleration of :func:`point_field` without its gradient (the same g)
_PROPAGATORS: dict[Any, Callable] = {point_field: _propagate_polyhedron, grid_point: _propagate_grid}


def register_propagator(kernel: Any, compiled: Callable) -> None:
    """Register the cached specialization ``compiled(kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex,
    substeps, foh, thrust, dense, R, V, M)`` of :func:`propagate_body` for a gravity point kernel (as the
    model-error study does for its truth fields), so :func:`propagate` flies that field in one compiled
    loop, cached on disk."""
    _PROPAGATORS[kernel] = compiled


def _compiled_propagator(kernel: Any) -> Callable | None:
    """The cached compiled single-trajectory propagator for a gravity point kernel, else None."""
    return _PROPAGATORS.get(kernel)


class _KernelField:
    """``field`` through an njit single-point kernel, point by point: for a few points and a kernel
    without a compiled propagator, this avoids the per-call overhead of a batched (threaded) ``field``."""

    def __init__(self, gravity: Any) -> None:
        self.kernel = gravity.kernel
        self.args = tuple(gravity.kernel_args)

    def field(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        P = np.atleast_2d(P)
        g = np.empty((len(P), 3))
        J = np.empty((len(P), 3, 3))
        for i in range(len(P)):
            self.kernel(*self.args, float(P[i, 0]), float(P[i, 1]), float(P[i, 2]), g[i], J[i])
        return g, J


@dataclass(frozen=True)
class Propagation:
    """How :func:`propagate` integrates: rotation rate omega_rad_s (rad/s about +z), exhaust velocity
    v_ex_kms (km/s), RK4 substeps per node interval, hold "foh" (piecewise linear, consistent with
    :mod:`hoplib.scp`) or "zoh", control "acceleration" (u = T/m, km/s^2) or "thrust" (T, kN = kg km/s^2,
    divided by the propagated mass), dense=True to return every RK4 step end instead of the nodes."""

    omega_rad_s: float
    v_ex_kms: float
    substeps: int = 4
    hold: str = "foh"
    control: str = "acceleration"
    dense: bool = False

    def __post_init__(self) -> None:
        if self.substeps < 1:
            raise ValueError("substeps must be >= 1")
        if self.control not in ("acceleration", "thrust"):
            raise ValueError(f"control must be 'acceleration' or 'thrust', got {self.control!r}")
        if self.hold not in ("foh", "zoh"):
            raise ValueError(f"hold must be 'foh' or 'zoh', got {self.hold!r}")


def _rhs(gravity: GravityField, prop: Propagation, rr: np.ndarray, vv: np.ndarray, mm: np.ndarray,
         uu: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r', v', m') in km/s, km/s^2, kg/s for positions rr (n,3) km, velocities vv (n,3) km/s, masses
    mm (n,) kg and the control uu (3,) (km/s^2 or kN, per ``prop.control``)."""
    g, _ = gravity.field(rr)
    if prop.control == "thrust":
        acc_u = uu[None, :] / mm[:, None]
    else:
        acc_u = np.broadcast_to(uu, rr.shape)
    a = rotating_acceleration(rr, vv, prop.omega_rad_s) + g + acc_u
    un = np.linalg.norm(acc_u, axis=1)
    return vv, a, -mm * un / prop.v_ex_kms


def _rk4_interval(gravity: GravityField, prop: Propagation, state: tuple, dt: float, u_a: np.ndarray,
                  u_b: np.ndarray, sink: Callable[[int, tuple], None]) -> tuple:
    """``prop.substeps`` RK4 steps of dt s from state (r km, v km/s, m kg) with the control held between
    the interval's end values u_a, u_b; ``sink(j, state)`` is called after step j.  Returns the end state."""
    r, v, m = state
    substeps = prop.substeps
    for j in range(substeps):
        if prop.hold == "foh":
            s0, s1 = j / substeps, (j + 1) / substeps
            ua = (1 - s0) * u_a + s0 * u_b
            ub = (1 - s1) * u_a + s1 * u_b
        else:
            ua = ub = u_a
        um = 0.5 * (ua + ub)
        k1 = _rhs(gravity, prop, r, v, m, ua)
        k2 = _rhs(gravity, prop, r + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1], m + 0.5 * dt * k1[2], um)
        k3 = _rhs(gravity, prop, r + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1], m + 0.5 * dt * k2[2], um)
        k4 = _rhs(gravity, prop, r + dt * k3[0], v + dt * k3[1], m + dt * k3[2], ub)
        r = r + dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        m = m + dt / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        sink(j, (r, v, m))
    return r, v, m


def propagate(
    r0: np.ndarray,
    v0: np.ndarray,
    m0: float | np.ndarray,
    t_nodes: np.ndarray,
    u_nodes: np.ndarray,
    gravity: GravityField,
    prop: Propagation,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Open-loop RK4 propagation of a node control history through the rotating-frame EOM.

    r0 (3,) or (n_traj,3) km; v0 same shape, km/s; m0 kg (scalar or (n_traj,)).
    t_nodes (N+1,) s; u_nodes (N+1,3) km/s^2 when prop.control="acceleration" (u = T/m, the SCP control)
    or kN = kg km/s^2 when prop.control="thrust" (T, divided by the propagated mass).
    prop: a :class:`Propagation` (omega rad/s, v_ex km/s, RK4 substeps per node interval, hold, control,
    dense); stage times fall on the hold's exact values.
    Returns r (N+1, [n_traj,] 3) km, v (same) km/s, m (N+1, [n_traj]) kg at the nodes, or with
    prop.dense=True at every RK4 step end (N*substeps+1 rows, the nodes at every substeps-th row).
    Gravity is evaluated for all trajectories at once (one ``field`` call per RK4 stage).  For up to
    four trajectories on a field with a registered propagator (the exact polyhedron, the gravity grid,
    :func:`register_propagator`), each
    trajectory is integrated instead by one cached compiled loop calling the kernel (the same
    arithmetic stage by stage, without a Python call per stage); another object with a point kernel
    (``kernel``/``kernel_args``) is evaluated point by point through it.
    """
    t_nodes = np.asarray(t_nodes, float)
    u_nodes = np.asarray(u_nodes, float)
    if u_nodes.shape != (len(t_nodes), 3):
        raise ValueError(f"u_nodes must be (N+1,3) = ({len(t_nodes)},3), got {u_nodes.shape}")
    single = np.ndim(r0) == 1
    r = np.atleast_2d(np.asarray(r0, float)).copy()
    v = np.atleast_2d(np.asarray(v0, float)).copy()
    m = np.broadcast_to(np.asarray(m0, float), (len(r),)).copy()
    n_int = len(t_nodes) - 1
    substeps, dense = prop.substeps, prop.dense
    n_out = n_int * substeps + 1 if dense else n_int + 1
    R = np.empty((n_out,) + r.shape)
    V = np.empty_like(R)
    M = np.empty((n_out, len(r)))
    few = len(r) <= 4 and hasattr(gravity, "kernel") and hasattr(gravity, "kernel_args")
    compiled = _compiled_propagator(gravity.kernel) if few else None
    if compiled is not None:
        kargs = tuple(gravity.kernel_args)
        for i in range(len(r)):
            Ri, Vi, Mi = np.empty((n_out, 3)), np.empty((n_out, 3)), np.empty(n_out)
            compiled(kargs, r[i], v[i], float(m[i]), t_nodes, u_nodes, float(prop.omega_rad_s),
                     float(prop.v_ex_kms), int(substeps), prop.hold == "foh", prop.control == "thrust",
                     bool(dense), Ri, Vi, Mi)
            R[:, i], V[:, i], M[:, i] = Ri, Vi, Mi
        if single:
            return R[:, 0], V[:, 0], M[:, 0]
        return R, V, M
    if few:
        gravity = _KernelField(gravity)
    R[0], V[0], M[0] = r, v, m
    state = (r, v, m)
    for k in range(n_int):
        dt = (t_nodes[k + 1] - t_nodes[k]) / substeps

        def sink(j: int, st: tuple, k: int = k) -> None:
            if dense:
                i = k * substeps + j + 1
                R[i], V[i], M[i] = st

        state = _rk4_interval(gravity, prop, state, dt, u_nodes[k], u_nodes[k + 1], sink)
        if not dense:
            R[k + 1], V[k + 1], M[k + 1] = state
    if single:
        return R[:, 0], V[:, 0], M[:, 0]
    return R, V, M


def replay(solution: Any, gravity: GravityField, omega: float | None = None, v_ex_kms: float | None = None,
           substeps: int = 4, hold: str = "foh") -> tuple[float, float, np.ndarray, np.ndarray]:
    """Open-loop replay of a :class:`hoplib.scp.HopSolution`'s acceleration history u (FOH by default).

    Starts from the solution's first node (r, v, m); omega rad/s and v_ex km/s default to the
    values stored on the solution (``omega_rad_s``, ``v_ex_kms``).
    Returns (terminal position miss km, terminal velocity miss km/s, r (N+1,3) km, v (N+1,3) km/s),
    misses measured against the solution's last node (the target and zero velocity).
    """
    omega = float(solution.omega_rad_s if omega is None else omega)
    v_ex_kms = float(solution.v_ex_kms if v_ex_kms is None else v_ex_kms)
    R, V, _ = propagate(solution.r[0], solution.v[0], solution.m[0], solution.t, solution.u, gravity,
                        Propagation(omega, v_ex_kms, substeps=substeps, hold=hold))
    miss = float(np.linalg.norm(R[-1] - solution.r[-1]))
    vmiss = float(np.linalg.norm(V[-1] - solution.v[-1]))
    return miss, vmiss, R, V
