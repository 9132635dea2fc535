"""Model error: fly the selected trajectories on gravity they were not designed on, and compare the
constant-density polyhedron with the measured NEAR15A field.

Truth models (config ``montecarlo.truth_models``, one job each).  The design field g_d is the one the
nominal Monte Carlo uses (the gravity grid of the constant-density design polyhedron).  A truth model with
density scale s, centre-of-mass offset d and, optionally, another shape S_t has

    g_t(r) = s [ g_d(r - d) + dg(r - d) ] - w^2 (d_x, d_y, 0),      dg = g_exact(S_t) - g_exact(S_design)

(both polyhedra at the design density).  The last term is the centrifugal change: a body rotates about its
centre of mass, so moving the mass by d moves the rotation axis with it (w = omega z^, rad/s).  A constant
density polyhedron's field is linear in density, so s scales it exactly.

``density_scale: near15a`` matches the polyhedron's GM to NEAR15A's; ``com_offset_km: near15a`` moves the
centre of mass to where NEAR15A's degree-1 terms put it (they are zero: the origin), from the uniform
polyhedron's centroid.

Closed loop, the shape difference dg is represented along each reference trajectory (the tracked runs stay
within metres to tens of metres of it): dg and its gradient dJ are evaluated exactly at samples p_k of the
reference, and a point r is mapped to its nearest reference segment, dg(r) ~ dg(p) + dJ(p) (r - p) with p the
projection and dg, dJ linear along the segment.  ``exact_check_runs`` runs of the first trajectory are
re-flown on the exact difference to bound this approximation.  Open loop (the node control history replayed
without feedback, :func:`hoplib.dynamics.propagation.propagate`) leaves that tube, so it uses the exact
difference.

Per run: miss and terminal velocity error against the reference's last node, minimum clearance over
the cruise steps on the clearance shape (exact signed distance below the audit threshold).  Per trajectory:
the open-loop terminal miss, its drift from the design-model open-loop replay, and its minimum cruise-node
clearance.  Draws are those of the nominal Monte Carlo (same run index -> same dispersion and noise), so
runs pair across truth models.

Units: km, s, kg internally; the tables report m, mm/s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit, prange

from hoplib.dynamics.tracker import fly_one, register_compiled
from hoplib.models.body import G_KM3_KG_S2, Shape
from hoplib.models.geometry import bounded_kernel
from hoplib.models.gravity.grid.kernels import grid_point
from hoplib.models.gravity.polyhedron import point_field

__all__ = [
    "TruthModel",
    "truth_models_from_config",
    "ModelErrorSettings",
    "TruthGravity",
    "build_truth",
    "reference_tube",
    "fly_trajectory",
    "run_model",
    "summarize_models",
    "gravity_comparison",
    "write_gravity_tables",
    "aggregate_files",
    "ME_UNITS",
    "label_files",
    "truth_model_files",
    "check_data_files",
    "ME_RUN_UNITS",
]

NOMINAL = "nominal"


@dataclass(frozen=True)
class TruthModel:
    """One truth model.  name: job/table key; shape: plate-model file name of another shape, or None;
    density_scale: factor on the design density (-), or "near15a" (GM matched to NEAR15A's);
    com_offset_km: (3,) centre-of-mass offset, km, or "near15a" (to NEAR15A's centre of mass)."""

    name: str
    shape: str | None = None
    density_scale: float | str = 1.0
    com_offset_km: tuple[float, float, float] | str = (0.0, 0.0, 0.0)

    @property
    def needs_near15a(self) -> bool:
        return self.density_scale == "near15a" or self.com_offset_km == "near15a"


_MODEL_KEYS = {"name", "shape", "density_scale", "com_offset_km"}


def _model_from_entry(i: int, e: dict) -> TruthModel:
    if not isinstance(e, dict) or "name" not in e:
        raise ValueError(f"montecarlo.truth_models[{i}]: an entry needs a name, got {e!r}")
    unknown = set(e) - _MODEL_KEYS
    if unknown:
        raise ValueError(f"montecarlo.truth_models[{i}] ({e['name']}): unknown key(s) {sorted(unknown)}")
    name = str(e["name"])
    if not name.replace("_", "").isalnum():
        raise ValueError(f"montecarlo.truth_models[{i}]: name {name!r} must be letters, digits and '_'")
    s = e.get("density_scale", 1.0)
    if s != "near15a" and not (isinstance(s, int | float) and np.isfinite(s) and s > 0):
        raise ValueError(f"truth model {name}: density_scale must be > 0 or 'near15a', got {s!r}")
    d = e.get("com_offset_km", [0.0, 0.0, 0.0])
    if d != "near15a":
        d = np.asarray(d, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ValueError(
                f"truth model {name}: com_offset_km must be [x, y, z] km or 'near15a', "
                f"got {e.get('com_offset_km')!r}"
            )
        d = tuple(float(x) for x in d)
    shape = e.get("shape")
    return TruthModel(name, str(shape) if shape else None, s if s == "near15a" else float(s), d)


def truth_models_from_config(entries) -> list[TruthModel]:
    """The truth models of config ``montecarlo.truth_models`` (a list of {name, shape?, density_scale?,
    com_offset_km?}), validated (unique names; 'nominal', the design model, is reserved and always flown)."""
    models = [_model_from_entry(i, e) for i, e in enumerate(entries or [])]
    names = [m.name for m in models]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"montecarlo.truth_models: duplicate name(s) {dup}")
    if NOMINAL in names:
        raise ValueError(f"montecarlo.truth_models: the name {NOMINAL!r} is reserved for the design model")
    return models


@dataclass(frozen=True)
class ModelErrorSettings:
    """Config ``model_error``: runs per trajectory (the first ``runs`` of the nominal Monte Carlo's draws),
    seeds flown, open_loop_substeps (RK4 steps per node interval of the open-loop replay),
    tube_points_per_interval (reference samples per SCP interval for the closed-loop shape difference),
    exact_check_runs (runs of the first trajectory re-flown on the exact shape difference)."""

    runs: int
    seeds: tuple[int, ...]
    open_loop_substeps: int
    tube_points_per_interval: int
    exact_check_runs: int

    @classmethod
    def from_config(cls, section: dict) -> ModelErrorSettings:
        keys = {"runs", "seeds", "open_loop_substeps", "tube_points_per_interval", "exact_check_runs"}
        s = cls(
            int(section["runs"]),
            tuple(int(x) for x in section["seeds"]),
            int(section["open_loop_substeps"]),
            int(section["tube_points_per_interval"]),
            int(section["exact_check_runs"]),
        )
        for k in keys - {"seeds", "exact_check_runs"}:
            if getattr(s, k) < 1:
                raise ValueError(f"model_error.{k} must be >= 1, got {getattr(s, k)}")
        if s.exact_check_runs < 0:
            raise ValueError(f"model_error.exact_check_runs must be >= 0, got {s.exact_check_runs}")
        return s


NEAR15A_FILES = ("n15acoeff.tab", "n15acoeff.lbl")


def label_files(datafile: str, data_files) -> list[str]:
    """["resources/<label>"] of a data file whose PDS label (.lbl) is declared in ``data_files``, else []."""
    lbl = datafile.rsplit(".", 1)[0] + ".lbl"
    return [f"resources/{lbl}"] if lbl in data_files else []


def truth_model_files(entry: dict | None, data_files) -> dict:
    """Extra input files of a truth-model job (``entry`` from montecarlo.truth_models, None = design model):
    the truth shape and its label when it names one, NEAR15A and its label for the 'near15a' keywords."""
    entry = entry or {}
    out: dict = {}
    if entry.get("shape"):
        out["truth_shape"] = f"resources/{entry['shape']}"
        out["truth_shape_lbl"] = label_files(entry["shape"], data_files)
    if "near15a" in (entry.get("density_scale"), entry.get("com_offset_km")):
        out["near15a"] = f"resources/{NEAR15A_FILES[0]}"
        out["near15a_lbl"] = f"resources/{NEAR15A_FILES[1]}"
    return out


def check_data_files(config: dict) -> None:
    """Raise ValueError naming the key unless every file the model-error study reads (truth shapes, the
    clearance shape, the gravity-table shapes, NEAR15A and its label) is a ``data.files`` entry."""
    files = config["data"]["files"]
    me_cfg = config["model_error"]
    need = [
        (f"montecarlo.truth_models {m['name']}: shape", m["shape"])
        for m in config["montecarlo"].get("truth_models") or []
        if m.get("shape")
    ]
    need += [("model_error.clearance_shape", me_cfg["clearance_shape"])]
    need += [("model_error.gravity_table.shapes", f) for f in me_cfg["gravity_table"]["shapes"]]
    need += [("NEAR15A", f) for f in NEAR15A_FILES]
    for what, f in need:
        if f not in files:
            raise ValueError(f"{what} {f} is not in data.files (add its url and sha256 there)")


# ------------------------------------------------------------------------------------------- njit kernels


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
def _tube_finish(s, dx, dy, w2, P, D, DJ, xs, ys, zs, u, g, J):  # pragma: no cover - compiled
    """The truth field from the design field g, J (filled at the shifted point xs, ys, zs km): plus the
    tube shape difference, times s, minus the centrifugal change; returns U (km^2/s^2)."""
    if P.shape[0] > 1:
        _tube_add(P, D, DJ, xs, ys, zs, g, J)
    for i in range(3):
        g[i] *= s
        for k in range(3):
            J[i, k] *= s
    g[0] -= w2 * dx
    g[1] -= w2 * dy
    return s * u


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


_EMPTY_TUBE = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 9)))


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


