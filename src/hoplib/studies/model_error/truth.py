"""Truth gravity of the model-error study: each truth model's field as the design field plus a difference
(exact where it must be, a tube approximation along the reference elsewhere) and its numba kernels, with
cached specializations of the tracker for them.  Units: km, s, kg; km/s^2."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from hoplib.dynamics.propagation import propagate_body, register_propagator
from hoplib.dynamics.tracker import fly_one, register_compiled
from hoplib.models.body import G_KM3_KG_S2, Shape
from hoplib.models.geometry import bounded_kernel
from hoplib.models.gravity.grid.kernels import grid_point
from hoplib.models.gravity.polyhedron import point_field
from hoplib.studies.model_error.config import TruthModel

__all__ = ["TruthGravity", "ResolvedTruth", "build_truth", "reference_tube", "truth_gravity",
           "exact_truth_gravity"]


_EMPTY_TUBE = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 9)))


@njit(cache=True)
def _tube_add(P, D, DJ, x, y, z, g, J):
    """Add the along-reference first-order shape difference at (x, y, z) km to g (km/s^2) and J (1/s^2)."""
    n = P.shape[0]
    best = np.inf
    kb = 0
    sb = 0.0
    for k in range(n - 1):
        ax = P[k + 1, 0] - P[k, 0]
        ay = P[k + 1, 1] - P[k, 1]
        az = P[k + 1, 2] - P[k, 2]
        bx = x - P[k, 0]
        by = y - P[k, 1]
        bz = z - P[k, 2]
        aa = ax * ax + ay * ay + az * az
        s = (ax * bx + ay * by + az * bz) / aa if aa > 0.0 else 0.0
        s = min(1.0, max(0.0, s))
        dx = bx - s * ax
        dy = by - s * ay
        dz = bz - s * az
        d2 = dx * dx + dy * dy + dz * dz
        if d2 < best:
            best = d2
            kb = k
            sb = s
    px = (1.0 - sb) * P[kb, 0] + sb * P[kb + 1, 0]
    py = (1.0 - sb) * P[kb, 1] + sb * P[kb + 1, 1]
    pz = (1.0 - sb) * P[kb, 2] + sb * P[kb + 1, 2]
    rx = x - px
    ry = y - py
    rz = z - pz
    for i in range(3):
        gi = (1.0 - sb) * D[kb, i] + sb * D[kb + 1, i]
        j0 = (1.0 - sb) * DJ[kb, 3 * i] + sb * DJ[kb + 1, 3 * i]
        j1 = (1.0 - sb) * DJ[kb, 3 * i + 1] + sb * DJ[kb + 1, 3 * i + 1]
        j2 = (1.0 - sb) * DJ[kb, 3 * i + 2] + sb * DJ[kb + 1, 3 * i + 2]
        g[i] += gi + j0 * rx + j1 * ry + j2 * rz
        J[i, 0] += j0
        J[i, 1] += j1
        J[i, 2] += j2


@njit(cache=True)
def _scale_shift(s, dx, dy, w2, u, g, J):  # pragma: no cover - compiled
    """g (km/s^2), J (1/s^2) times the density scale s, minus the centrifugal change of the centre-of-mass
    offset (dx, dy) km (w2 = omega^2, 1/s^2); returns s u (km^2/s^2)."""
    for i in range(3):
        g[i] *= s
        for k in range(3):
            J[i, k] *= s
    g[0] -= w2 * dx
    g[1] -= w2 * dy
    return s * u


@njit(cache=True)
def _tube_finish(s, dx, dy, w2, P, D, DJ, xs, ys, zs, u, g, J):  # pragma: no cover - compiled
    """The truth field from the design field g, J (filled at the shifted point xs, ys, zs km): plus the
    tube shape difference, times s, minus the centrifugal change; returns U (km^2/s^2)."""
    if P.shape[0] > 1:
        _tube_add(P, D, DJ, xs, ys, zs, g, J)
    return _scale_shift(s, dx, dy, w2, u, g, J)


@njit(cache=True)
def _exact_finish(s, dx, dy, w2, u, u2, u1, g, J, g2, J2, g1, J1):  # pragma: no cover - compiled
    """The truth field from the design field (g, J, u) and the two polyhedra's (2: truth shape, 1: design
    shape) at the shifted point; returns U (km^2/s^2)."""
    for i in range(3):
        g[i] = s * (g[i] + g2[i] - g1[i])
        for k in range(3):
            J[i, k] = s * (J[i, k] + J2[i, k] - J1[i, k])
    g[0] -= w2 * dx
    g[1] -= w2 * dy
    return s * (u + u2 - u1)


@njit
def _truth_tube(s, dx, dy, dz, w2, P, D, DJ, bk, *rest):
    """Truth field with the tube shape difference.  rest = (*design kernel args, x, y, z, g_out, J_out):
    fills g_out (3,) km/s^2 and J_out (3,3) 1/s^2 at (x, y, z) km, returns U (km^2/s^2)."""
    g = rest[-2]
    J = rest[-1]
    xs = rest[-5] - dx
    ys = rest[-4] - dy
    zs = rest[-3] - dz
    u = bk(*rest[:-5], xs, ys, zs, g, J)
    return _tube_finish(s, dx, dy, w2, P, D, DJ, xs, ys, zs, u, g, J)


@njit
def _truth_exact(s, dx, dy, dz, w2, k2, v2, f2, e2, E2, n2, r2, k1, v1, f1, e1, E1, n1, r1, bk, *rest):
    """Truth field with the exact shape difference k2 - k1 (two polyhedron kernels with their six arguments).
    rest = (*design kernel args, x, y, z, g_out, J_out); km, km/s^2, 1/s^2; returns U (km^2/s^2)."""
    g = rest[-2]
    J = rest[-1]
    xs = rest[-5] - dx
    ys = rest[-4] - dy
    zs = rest[-3] - dz
    u = bk(*rest[:-5], xs, ys, zs, g, J)
    g2 = np.empty(3)
    J2 = np.empty((3, 3))
    g1 = np.empty(3)
    J1 = np.empty((3, 3))
    u2 = k2(v2, f2, e2, E2, n2, r2, xs, ys, zs, g2, J2)
    u1 = k1(v1, f1, e1, E1, n1, r1, xs, ys, zs, g1, J1)
    return _exact_finish(s, dx, dy, w2, u, u2, u1, g, J, g2, J2, g1, J1)


# Cached specializations for the design field the pipeline flies (the gravity grid): the design and
# shape kernels are globals, not arguments, so no dispatcher is in a signature (see
# montecarlo.tracker_kernel); same arithmetic as the generic kernels above.
@njit(cache=True)
def _truth_tube_grid(s, dx, dy, dz, w2, P, D, DJ, *rest):  # pragma: no cover - compiled
    """:func:`_truth_tube` on the gravity grid design field."""
    g = rest[-2]
    J = rest[-1]
    xs = rest[-5] - dx
    ys = rest[-4] - dy
    zs = rest[-3] - dz
    u = grid_point(*rest[:-5], xs, ys, zs, g, J)
    return _tube_finish(s, dx, dy, w2, P, D, DJ, xs, ys, zs, u, g, J)


@njit(cache=True)
def _truth_exact_grid(s, dx, dy, dz, w2, v2, f2, e2, E2, n2, r2, v1, f1, e1, E1, n1, r1,
                      *rest):  # pragma: no cover - compiled
    """:func:`_truth_exact` with polyhedron kernels for both shapes, on the gravity grid design field."""
    g = rest[-2]
    J = rest[-1]
    xs = rest[-5] - dx
    ys = rest[-4] - dy
    zs = rest[-3] - dz
    u = grid_point(*rest[:-5], xs, ys, zs, g, J)
    g2 = np.empty(3)
    J2 = np.empty((3, 3))
    g1 = np.empty(3)
    J1 = np.empty((3, 3))
    u2 = point_field(v2, f2, e2, E2, n2, r2, xs, ys, zs, g2, J2)
    u1 = point_field(v1, f1, e1, E1, n1, r1, xs, ys, zs, g1, J1)
    return _exact_finish(s, dx, dy, w2, u, u2, u1, g, J, g2, J2, g1, J1)


@njit(parallel=True, cache=True)
def _mc_tube_grid_surface(gargs, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
                          r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac):  # pragma: no cover
    for i in prange(r0.shape[0]):
        fly_one(_truth_tube_grid, gargs, bounded_kernel, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv,
                tmax, substeps, r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac, i)


@njit(parallel=True, cache=True)
def _mc_exact_grid_surface(gargs, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
                           r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac):  # pragma: no cover
    for i in prange(r0.shape[0]):
        fly_one(_truth_exact_grid, gargs, bounded_kernel, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv,
                tmax, substeps, r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac, i)


register_compiled(_truth_tube_grid, bounded_kernel, _mc_tube_grid_surface)
register_compiled(_truth_exact_grid, bounded_kernel, _mc_exact_grid_surface)


@njit(cache=True)
def _truth_polyhedron(s, dx, dy, dz, w2, *rest):  # pragma: no cover - compiled
    """The truth field on exact gravity: the truth shape's polyhedron (the design one when the model keeps
    the design shape) at the shifted point, times s, minus the centrifugal change.  rest = (*polyhedron
    kernel args, x, y, z, g_out, J_out); km, km/s^2, 1/s^2; returns U (km^2/s^2)."""
    g = rest[-2]
    J = rest[-1]
    xs = rest[-5] - dx
    ys = rest[-4] - dy
    zs = rest[-3] - dz
    u = point_field(*rest[:-5], xs, ys, zs, g, J)
    return _scale_shift(s, dx, dy, w2, u, g, J)


@njit(cache=True, fastmath=False, error_model="numpy")
def _propagate_truth_polyhedron(kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh, thrust,
                                dense, R, V, M):  # pragma: no cover - compiled
    propagate_body(_truth_polyhedron, kargs, r0, v0, m0, t_nodes, u_nodes, omega, v_ex, substeps, foh,
                   thrust, dense, R, V, M)


register_propagator(_truth_polyhedron, _propagate_truth_polyhedron)


@njit
def _batch(kern, kargs, P, g, J):
    for i in range(P.shape[0]):
        kern(*kargs, P[i, 0], P[i, 1], P[i, 2], g[i], J[i])


class TruthGravity:
    """A truth field with the njit point kernel ``kernel(*kernel_args, x, y, z, g_out, J_out) -> U`` (the
    Monte Carlo's gravity interface) and ``field(P) -> (g (n,3) km/s^2, J (n,3,3) 1/s^2)`` at P (n,3) km."""

    def __init__(self, kernel, kernel_args: tuple, description: str = "") -> None:
        self.kernel = kernel
        self.kernel_args = tuple(kernel_args)
        self.description = description

    def field(self, P) -> tuple[np.ndarray, np.ndarray]:
        P = np.ascontiguousarray(np.atleast_2d(np.asarray(P, np.float64)))
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3) km, got {P.shape}")
        g = np.empty((len(P), 3))
        J = np.empty((len(P), 3, 3))
        _batch(self.kernel, self.kernel_args, P, g, J)
        return g, J

    def acceleration(self, P) -> np.ndarray:
        """g, (n,3) km/s^2, at P (n,3) km."""
        return self.field(P)[0]


