"""The closed-loop tracker that flies a nominal hop (paper Sec. IV-D), shared by the Monte Carlo, the
model-error study and the benchmarks.

Each run flies the nominal SCP trajectory with a proportional-derivative tracker

    u_fb    = K_p (r_ref - r) + K_v (v_ref - v)
    u_total = (u_nom + u_fb) (1 + xi),   xi ~ N(0, sigma_a^2), resampled every integration step,

saturated at T_max / m_nom(t), from an initial position dispersed by N(0, sigma_r0^2) per axis.
State propagation is classic RK4 at dt = Delta t / substeps in the rotating frame

    r' = v,  v' = -2 w x v - w x (w x r) + g(r) + u_total,   w = omega z^.

Reference between SCP nodes, consistent with the SCP transcription (``hoplib.scp``: first-order
hold on u, velocity row = trapezoid of a linear-in-time acceleration, position row = its exact double
integral): u_nom linear between nodes, log-mass linear, r_ref the cubic Hermite through
(r_k, v_k, r_k+1, v_k+1) and v_ref its derivative.  A linear-in-time acceleration makes the
trajectory over an interval a cubic, and a cubic is fixed by its end positions and velocities, so
the Hermite is exactly the motion the transcription describes between nodes.

Clearance audit: after every integration step in cruise (reference farther than the glide radius
from both sites, paper Sec. II-B) the signed clearance is evaluated with a cheap certified lower
bound and the exact point-triangle distance only for candidates under ``audit_threshold_km``.

Randomness: run i of (mission, seed) draws from ``numpy.random.Generator(PCG64(SeedSequence(
seed, spawn_key=(mission_number, i))))``: the same run sees the same dispersion and noise whatever
the number of runs or the gravity model, so grid and exact-gravity subsets are paired run by run.

Units: km, s, kg; accelerations km/s^2; thrust kN (kg km/s^2).  Reported statistics in m and mm/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from hoplib.config import settings_from_config
from hoplib.models.geometry import bounded_kernel, cruise_mask
from hoplib.models.gravity.grid.kernels import grid_point
from hoplib.models.gravity.polyhedron import point_field

__all__ = ["NOT_TRACKER_KEYS", "TrackerSettings", "TrackingProblem", "Reference", "reference_from_solution",
           "reference_at", "fly_one", "tracker_kernel", "COMPILED", "register_compiled", "mission_number",
           "draw_dispersions", "step_cruise_mask", "simulate", "summarize"]


#: keys of the ``montecarlo`` section that configure other studies, not the tracker (model error)
NOT_TRACKER_KEYS = ("truth_models",)


@dataclass(frozen=True)
class TrackerSettings:
    """Closed-loop Monte Carlo settings (config ``montecarlo``; defaults live in the config schema only:
    build with :meth:`from_config`, e.g. ``from_config({**schema_defaults("montecarlo"), "runs": 4})``).

    kp_s2: position gain, 1/s^2.  kv_s: velocity gain, 1/s.  sigma_r0_km: initial position
    dispersion, km (1 sigma per axis).  sigma_actuation: 1-sigma multiplicative actuation noise (-).
    substeps: integration steps per SCP interval.  runs: runs per trajectory.
    exact_gravity_runs: runs re-flown on the exact polyhedral gravity.  audit_threshold_km: the exact
    clearance is computed for candidates under this bound, km.
    """

    runs: int
    kp_s2: float
    kv_s: float
    sigma_r0_km: float
    sigma_actuation: float
    substeps: int
    exact_gravity_runs: int
    audit_threshold_km: float

    @classmethod
    def from_config(cls, section: dict) -> TrackerSettings:
        """Settings from the validated ``montecarlo`` section (every key present), range-checked.
        ``truth_models`` belongs to the model-error study (:mod:`hoplib.studies.model_error`) and is
        not a tracker setting."""
        own = {k: v for k, v in section.items() if k not in NOT_TRACKER_KEYS}
        s = settings_from_config(cls, own, "montecarlo")
        s.validate()
        return s

    def validate(self) -> None:
        if self.runs < 1:
            raise ValueError(f"montecarlo.runs must be >= 1, got {self.runs}")
        if self.substeps < 1:
            raise ValueError(f"montecarlo.substeps must be >= 1, got {self.substeps}")
        for k in ("kp_s2", "kv_s", "sigma_r0_km", "sigma_actuation", "audit_threshold_km"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"montecarlo.{k} must be finite and >= 0, got {v}")
        if self.exact_gravity_runs < 0:
            raise ValueError(f"montecarlo.exact_gravity_runs must be >= 0, got {self.exact_gravity_runs}")


@dataclass(frozen=True)
class Reference:
    """Nominal trajectory on a uniform node grid.

    t0_s, h_s: first node time and node spacing, s.  r (N+1,3) km, v (N+1,3) km/s,
    u (N+1,3) km/s^2 (thrust acceleration), z (N+1,) log of mass in kg.
    """

    t0_s: float
    h_s: float
    r: np.ndarray
    v: np.ndarray
    u: np.ndarray
    z: np.ndarray

    @property
    def n_intervals(self) -> int:
        return len(self.r) - 1

    @property
    def tf_s(self) -> float:
        return self.t0_s + self.h_s * self.n_intervals


def reference_from_solution(sol) -> Reference:
    """Reference of a solution with fields t (N+1,) s, r (N+1,3) km, v (N+1,3) km/s,
    u (N+1,3) km/s^2, m (N+1,) kg (e.g. ``hoplib.scp.HopSolution``).  Nodes must be uniform."""
    t = np.asarray(sol.t, np.float64)
    r = np.ascontiguousarray(sol.r, np.float64)
    v = np.ascontiguousarray(sol.v, np.float64)
    u = np.ascontiguousarray(sol.u, np.float64)
    m = np.asarray(sol.m, np.float64)
    n = len(t)
    if n < 2:
        raise ValueError("reference needs at least two nodes")
    for name, a in (("r", r), ("v", v), ("u", u)):
        if a.shape != (n, 3):
            raise ValueError(f"reference {name} must have shape ({n}, 3), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"reference {name} contains NaN or infinite values")
    if m.shape != (n,) or not np.all(m > 0):
        raise ValueError("reference mass m must be (N+1,) and positive (kg)")
    dt = np.diff(t)
    h = float(t[-1] - t[0]) / (n - 1)
    if not h > 0 or np.max(np.abs(dt - h)) > 1e-9 * max(1.0, abs(h)):
        raise ValueError("reference node times must be uniformly spaced and increasing")
    return Reference(float(t[0]), h, r, v, u, np.log(m))


@njit(cache=True, inline="always")
def _ref_eval(t0, h, R, V, U, Z, t, out):
    """Reference at time t (s): out[0:3] r km, out[3:6] v km/s, out[6:9] u km/s^2, out[9] m kg."""
    n = R.shape[0] - 1
    x = (t - t0) / h
    k = int(math.floor(x))
    if k < 0:
        k = 0
    elif k > n - 1:
        k = n - 1
    s = x - k
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = s3 - 2.0 * s2 + s
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = s3 - s2
    d00 = 6.0 * s2 - 6.0 * s
    d10 = 3.0 * s2 - 4.0 * s + 1.0
    d01 = -6.0 * s2 + 6.0 * s
    d11 = 3.0 * s2 - 2.0 * s
    for i in range(3):
        r0 = R[k, i]
        r1 = R[k + 1, i]
        v0 = V[k, i]
        v1 = V[k + 1, i]
        out[i] = h00 * r0 + h10 * h * v0 + h01 * r1 + h11 * h * v1
        out[3 + i] = (d00 * r0 + d01 * r1) / h + d10 * v0 + d11 * v1
        out[6 + i] = (1.0 - s) * U[k, i] + s * U[k + 1, i]
    out[9] = math.exp((1.0 - s) * Z[k] + s * Z[k + 1])


@njit(cache=True)
def _ref_batch(t0, h, R, V, U, Z, T, out):
    tmp = np.empty(10)
    for j in range(T.shape[0]):
        _ref_eval(t0, h, R, V, U, Z, T[j], tmp)
        out[j, :] = tmp


def reference_at(ref: Reference, times) -> np.ndarray:
    """(n, 10) reference at times (n,) s: columns r (km), v (km/s), u (km/s^2), m (kg)."""
    T = np.atleast_1d(np.asarray(times, np.float64))
    out = np.empty((len(T), 10))
    _ref_batch(ref.t0_s, ref.h_s, ref.r, ref.v, ref.u, ref.z, T, out)
    return out


@njit(inline="always")  # takes a kernel argument: not cached (see tracker_kernel)
def _accel(gk, gargs, omega, kp, kv, tmax, xi, ref, x, g, J, a):
    """Closed-loop acceleration (km/s^2) at state x (r km, v km/s) given the reference row ref."""
    c0 = kp * (ref[0] - x[0]) + kv * (ref[3] - x[3]) + ref[6]
    c1 = kp * (ref[1] - x[1]) + kv * (ref[4] - x[4]) + ref[7]
    c2 = kp * (ref[2] - x[2]) + kv * (ref[5] - x[5]) + ref[8]
    f = 1.0 + xi
    c0 *= f
    c1 *= f
    c2 *= f
    cn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    umax = tmax / ref[9]
    if cn > umax:
        sc = umax / cn
        c0 *= sc
        c1 *= sc
        c2 *= sc
    gk(*gargs, x[0], x[1], x[2], g, J)
    w2 = omega * omega
    a[0] = x[3]
    a[1] = x[4]
    a[2] = x[5]
    a[3] = 2.0 * omega * x[4] + w2 * x[0] + g[0] + c0
    a[4] = -2.0 * omega * x[3] + w2 * x[1] + g[1] + c1
    a[5] = g[2] + c2


@njit(inline="always")  # inlined: see tracker_kernel
def fly_one(gk, gargs, sk, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
            r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac, i):  # pragma: no cover - compiled
    """Fly run i (RK4 at h/substeps s, PD tracker on the reference) and write its outputs."""
    n = R.shape[0] - 1
    nsteps = n * substeps
    dt = h / substeps
    x = np.empty(6)
    xs = np.empty(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    g = np.empty(3)
    J = np.empty((3, 3))
    rf = np.empty(10)
    x[0] = r0[i, 0]
    x[1] = r0[i, 1]
    x[2] = r0[i, 2]
    x[3] = V[0, 0]
    x[4] = V[0, 1]
    x[5] = V[0, 2]
    mc = np.inf
    nsat = 0
    for j in range(nsteps):
        t = t0 + j * dt
        e = xi[i, j]
        _ref_eval(t0, h, R, V, U, Z, t, rf)
        # saturation flag (stage 1 command)
        c0 = (kp * (rf[0] - x[0]) + kv * (rf[3] - x[3]) + rf[6]) * (1.0 + e)
        c1 = (kp * (rf[1] - x[1]) + kv * (rf[4] - x[4]) + rf[7]) * (1.0 + e)
        c2 = (kp * (rf[2] - x[2]) + kv * (rf[5] - x[5]) + rf[8]) * (1.0 + e)
        if math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) > tmax / rf[9]:
            nsat += 1
        _accel(gk, gargs, omega, kp, kv, tmax, e, rf, x, g, J, k1)
        _ref_eval(t0, h, R, V, U, Z, t + 0.5 * dt, rf)
        for q in range(6):
            xs[q] = x[q] + 0.5 * dt * k1[q]
        _accel(gk, gargs, omega, kp, kv, tmax, e, rf, xs, g, J, k2)
        for q in range(6):
            xs[q] = x[q] + 0.5 * dt * k2[q]
        _accel(gk, gargs, omega, kp, kv, tmax, e, rf, xs, g, J, k3)
        _ref_eval(t0, h, R, V, U, Z, t + dt, rf)
        for q in range(6):
            xs[q] = x[q] + dt * k3[q]
        _accel(gk, gargs, omega, kp, kv, tmax, e, rf, xs, g, J, k4)
        for q in range(6):
            x[q] += dt / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
        if audit and cruise[j]:
            c = sk(*sargs, x[0], x[1], x[2], cutoff)
            if c < mc:
                mc = c
    for q in range(3):
        r_end[i, q] = x[q]
        v_end[i, q] = x[3 + q]
    min_clr[i] = mc
    sat_frac[i] = nsat / nsteps


# Generic: takes the gravity and surface kernels as arguments, so it is not cached (a dispatcher in a
# signature changes its cache key in every process, numba issue 6264; concurrent writes of such
# entries also raced, KeyError in caching.save).  The kernels the pipeline flies have the cached
# specializations below (kernels fixed as globals, only plain arrays and numbers in the signature),
# registered in COMPILED and picked by :func:`simulate`; they inline fly_one (a kernel passed to a
# called, not inlined, function makes the caller uncacheable: "dynamic globals").
@njit(parallel=True)
def tracker_kernel(gk, gargs, sk, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
                   r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac):  # pragma: no cover - compiled
    """Fly every run (prange).  r0 (runs,3) km initial positions, xi (runs, steps) noise,
    cruise (steps,) bool mask of audited step ends.  Outputs per run: final r km, final v km/s,
    min cruise clearance km (inf if not audited), fraction of saturated steps."""
    for i in prange(r0.shape[0]):
        fly_one(gk, gargs, sk, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
                r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac, i)


@njit(parallel=True, cache=True)
def tracker_grid_surface(gargs, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
                         r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac):  # pragma: no cover
    """:func:`tracker_kernel` on the gravity grid, audited on a SurfaceIndex (cached)."""
    for i in prange(r0.shape[0]):
        fly_one(grid_point, gargs, bounded_kernel, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax,
                substeps, r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac, i)


@njit(parallel=True, cache=True)
def tracker_polyhedron_surface(gargs, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax, substeps,
                               r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac):  # pragma: no cover
    """:func:`tracker_kernel` on the exact polyhedron, audited on a SurfaceIndex (cached)."""
    for i in prange(r0.shape[0]):
        fly_one(point_field, gargs, bounded_kernel, sargs, audit, t0, h, R, V, U, Z, omega, kp, kv, tmax,
                substeps, r0, xi, cruise, cutoff, r_end, v_end, min_clr, sat_frac, i)


#: (gravity kernel, surface kernel) -> cached specialization of tracker_kernel without the two kernels
COMPILED: dict = {(grid_point, bounded_kernel): tracker_grid_surface,
                   (point_field, bounded_kernel): tracker_polyhedron_surface}


def register_compiled(gravity_kernel, surface_kernel, compiled) -> None:
    """Register a cached specialization ``compiled(gargs, sargs, audit, ...)`` of the Monte Carlo
    kernel for a (gravity kernel, surface kernel) pair (as :mod:`hoplib.studies.model_error` does
    for its truth fields)."""
    COMPILED[(gravity_kernel, surface_kernel)] = compiled


def mission_number(mission_id: str) -> int:
    """Integer of a mission id 'M06' -> 6 (stream key for the per-run seeds)."""
    s = str(mission_id)
    digits = "".join(ch for ch in s if ch.isdigit())
    if not digits:
        raise ValueError(f"mission id {mission_id!r} holds no number (expected e.g. 'M06')")
    return int(digits)


def draw_dispersions(mission_id: str, seed: int, runs, n_steps: int, settings: TrackerSettings):
    """Per-run draws: (dr0 (n,3) km, xi (n, n_steps) -).  ``runs`` is a count or an iterable of run
    indices; run i always gets the same numbers (SeedSequence(seed, spawn_key=(mission, i)))."""
    idx = range(int(runs)) if np.isscalar(runs) else [int(i) for i in runs]
    mnum = mission_number(mission_id)
    idx = list(idx)
    dr0 = np.empty((len(idx), 3))
    xi = np.empty((len(idx), n_steps))
    for a, i in enumerate(idx):
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=(mnum, i))))
        dr0[a] = rng.normal(0.0, settings.sigma_r0_km, 3)
        xi[a] = rng.normal(0.0, settings.sigma_actuation, n_steps)
    return dr0, xi


@njit(cache=True)
def _no_surface(x, y, z, cutoff):
    return np.inf


def step_cruise_mask(ref: Reference, substeps: int, glide_radius_km: float) -> np.ndarray:
    """(N*substeps,) bool: end of integration step j lies in cruise, i.e. the reference position
    there is farther than glide_radius_km (km) from both the departure and the arrival node."""
    n = ref.n_intervals * substeps
    T = ref.t0_s + ref.h_s / substeps * np.arange(1, n + 1)
    return cruise_mask(reference_at(ref, T)[:, :3], ref.r[0], ref.r[-1], glide_radius_km)


@dataclass(frozen=True)
class TrackingProblem:
    """What every Monte Carlo run of a study shares: rotation rate omega_rad_s (rad/s), maximum thrust
    thrust_max_kN (kN), the tracker settings and the glide radius (km) delimiting the audited cruise."""

    omega_rad_s: float
    thrust_max_kN: float
    settings: TrackerSettings
    glide_radius_km: float


def simulate(ref: Reference, gravity, problem: TrackingProblem, dr0: np.ndarray, xi: np.ndarray,
             surface=None) -> dict:
    """Fly len(dr0) closed-loop runs of ``ref``.

    gravity: object with njit ``kernel`` and ``kernel_args`` (kernel(*args, x, y, z, g_out(3,),
    J_out(3,3)), km and km/s^2).  surface: object with njit ``bounded_kernel`` and ``kernel_args``
    (``hoplib.models.geometry.SurfaceIndex``) or None for no audit.  problem: :class:`TrackingProblem`
    (omega_rad_s rad/s about +z, thrust_max_kN kN, tracker settings, glide_radius_km km),
    dr0 (n,3) km, xi (n, N*substeps).

    Returns arrays: r_end (n,3) km, v_end (n,3) km/s, miss_m (n,) m, vterm_mms (n,) mm/s,
    min_clearance_m (n,) m (inf without audit; exact below ``audit_threshold_km``, otherwise a
    certified lower bound >= the threshold), sat_frac (n,).
    """
    settings = problem.settings
    omega_rad_s, thrust_max_kN = problem.omega_rad_s, problem.thrust_max_kN
    n = ref.n_intervals * settings.substeps
    dr0 = np.ascontiguousarray(dr0, np.float64)
    xi = np.ascontiguousarray(xi, np.float64)
    if dr0.ndim != 2 or dr0.shape[1] != 3:
        raise ValueError(f"dr0 must be (runs, 3) km, got {dr0.shape}")
    if xi.shape != (len(dr0), n):
        raise ValueError(f"xi must be (runs, {n}) = (runs, N*substeps), got {xi.shape}")
    if not (thrust_max_kN > 0):
        raise ValueError(f"thrust_max_kN must be > 0, got {thrust_max_kN}")
    if surface is None:
        sk, sargs, audit = _no_surface, (), False
    else:
        sk, sargs, audit = surface.bounded_kernel, surface.kernel_args, True
    cruise = step_cruise_mask(ref, settings.substeps, problem.glide_radius_km)
    r0 = ref.r[0][None, :] + dr0
    runs = len(dr0)
    r_end = np.empty((runs, 3))
    v_end = np.empty((runs, 3))
    mclr = np.empty(runs)
    sat = np.empty(runs)
    rest = (audit, ref.t0_s, ref.h_s, ref.r, ref.v, ref.u, ref.z, float(omega_rad_s), settings.kp_s2,
            settings.kv_s, float(thrust_max_kN), int(settings.substeps), r0, xi, cruise,
            float(settings.audit_threshold_km), r_end, v_end, mclr, sat)
    compiled = COMPILED.get((gravity.kernel, sk))
    if compiled is not None:
        compiled(tuple(gravity.kernel_args), tuple(sargs), *rest)
    else:
        tracker_kernel(gravity.kernel, tuple(gravity.kernel_args), sk, tuple(sargs), *rest)
    miss = np.linalg.norm(r_end - ref.r[-1], axis=1) * 1e3
    verr = np.linalg.norm(v_end - ref.v[-1], axis=1) * 1e6
    return {"r_end": r_end, "v_end": v_end, "miss_m": miss, "vterm_mms": verr,
            "min_clearance_m": mclr * 1e3, "sat_frac": sat}


def summarize(out: dict, prefix: str = "") -> dict:
    """Statistics of :func:`simulate` output: runs, miss mean / 99.7th pct / max (m), terminal
    velocity error mean / 99.7th pct / max (mm/s), min cruise clearance (m), mean saturated fraction."""
    miss, ve, mc = out["miss_m"], out["vterm_mms"], out["min_clearance_m"]
    p = prefix
    return {
        f"{p}runs": int(len(miss)),
        f"{p}miss_mean_m": float(np.mean(miss)),
        f"{p}miss_p997_m": float(np.percentile(miss, 99.7)),
        f"{p}miss_max_m": float(np.max(miss)),
        f"{p}vterm_mean_mms": float(np.mean(ve)),
        f"{p}vterm_p997_mms": float(np.percentile(ve, 99.7)),
        f"{p}vterm_max_mms": float(np.max(ve)),
        f"{p}min_clearance_m": float(np.min(mc)),
        f"{p}sat_frac_mean": float(np.mean(out["sat_frac"])),
    }