# -------------------------------------------------------------------------------------------- flying


@dataclass(frozen=True)
class FlightContext:
    """Everything a trajectory's flights share: design gravity (grid), clearance surface index, rotation
    rate (rad/s), maximum thrust (kN), exhaust velocity (km/s), Monte Carlo settings, glide radius (km)."""

    design: object
    surface: object
    omega_rad_s: float
    thrust_max_kN: float
    v_ex_kms: float
    tracker: object
    glide_radius_km: float


def _open_loop(tr, gravity, ctx: FlightContext, substeps: int) -> np.ndarray:
    from hoplib.dynamics.propagation import Propagation, propagate

    R, _, _ = propagate(
        tr.r[0],
        tr.v[0],
        float(tr.m[0]),
        tr.t,
        tr.u,
        gravity,
        Propagation(ctx.omega_rad_s, ctx.v_ex_kms, substeps=substeps),
    )
    return R


def fly_trajectory(
    tr,
    truth: ResolvedTruth,
    ctx: FlightContext,
    st: ModelErrorSettings,
    check_runs: int = 0,
    runs_out: list | None = None,
) -> dict:
    """Closed-loop runs (the first ``st.runs`` draws of the nominal Monte Carlo) and the open-loop replay of
    trajectory ``tr`` (``hoplib.studies.Trajectory``) on ``truth``.  Returns one row of :data:`ME_UNITS`
    (m, mm/s); appends one dict per run (:data:`ME_RUN_UNITS`) to ``runs_out``."""
    from hoplib.dynamics.tracker import (
        TrackingProblem,
        draw_dispersions,
        reference_from_solution,
        simulate,
        summarize,
    )

    t0 = time.perf_counter()
    ref = reference_from_solution(tr)
    n = ref.n_intervals * ctx.tracker.substeps
    dr0, xi = draw_dispersions(tr.mission_id, tr.seed, st.runs, n, ctx.tracker)
    tube = reference_tube(truth, ref, st.tube_points_per_interval)
    g_cl = truth_gravity(truth, ctx.design, ctx.omega_rad_s, tube)
    problem = TrackingProblem(ctx.omega_rad_s, ctx.thrust_max_kN, ctx.tracker, ctx.glide_radius_km)
    out = simulate(ref, g_cl, problem, dr0, xi, ctx.surface)
    row = {
        "model": truth.model.name,
        "mission": tr.mission_id,
        "seed": tr.seed,
        "tf_s": ref.tf_s,
        "density_scale": truth.density_scale,
        "com_offset_m": float(np.linalg.norm(truth.com_offset_km) * 1e3),
    }
    row.update(summarize(out))
    row["min_clearance_is_lower_bound"] = bool(row["min_clearance_m"] >= ctx.tracker.audit_threshold_km * 1e3)
    g_open = truth_gravity(truth, ctx.design, ctx.omega_rad_s, exact=True) if truth.shape_gravity else g_cl
    R_t = _open_loop(tr, g_open, ctx, st.open_loop_substeps)
    R_d = _open_loop(tr, ctx.design, ctx, st.open_loop_substeps)
    cruise = np.asarray(tr.cruise, bool)
    clr = ctx.surface.signed_clearance(R_t[cruise]) if cruise.any() else np.array([np.nan])
    row.update(
        {
            "open_miss_m": float(np.linalg.norm(R_t[-1] - tr.r[-1]) * 1e3),
            "open_drift_m": float(np.linalg.norm(R_t[-1] - R_d[-1]) * 1e3),
            "open_min_clearance_m": float(np.min(clr) * 1e3),
        }
    )
    k = min(int(check_runs), st.runs)
    if k > 0 and truth.shape_gravity is not None:
        g_ex = truth_gravity(truth, ctx.design, ctx.omega_rad_s, exact=True)
        ex = simulate(ref, g_ex, problem, dr0[:k], xi[:k], ctx.surface)
        row["exact_check_runs"] = k
        row["exact_check_dmiss_max_m"] = float(np.max(np.abs(ex["miss_m"] - out["miss_m"][:k])))
    if runs_out is not None:
        for i in range(st.runs):
            runs_out.append(
                {
                    "model": truth.model.name,
                    "mission": tr.mission_id,
                    "seed": tr.seed,
                    "run": i,
                    "miss_m": float(out["miss_m"][i]),
                    "vterm_mms": float(out["vterm_mms"][i]),
                    "min_clearance_m": float(out["min_clearance_m"][i]),
                    "sat_frac": float(out["sat_frac"][i]),
                }
            )
    row["wall_s"] = time.perf_counter() - t0
    return row