@dataclass(frozen=True)
class ResolvedTruth:
    """A truth model with numbers: density_scale (-), com_offset_km (3,) km, shape_gravity: the
    exact truth-shape polyhedron (or None), design_exact: the exact design polyhedron."""

    model: TruthModel
    density_scale: float
    com_offset_km: np.ndarray
    shape_gravity: object
    design_exact: object


def build_truth(
    model: TruthModel,
    design_shape: Shape,
    design_exact,
    density_kg_m3: float,
    truth_shape: Shape | None = None,
    near15a=None,
) -> ResolvedTruth:
    """Resolve ``model`` against the design polyhedron (``design_shape``, its exact gravity
    ``design_exact``, density kg/m^3), the truth shape (when the model names one) and the NEAR15A field
    (:class:`hoplib.models.gravity.sh.SHField`, needed for the 'near15a' keywords)."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    if model.needs_near15a and near15a is None:
        raise ValueError(f"truth model {model.name}: 'near15a' needs the NEAR15A field")
    if model.shape and truth_shape is None:
        raise ValueError(f"truth model {model.name}: shape {model.shape} was not loaded")
    body = truth_shape if model.shape else design_shape
    shape_g = PolyhedralGravity(truth_shape, density_kg_m3) if model.shape else None
    if model.density_scale == "near15a":
        s = float(near15a.gm_km3_s2 / (G_KM3_KG_S2 * density_kg_m3 * 1e9 * body.volume))
    else:
        s = float(model.density_scale)
    if model.com_offset_km == "near15a":
        d = near15a.center_of_mass_km() - np.asarray(body.centroid)
    else:
        d = np.asarray(model.com_offset_km, float)
    return ResolvedTruth(model, s, d, shape_g, design_exact)


def reference_tube(truth: ResolvedTruth, ref, points_per_interval: int) -> tuple:
    """(P (k,3) km, dg (k,3) km/s^2, dJ (k,9) 1/s^2): the exact shape difference at ``points_per_interval``
    samples per interval of the reference (``hoplib.dynamics.tracker.Reference``), in the model's shifted
    frame (r - d); empty arrays when the model keeps the design shape."""
    from hoplib.dynamics.tracker import reference_at

    if truth.shape_gravity is None:
        return _EMPTY_TUBE
    n = ref.n_intervals * int(points_per_interval)
    T = ref.t0_s + (ref.tf_s - ref.t0_s) * np.arange(n + 1) / n
    P = np.ascontiguousarray(reference_at(ref, T)[:, :3] - truth.com_offset_km[None, :])
    g2, J2 = truth.shape_gravity.field(P)
    g1, J1 = truth.design_exact.field(P)
    return P, np.ascontiguousarray(g2 - g1), np.ascontiguousarray((J2 - J1).reshape(-1, 9))


def truth_gravity(truth: ResolvedTruth, design, omega_rad_s: float, tube=None, exact: bool = False):
    """The :class:`TruthGravity` of ``truth`` on the design field ``design`` (an object with njit
    ``kernel``/``kernel_args``): with the tube shape difference (``tube`` from :func:`reference_tube`) or,
    when ``exact``, the exact one.  omega_rad_s: rotation rate, rad/s."""
    d = truth.com_offset_km
    w2 = float(omega_rad_s) ** 2
    common = (float(truth.density_scale), float(d[0]), float(d[1]), float(d[2]), w2)
    if exact and truth.shape_gravity is not None:
        parts = []
        for grav in (truth.shape_gravity, truth.design_exact):
            if len(grav.kernel_args) != 6:
                raise ValueError("the exact shape difference needs "
                                 "hoplib.models.gravity.polyhedron.PolyhedralGravity kernels")
            parts.append((grav.kernel, *grav.kernel_args))
        name = f"{truth.model.name} (exact shape difference)"
        if design.kernel is grid_point and all(p[0] is point_field for p in parts):
            args = (*common, *parts[0][1:], *parts[1][1:], *design.kernel_args)
            return TruthGravity(_truth_exact_grid, args, name)
        return TruthGravity(_truth_exact, (*common, *parts[0], *parts[1], design.kernel, *design.kernel_args),
                            name)
    P, D, DJ = tube if tube is not None else _EMPTY_TUBE
    if truth.shape_gravity is not None and len(P) < 2:
        raise ValueError(
            f"truth model {truth.model.name}: a shape change needs a reference tube or exact=True"
        )
    name = f"{truth.model.name} (tube shape difference)"
    if design.kernel is grid_point:
        return TruthGravity(_truth_tube_grid, (*common, P, D, DJ, *design.kernel_args), name)
    return TruthGravity(_truth_tube, (*common, P, D, DJ, design.kernel, *design.kernel_args), name)


def exact_truth_gravity(truth: ResolvedTruth, omega_rad_s: float) -> TruthGravity:
    """The :class:`TruthGravity` of ``truth`` on exact gravity, as the audit replay flies:
    s g_exact(S_t)(r - d) - w^2 (d_x, d_y, 0), with S_t the truth shape (the design shape when the model
    keeps it): the design field plus the exact shape difference, without the design grid's error.
    omega_rad_s: rad/s."""
    poly = truth.shape_gravity if truth.shape_gravity is not None else truth.design_exact
    if getattr(poly, "kernel", None) is not point_field or len(poly.kernel_args) != 6:
        raise ValueError("exact truth gravity needs hoplib.models.gravity.polyhedron.PolyhedralGravity")
    d = truth.com_offset_km
    common = (float(truth.density_scale), float(d[0]), float(d[1]), float(d[2]), float(omega_rad_s) ** 2)
    name = f"{truth.model.name} (exact gravity)"
    return TruthGravity(_truth_polyhedron, (*common, *poly.kernel_args), name)