ME_UNITS = {
    "model": "",
    "mission": "",
    "seed": "",
    "tf_s": "s",
    "density_scale": "1",
    "com_offset_m": "m",
    "runs": "1",
    "miss_mean_m": "m",
    "miss_p997_m": "m",
    "miss_max_m": "m",
    "vterm_mean_mms": "mm/s",
    "vterm_p997_mms": "mm/s",
    "vterm_max_mms": "mm/s",
    "min_clearance_m": "m (clearance shape, cruise, every integration step, every run)",
    "min_clearance_is_lower_bound": "",
    "sat_frac_mean": "1",
    "open_miss_m": "m (open loop, to the target)",
    "open_drift_m": "m (open loop, from the design-model replay)",
    "open_min_clearance_m": "m (open loop, clearance shape, cruise nodes)",
    "exact_check_runs": "1",
    "exact_check_dmiss_max_m": "m",
    "wall_s": "s",
}
ME_RUN_UNITS = {
    "model": "",
    "mission": "",
    "seed": "",
    "run": "1",
    "miss_m": "m",
    "vterm_mms": "mm/s",
    "min_clearance_m": "m",
    "sat_frac": "1",
}


@dataclass(frozen=True)
class ModelInputs:
    """Files of one truth-model job: selected trajectory tables, design shape, gravity grid, clearance shape,
    truth shape (or None), NEAR15A table (or None; its label beside it)."""

    selected: tuple
    shape: str
    grid: str
    clearance_shape: str
    truth_shape: str | None = None
    near15a: str | None = None


def run_model(model_entry: dict | None, inputs: ModelInputs, config: dict, out_table, out_runs, log=None):
    """Workflow step: fly every selected trajectory of the configured seeds on one truth model
    (``model_entry`` from ``montecarlo.truth_models``, None = the design model) and write the per-trajectory
    table ``out_table`` (:data:`ME_UNITS`) and the per-run table ``out_runs``.  ``config``: the slices
    body, spacecraft, montecarlo, scp, model_error."""
    import pandas as pd

    from hoplib.dynamics.tracker import TrackerSettings
    from hoplib.io import write_parquet
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import surface_index
    from hoplib.models.gravity.sh import read_near15a
    from hoplib.studies import load_inputs, read_trajectory

    model = truth_models_from_config([model_entry])[0] if model_entry else TruthModel(NOMINAL)
    body, sc, mc = config["body"], config["spacecraft"], config["montecarlo"]
    st = ModelErrorSettings.from_config(config["model_error"])
    tracker = TrackerSettings.from_config(
        {k: v for k, v in mc.items() if k in TrackerSettings.__dataclass_fields__}
    )
    shape, grav, exact = load_inputs(inputs.shape, inputs.grid, body["density_kg_m3"], "grid")
    truth_shape = load_shape(inputs.truth_shape) if model.shape else None
    near = read_near15a(inputs.near15a) if (model.needs_near15a and inputs.near15a) else None
    truth = build_truth(model, shape, exact, float(body["density_kg_m3"]), truth_shape, near)
    ctx = FlightContext(
        grav,
        surface_index(load_shape(inputs.clearance_shape)),
        float(body["omega_rad_s"]),
        float(sc["thrust_max_kN"]),
        float(sc["isp_s"]) * float(sc["g0_m_s2"]) * 1e-3,
        tracker,
        float(config["scp"]["glide_radius_km"]),
    )
    trs = [t for t in (read_trajectory(f) for f in inputs.selected) if t.seed in set(st.seeds)]
    if not trs:
        raise ValueError(
            f"model_error.seeds {list(st.seeds)}: none of the selected trajectories has such a seed"
        )
    rows, runs = [], []
    for i, tr in enumerate(trs):
        row = fly_trajectory(tr, truth, ctx, st, st.exact_check_runs if i == 0 else 0, runs)
        if log is not None:
            log.info(
                "%s %s seed %d: miss p99.7 %.3f m, max %.3f m, min clearance %.1f m, open-loop drift %.1f m,"
                " %.1f s",
                model.name,
                row["mission"],
                row["seed"],
                row["miss_p997_m"],
                row["miss_max_m"],
                row["min_clearance_m"],
                row["open_drift_m"],
                row["wall_s"],
            )
        rows.append(row)
    df = pd.DataFrame(rows)
    for c in ME_UNITS:
        if c not in df.columns:
            df[c] = np.nan
    meta = {
        "model": model.name,
        "model_entry": model_entry or {},
        "density_scale": truth.density_scale,
        "com_offset_km": truth.com_offset_km.tolist(),
        "settings": dict(config["model_error"]),
    }
    write_parquet(df[list(ME_UNITS)], out_table, meta, ME_UNITS)
    write_parquet(pd.DataFrame(runs, columns=list(ME_RUN_UNITS)), out_runs, meta, ME_RUN_UNITS)
    return df


# --------------------------------------------------------------------------------------------- summary


def summarize_models(per_traj, runs, nominal_mc: dict | None = None):
    """One row per truth model (design model first): runs, 99.7th-percentile and worst miss (m), worst
    paired miss change against the design model (m), terminal velocity error 99.7th pct and worst (mm/s),
    minimum clearance over all runs and trajectories (m), open-loop drift median and worst (m), open-loop
    minimum clearance (m); with the nominal Monte Carlo's campaign figures (``nominal_mc``, the summary of
    results/montecarlo.parquet) as a last row."""
    import pandas as pd

    key = ["mission", "seed", "run"]
    base = runs[runs["model"] == NOMINAL].set_index(key)["miss_m"]
    order = [NOMINAL] + [m for m in dict.fromkeys(per_traj["model"]) if m != NOMINAL]
    rows = []
    for name in order:
        r = runs[runs["model"] == name]
        p = per_traj[per_traj["model"] == name]
        if r.empty:
            continue
        paired = r.set_index(key)["miss_m"].sub(base).abs().dropna()
        rows.append(
            {
                "model": name,
                "density_scale": float(p["density_scale"].iloc[0]),
                "com_offset_m": float(p["com_offset_m"].iloc[0]),
                "trajectories": int(len(p)),
                "runs": int(len(r)),
                "miss_p997_m": float(np.percentile(r["miss_m"], 99.7)),
                "miss_max_m": float(r["miss_m"].max()),
                "dmiss_vs_nominal_max_m": float(paired.max()) if len(paired) else float("nan"),
                "vterm_p997_mms": float(np.percentile(r["vterm_mms"], 99.7)),
                "vterm_max_mms": float(r["vterm_mms"].max()),
                "min_clearance_m": float(r["min_clearance_m"].min()),
                # above the audit threshold the audit returns a certified lower bound, not the exact distance
                "min_clearance_is_lower_bound": bool(
                    p.loc[p["min_clearance_m"].idxmin(), "min_clearance_is_lower_bound"]
                ),
                "open_drift_median_m": float(p["open_drift_m"].median()),
                "open_drift_max_m": float(p["open_drift_m"].max()),
                "open_miss_max_m": float(p["open_miss_m"].max()),
                "open_min_clearance_m": float(p["open_min_clearance_m"].min()),
                "exact_check_dmiss_max_m": float(np.nanmax(p["exact_check_dmiss_max_m"]))
                if p["exact_check_dmiss_max_m"].notna().any()
                else float("nan"),
            }
        )
    if nominal_mc:
        rows.append(
            {
                "model": "nominal Monte Carlo (design shape, all seeds and runs)",
                "density_scale": 1.0,
                "com_offset_m": 0.0,
                "runs": nominal_mc.get("runs_total", float("nan")),
                "miss_p997_m": nominal_mc.get("miss_p997_m", float("nan")),
                "miss_max_m": nominal_mc.get("miss_max_m", float("nan")),
                "vterm_p997_mms": nominal_mc.get("terminal_velocity_p997_mm_s", float("nan")),
                "vterm_max_mms": nominal_mc.get("terminal_velocity_max_mm_s", float("nan")),
                "min_clearance_m": min(
                    nominal_mc.get("audit_min_clearance_m") or np.inf,
                    nominal_mc.get("m06_min_clearance_m") or np.inf,
                ),
            }
        )
    return pd.DataFrame(rows)


def aggregate_files(table_files, run_files, montecarlo_file, out, out_runs, tables_dir) -> object:
    """Workflow step: results/model_error.parquet (one row per (model, mission, seed)), the per-run table
    ``out_runs`` and the tables model_error.{csv,md} and model_error_summary.{csv,md} (beside the nominal
    Monte Carlo's campaign figures read from ``montecarlo_file``)."""
    from hoplib.io import read_parquet, write_parquet
    from hoplib.studies import concat_tables, write_table

    per, md = concat_tables(table_files)
    runs, _ = concat_tables(run_files)
    nominal_mc = read_parquet(montecarlo_file)[1].get("summary", {}) if montecarlo_file else {}
    summ = summarize_models(per, runs, nominal_mc)
    write_parquet(
        per, out, {"summary": summ.to_dict(orient="records"), "settings": md.get("settings", {})}, ME_UNITS
    )
    write_parquet(runs, out_runs, {}, ME_RUN_UNITS)
    td = Path(tables_dir)
    cols = [
        "model",
        "mission",
        "seed",
        "runs",
        "miss_p997_m",
        "miss_max_m",
        "vterm_p997_mms",
        "min_clearance_m",
        "open_miss_m",
        "open_drift_m",
        "open_min_clearance_m",
        "exact_check_dmiss_max_m",
    ]
    write_table(per[cols], td / "model_error", title="Model error: per truth model and selected trajectory")
    write_table(
        summ,
        td / "model_error_summary",
        title="Model error: closed-loop (PD tracker) and open-loop flights on truth models beside the "
        "design model and the nominal Monte Carlo (m, mm/s)",
    )
    return summ


# --------------------------------------------------------------------------------- gravity vs NEAR15A


def gravity_comparison(
    shapes: dict, near15a, density_kg_m3: float, degree: int, radius_factors, n_points: int
) -> tuple:
    """Constant-density polyhedra (``shapes``: label -> Shape, km) against NEAR15A (SHField).

    Returns (coefficients DataFrame: n, m and per polyhedron Cbar, Sbar beside NEAR15A's with its formal
    sigmas and the differences in sigmas, degree <= ``degree``; accelerations DataFrame: per polyhedron and
    radius (``radius_factors`` x the Brillouin radius of all shapes, km) the RMS and max over ``n_points``
    sphere points of |g_poly - g_NEAR15A| (km/s^2, and relative to the RMS |g|), with the polyhedron at
    ``density_kg_m3`` and with its GM scaled to NEAR15A's; info dict: Brillouin radius km, GMs, centroids)."""
    import pandas as pd

    from hoplib.models.gravity.sh import brillouin_radius_km, polyhedron_coefficients

    R = near15a.ref_radius_km
    rb = max(brillouin_radius_km(s) for s in shapes.values())
    near = near15a.with_min_radius(rb)
    coefs = {k: polyhedron_coefficients(s, degree, R, density_kg_m3) for k, s in shapes.items()}
    rows = []
    for n in range(degree + 1):
        for m in range(n + 1):
            row = {
                "n": n,
                "m": m,
                "C_near15a": near.C[n, m],
                "C_sigma": near.C_sigma[n, m],
                "S_near15a": near.S[n, m],
                "S_sigma": near.S_sigma[n, m],
            }
            for k, f in coefs.items():
                row[f"C_{k}"] = f.C[n, m]
                row[f"S_{k}"] = f.S[n, m]
                for q, sig in (("C", near.C_sigma[n, m]), ("S", near.S_sigma[n, m])):
                    diff = getattr(f, q)[n, m] - getattr(near, q)[n, m]
                    row[f"d{q}_{k}_sigmas"] = diff / sig if sig > 0 else float("nan")
            rows.append(row)
    acc = _acceleration_rows(shapes, near, density_kg_m3, rb, radius_factors, n_points)
    info = {
        "brillouin_radius_km": rb,
        "ref_radius_km": R,
        "gm_near15a_km3_s2": near.gm_km3_s2,
        "gm_sigma_near15a_km3_s2": near.gm_sigma_km3_s2,
        "polyhedra": {
            k: {
                "gm_km3_s2": coefs[k].gm_km3_s2,
                "volume_km3": float(s.volume),
                "plates": int(len(s.faces)),
                "brillouin_radius_km": brillouin_radius_km(s),
                "centroid_km": [float(x) for x in s.centroid],
                "density_for_near15a_gm_kg_m3": near.gm_km3_s2 / (G_KM3_KG_S2 * 1e9 * s.volume),
            }
            for k, s in shapes.items()
        },
    }
    return pd.DataFrame(rows), pd.DataFrame(acc), info


def _dg_row(k: str, label: str, fac: float, rb: float, g, g_ref, grms: float) -> dict:
    d = np.linalg.norm(g - g_ref, axis=1)
    rms = float(np.sqrt(np.mean(d * d)))
    return {
        "polyhedron": k,
        "scaling": label,
        "radius_km": float(fac) * rb,
        "radius_over_brillouin": float(fac),
        "rms_dg_kms2": rms,
        "max_dg_kms2": float(d.max()),
        "rms_dg_rel": rms / grms,
        "max_dg_rel": float(d.max()) / grms,
        "rms_g_kms2": grms,
    }


def _acceleration_rows(shapes: dict, near, density_kg_m3: float, rb: float, radius_factors, n_points: int):
    """Rows of |g_poly - g_NEAR15A| per shape and radius (km/s^2), at the design density and GM-matched, and
    for the coarsest shape the truncation error of its own degree-L expansion (L = NEAR15A's degree) against
    its exact gravity: how much of the difference near the Brillouin sphere is truncation alone."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.models.gravity.sh import polyhedron_coefficients, sphere_points

    coarse = min(shapes, key=lambda k: len(shapes[k].faces))
    own = polyhedron_coefficients(shapes[coarse], near.degree, near.ref_radius_km, density_kg_m3)
    own = own.with_min_radius(rb)
    rows = []
    for fac in radius_factors:
        P = sphere_points(int(n_points), float(fac) * rb)
        gn = near.acceleration(P)
        grms = float(np.sqrt(np.mean(np.sum(gn * gn, axis=1))))
        for k, s in shapes.items():
            gp = PolyhedralGravity(s, density_kg_m3).acceleration(P)
            mu = G_KM3_KG_S2 * density_kg_m3 * 1e9 * s.volume
            rows.append(_dg_row(k, "density", fac, rb, gp, gn, grms))
            rows.append(_dg_row(k, "gm_matched", fac, rb, gp * near.gm_km3_s2 / mu, gn, grms))
            if k == coarse:
                rows.append(
                    _dg_row(k, f"own_degree{near.degree}_vs_exact", fac, rb, own.acceleration(P), gp, grms)
                )
    return rows


def write_gravity_tables(coef, acc, info: dict, out_coef, out_acc, tables_dir) -> None:
    """Workflow step: the Parquet tables ``out_coef``, ``out_acc`` and gravity_vs_near15a.{md,csv}
    (coefficients) with gravity_vs_near15a_accel.{md,csv} (acceleration differences), from
    :func:`gravity_comparison`."""
    from hoplib.io import write_parquet
    from hoplib.studies import write_table

    cu = {c: "1" for c in coef.columns}
    cu.update({"n": "1", "m": "1"})
    write_parquet(coef, out_coef, info, cu)
    au = {
        c: (
            "km/s^2"
            if c.endswith("kms2")
            else "km"
            if c == "radius_km"
            else "1"
            if c not in ("polyhedron", "scaling")
            else ""
        )
        for c in acc.columns
    }
    write_parquet(acc, out_acc, info, au)
    td = Path(tables_dir)
    write_table(
        acc,
        td / "gravity_vs_near15a_accel",
        title="Acceleration of the constant-density polyhedra minus NEAR15A (degree 15) on spheres",
    )
    write_table(coef, td / "gravity_vs_near15a", title="coefficients")
    rb = info["brillouin_radius_km"]
    lines = [
        "# Constant-density polyhedron against the measured NEAR15A field",
        "",
        f"Brillouin sphere (smallest origin-centred sphere enclosing the shapes): r = {rb:.3f} km; NEAR15A "
        f"(reference radius {info['ref_radius_km']:g} km) is evaluated only outside it (the expansion "
        "diverges inside).  Coefficients are fully normalized, reference radius and origin of NEAR15A, "
        "each polyhedron normalized with its own mass (Cbar_00 = 1); dX_sigmas = (polyhedron - NEAR15A) "
        "/ formal sigma.",
        "",
        f"NEAR15A GM = {info['gm_near15a_km3_s2']:.11e} +/- {info['gm_sigma_near15a_km3_s2']:.3e} km^3/s^2.",
        "",
        "| polyhedron | plates | volume km^3 | GM km^3/s^2 | GM / GM_NEAR15A | density matching NEAR15A "
        "GM kg/m^3 | centroid (centre of mass) km | Brillouin radius km |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, p in info["polyhedra"].items():
        c = ", ".join(f"{x:+.4f}" for x in p["centroid_km"])
        lines.append(
            f"| {k} | {p['plates']} | {p['volume_km3']:.2f} | {p['gm_km3_s2']:.6e} | "
            f"{p['gm_km3_s2'] / info['gm_near15a_km3_s2']:.5f} | {p['density_for_near15a_gm_kg_m3']:.1f} | "
            f"({c}) | {p['brillouin_radius_km']:.3f} |"
        )
    lines += [
        "",
        "NEAR15A's degree-1 terms are zero (the frame origin is the centre of mass); the polyhedra's "
        "centroids above are the centre-of-mass offsets a constant density implies.",
        "",
        "## Coefficients, degree <= " + str(int(coef["n"].max())),
        "",
    ]
    body = (td / "gravity_vs_near15a.md").read_text().split("\n", 2)[2]
    acc_md = (td / "gravity_vs_near15a_accel.md").read_text().split("\n", 2)[2]
    lines += [
        body.rstrip(),
        "",
        "## Acceleration differences |g_polyhedron - g_NEAR15A| on spheres outside the Brillouin sphere",
        "",
        "RMS and max over the sphere points; rel = divided by the RMS |g| of "
        "NEAR15A on that sphere; scaling 'density' = polyhedron at the design density, 'gm_matched' = "
        "its GM scaled to NEAR15A's (the shape-only difference), 'own_degreeL_vs_exact' = the polyhedron's "
        "own expansion cut at NEAR15A's degree against its exact gravity (the part that is truncation).",
        "",
        acc_md.rstrip(),
        "",
    ]
    tmp = td / ".gravity_vs_near15a.md.tmp"
    tmp.write_text("\n".join(lines))
    tmp.replace(td / "gravity_vs_near15a.md")
