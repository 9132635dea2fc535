"""Physics-informed Bayesian warm start (paper Sec. III-A) and the straight-line reference.

The reference is a quadratic Bezier curve from the departure site ``P0`` to the arrival site ``P2``
with one free control point ``P1`` in ``[-b, b]^3`` km (b = ``control_box_km``).  Nodes are uniform in
the curve parameter tau, and time is ``t = tau * t_f``, so ``rdot = r'(tau) / t_f`` and
``rddot = r''(tau) / t_f**2``.  Each candidate is scored by inverse dynamics in the rotating frame
(EOM ``vdot = -2 Omega v - Omega^2 r + g(r) + T/m``)::

    u_req = rddot + 2 Omega rdot + Omega^2 r - g(r)
    J_BO  = w1 sum_S |u_req|^2 + w2 sum_k c(phi_k) + w3 sum_S max(0, |u_req| - u_max)^2

with S every ``effort_stride``-th node (both ends included), ``phi_k`` the signed clearance (km, + outside)
of every node, and the clearance penalty ``c`` of :func:`clearance_penalty`.

Units.  Library inputs and outputs are km, s, km/s, km/s^2.  The unit in which ``u_req`` and ``u_max`` enter
``J_BO`` is a setting (``accel_unit``: ``"km/s^2"``, ``"m/s^2"`` or ``"mm/s^2"``); the paper does not
state it.
Only the effort and thrust terms depend on it.  ``J_BO`` is dimensionless once the unit is chosen.

The minimizer is Optuna's GP sampler (Matern-5/2 GP, log-EI), seeded with the run's seed.  With
``objective_transform = "log"`` the GP is fitted to ``ln J_BO`` (a monotone map: same minimizer), because
``J_BO`` spans tens of orders of magnitude between clear and penetrating candidates (``e^{20 |phi|}``).
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "ACCEL_UNITS",
    "WarmStart",
    "WarmStartLeg",
    "BezierCost",
    "bezier_curve",
    "resample_path",
    "bezier_design",
    "required_control",
    "clearance_penalty",
    "jbo",
    "straight_line",
    "bo_warmstart",
    "line_warmstart",
    "read_warmstart",
    "snap_to_box",
]

#: relative distance to a face of the control box below which a BO result is put on the face exactly
SNAP_REL = 1e-9

#: factor converting km/s^2 into the named acceleration unit used inside J_BO
ACCEL_UNITS: dict[str, float] = {"km/s^2": 1.0, "m/s^2": 1.0e3, "mm/s^2": 1.0e6}

# exponent cap of the clearance penalty: e^700 ~ 1e304 stays finite in float64 (|phi| <= 35 km)
_EXP_CAP = 700.0


# --------------------------------------------------------------------------------------------- helpers
def _settings(settings: Any) -> Any:
    """The ``warmstart`` settings as :class:`hoplib.config.WarmStartSettings`, from the dataclass itself or a
    complete config section (a validated config's slice; the schema holds the defaults)."""
    from hoplib.config import WarmStartSettings

    if isinstance(settings, WarmStartSettings):
        return settings
    if isinstance(settings, Mapping):
        return WarmStartSettings.from_config(settings)
    raise TypeError(
        "warmstart settings must be WarmStartSettings or the config's warmstart section, "
        f"not {type(settings)}"
    )


def _u_max_kms2(spacecraft: Any) -> float:
    """Maximum thrust acceleration T_max / m_wet, km/s^2, from a Spacecraft object or a config dict."""
    if hasattr(spacecraft, "u_max_kms2"):
        u = float(spacecraft.u_max_kms2)
    elif isinstance(spacecraft, Mapping):
        try:
            u = float(spacecraft["thrust_max_kN"]) / float(spacecraft["m_wet_kg"])
        except KeyError as exc:
            raise ValueError(
                f"spacecraft settings lack {exc.args[0]!r} (need thrust_max_kN and m_wet_kg)"
            ) from exc
    elif isinstance(spacecraft, int | float):
        u = float(spacecraft)
    else:
        raise TypeError(
            f"spacecraft must be a Spacecraft, a config dict or u_max in km/s^2, not {type(spacecraft)}"
        )
    if not (u > 0 and math.isfinite(u)):
        raise ValueError(f"u_max must be positive and finite, got {u} km/s^2")
    return u


def _clearance_fn(surface: Any) -> Callable[[np.ndarray], np.ndarray]:
    """Signed clearance callable (points (n,3) km -> (n,) km, + outside) from a Shape or a provider."""
    if callable(surface) and not hasattr(surface, "vertices"):
        return surface
    if hasattr(surface, "signed_clearance"):
        return surface.signed_clearance
    if hasattr(surface, "vertices") and hasattr(surface, "faces"):
        from hoplib.models.geometry import signed_clearance

        return lambda pts: signed_clearance(surface, pts)
    raise TypeError(
        "surface must be a Shape, an object with .signed_clearance(points), or a callable points -> clearance"
    )


def _point3(x: Any, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite 3-vector (km), got shape {a.shape}")
    return a


def _check_tf(tf_s: float) -> float:
    tf = float(tf_s)
    if not (tf > 0 and math.isfinite(tf)):
        raise ValueError(f"tf_s must be positive and finite (s), got {tf_s}")
    return tf


# ----------------------------------------------------------------------------------------- kinematics
def snap_to_box(p1_km: Any, b_km: float) -> np.ndarray:
    """``p1_km`` (3,) km with each coordinate within ``SNAP_REL * b_km`` of a face of the box
    ``[-b_km, b_km]^3`` put on that face exactly.

    GPSampler puts the optimum on a face or corner of the box for most missions, but its parameter
    transforms return the bound only up to the last bits (14.999999999999996 for 15.0), which differs
    from seed to seed.  Snapped, the seeds that found the same corner hold the same control point, and
    their SCP runs are one run (:class:`hoplib.steps.optimize.SolveShare`)."""
    p = np.asarray(p1_km, float).copy()
    tol = SNAP_REL * float(b_km)
    for sign in (-1.0, 1.0):
        p[np.abs(p - sign * b_km) <= tol] = sign * float(b_km)
    return p


def bezier_design(n_nodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bernstein matrices of the quadratic Bezier on ``n_nodes`` uniform tau in [0, 1].

    Returns ``tau (n,)``, ``B (n,3)``, ``dB (n,3)``, ``ddB (n,3)`` with ``r = B @ [P0; P1; P2]``,
    ``r'(tau) = dB @ P``, ``r''(tau) = ddB @ P`` (derivatives with respect to tau, km per unit tau).
    """
    if int(n_nodes) != n_nodes or n_nodes < 2:
        raise ValueError(f"n_nodes must be an integer >= 2, got {n_nodes}")
    tau = np.linspace(0.0, 1.0, int(n_nodes))
    s = 1.0 - tau
    B = np.stack([s * s, 2.0 * s * tau, tau * tau], axis=1)
    dB = np.stack([-2.0 * s, 2.0 * (s - tau), 2.0 * tau], axis=1)
    ddB = np.tile([2.0, -4.0, 2.0], (len(tau), 1))
    # exact endpoints (tau = 0 and 1 give B = e0 and e2 bit-for-bit)
    return tau, B, dB, ddB


def bezier_curve(
    P0: Any, P1: Any, P2: Any, n_nodes: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quadratic Bezier ``r(tau) = (1-tau)^2 P0 + 2(1-tau)tau P1 + tau^2 P2`` on ``n_nodes`` uniform tau.

    P0, P1, P2: (3,) km.  Returns ``r (n,3) km``, ``r'(tau) (n,3) km``, ``r''(tau) (n,3) km``
    (derivatives per unit tau; divide by t_f and t_f^2 for km/s and km/s^2).
    """
    P = np.stack([_point3(P0, "P0"), _point3(P1, "P1"), _point3(P2, "P2")])
    _, B, dB, ddB = bezier_design(n_nodes)
    return B @ P, dB @ P, ddB @ P


def resample_path(r: Any, n_nodes: int) -> np.ndarray:
    """A path r (M,3) km whose nodes are uniform in time, resampled on n_nodes nodes uniform in time
    (linear in normalised time; M == n_nodes returns the nodes themselves).  Returns (n_nodes,3) km."""
    r = np.asarray(r, float)
    s_old = np.linspace(0.0, 1.0, len(r))
    s_new = np.linspace(0.0, 1.0, int(n_nodes))
    return np.stack([np.interp(s_new, s_old, r[:, i]) for i in range(3)], axis=1)


def straight_line(r0: Any, rf: Any, tf_s: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Straight chord from ``r0`` to ``rf`` (km) on ``n`` uniform nodes over ``tf_s`` seconds.

    Returns ``r (n,3) km`` and ``v (n,3) km/s``; the velocity is the constant chord rate
    ``(rf - r0) / tf_s`` at every node, ends included (the kinematically consistent derivative of r(t);
    the zero boundary velocities are left to the SCP constraints).
    """
    a, b = _point3(r0, "r0"), _point3(rf, "rf")
    tf = _check_tf(tf_s)
    if int(n) != n or n < 2:
        raise ValueError(f"n (number of nodes) must be an integer >= 2, got {n}")
    tau = np.linspace(0.0, 1.0, int(n))[:, None]
    r = (1.0 - tau) * a + tau * b
    r[-1] = b
    v = np.tile((b - a) / tf, (int(n), 1))
    return r, v


def required_control(
    r: np.ndarray, v: np.ndarray, a: np.ndarray, g: np.ndarray, omega_rad_s: float
) -> np.ndarray:
    """Inverse dynamics ``u_req = a + 2 Omega v + Omega^2 r - g`` in the frame rotating at ``omega`` about +z.

    r (n,3) km, v (n,3) km/s, a (n,3) km/s^2 (rotating-frame kinematics), g (n,3) km/s^2, omega rad/s.
    Returns (n,3) km/s^2: the thrust acceleration T/m that makes the motion satisfy
    ``vdot = -2 Omega v - Omega^2 r + g + T/m``.
    """
    w = float(omega_rad_s)
    cor = np.stack([-v[:, 1], v[:, 0], np.zeros(len(v))], axis=1) * (2.0 * w)  # 2 Omega v
    cen = np.stack([r[:, 0], r[:, 1], np.zeros(len(r))], axis=1) * (-w * w)  # Omega^2 r
    return a + cor + cen - g


def clearance_penalty(phi_km: np.ndarray, phi_buf_km: float = 0.5) -> np.ndarray:
    """Clearance penalty c(phi) of the paper, elementwise (phi in km, result dimensionless).

    ``1e6 + e^{20|phi|}`` for phi < 0; ``e^{20(phi_buf - phi)}`` for 0 <= phi < phi_buf; 0 otherwise.
    Exponents are capped at 700 so the result stays finite.
    """
    phi = np.asarray(phi_km, dtype=float)
    inside = phi < 0.0
    buf = (~inside) & (phi < phi_buf_km)
    out = np.zeros_like(phi)
    out[inside] = 1.0e6 + np.exp(np.minimum(20.0 * np.abs(phi[inside]), _EXP_CAP))
    out[buf] = np.exp(np.minimum(20.0 * (phi_buf_km - phi[buf]), _EXP_CAP))
    return out


# ----------------------------------------------------------------------------------------------- cost
class BezierCost:
    """Vectorized J_BO of one transfer: ``cost(P1)`` evaluates gravity on the effort nodes and the
    clearance on all nodes of the candidate in one call each.

    r0, rf: (3,) km; tf_s: s; gravity: object with ``field(P) -> (g (n,3) km/s^2, J)``;
    surface: Shape / clearance provider / callable (see :func:`bo_warmstart`); u_max_kms2: km/s^2;
    omega_rad_s: rad/s; settings: the ``warmstart`` config section (complete dict or
    ``WarmStartSettings``).
    """

    def __init__(
        self,
        r0: Any,
        rf: Any,
        tf_s: float,
        gravity: Any,
        surface: Any,
        u_max_kms2: float,
        omega_rad_s: float,
        settings: Any,
    ) -> None:
        self.P0 = _point3(r0, "r0")
        self.P2 = _point3(rf, "rf")
        self.tf = _check_tf(tf_s)
        if not hasattr(gravity, "field"):
            raise TypeError("gravity must provide field(P) -> (g, J)")
        self.gravity = gravity
        self.clearance = _clearance_fn(surface)
        self.omega = float(omega_rad_s)
        self.u_max = float(u_max_kms2)
        st = _settings(settings)
        unit = str(st.accel_unit)
        if unit not in ACCEL_UNITS:
            raise ValueError(f"warmstart.accel_unit must be one of {sorted(ACCEL_UNITS)}, got {unit!r}")
        self.accel_unit = unit
        self.scale = ACCEL_UNITS[unit]
        w = tuple(float(x) for x in st.weights)
        if len(w) != 3 or min(w) < 0:
            raise ValueError(f"warmstart.weights must be three non-negative numbers, got {w}")
        self.w1, self.w2, self.w3 = w
        self.phi_buf = float(st.phi_buf_km)
        N = int(st.n_nodes)
        stride = int(st.effort_stride)
        if N < 1 or stride < 1:
            raise ValueError(f"warmstart.n_nodes and effort_stride must be >= 1, got {N}, {stride}")
        self.n_nodes = N + 1
        self.tau, self.B, self.dB, self.ddB = bezier_design(self.n_nodes)
        self.S = np.arange(0, self.n_nodes, stride)
        self.n_evals = 0

    def curve(self, P1: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r (N+1,3) km, v (N+1,3) km/s, a (N+1,3) km/s^2 of the candidate with control point P1 (km)."""
        P = np.stack([self.P0, _point3(P1, "P1"), self.P2])
        return self.B @ P, (self.dB @ P) / self.tf, (self.ddB @ P) / self.tf**2

    def terms(self, P1: Any) -> dict[str, Any]:
        """All J_BO terms of candidate P1 (km): ``effort``, ``clearance``, ``thrust`` (weighted, in the
        configured unit), ``j_bo``, ``phi`` (N+1,) km, ``u_req`` (|S|,3) km/s^2, ``r``, ``v``."""
        r, v, a = self.curve(P1)
        S = self.S
        g, _ = self.gravity.field(r[S])
        u = required_control(r[S], v[S], a[S], np.asarray(g, float), self.omega)
        un = np.linalg.norm(u, axis=1) * self.scale
        phi = np.asarray(self.clearance(r), dtype=float)
        effort = self.w1 * float(np.sum(un**2))
        clear = self.w2 * float(np.sum(clearance_penalty(phi, self.phi_buf)))
        thrust = self.w3 * float(np.sum(np.maximum(0.0, un - self.u_max * self.scale) ** 2))
        self.n_evals += 1
        return {
            "j_bo": effort + clear + thrust,
            "effort": effort,
            "clearance": clear,
            "thrust": thrust,
            "phi": phi,
            "u_req": u,
            "r": r,
            "v": v,
        }

    def __call__(self, P1: Any) -> float:
        """J_BO of candidate P1 (km), dimensionless."""
        return self.terms(P1)["j_bo"]


@dataclass(frozen=True)
class WarmStartLeg:
    """The hop a warm start is built for: departure r0 and arrival rf sites ((3,) km, the Bezier's P0 and
    P2), flight time tf_s (s) and the body's rotation rate omega_rad_s (rad/s about +z)."""

    r0: Any
    rf: Any
    tf_s: float
    omega_rad_s: float

    def cost(self, gravity: Any, surface: Any, settings: Any, spacecraft: Any) -> BezierCost:
        """The :class:`BezierCost` of this leg (gravity, surface, settings, spacecraft as in
        :func:`bo_warmstart`)."""
        return BezierCost(self.r0, self.rf, self.tf_s, gravity, surface, _u_max_kms2(spacecraft),
                          self.omega_rad_s, settings)


def jbo(P1: Any, leg: WarmStartLeg, gravity: Any, surface: Any, settings: Any, spacecraft: Any) -> float:
    """J_BO of the Bezier with control point P1 (km) between leg.r0 and leg.rf (km) flown in leg.tf_s (s).

    Convenience wrapper of :class:`BezierCost`; see the module docstring for the cost and its units.
    """
    return leg.cost(gravity, surface, settings, spacecraft)(P1)


# ------------------------------------------------------------------------------------------- results
@dataclass
class WarmStart:
    """An initial reference for SCP.

    p1_km (3,) km: Bezier control point (for ``init == "line"``: the chord midpoint, the control point
    that makes the Bezier the uniform straight line).  j_bo: J_BO of the reference (dimensionless).
    r (N+1,3) km, v (N+1,3) km/s: nodes uniform in time over tf_s.  max_penetration_km >= 0: depth of the
    deepest node inside the body.  clears: every node's signed clearance >= -1e-9 km.  wall_s: wall time
    of the construction, s.  n_trials: objective evaluations (0 for the line).  trials: (n_trials, 4)
    rows (P1x, P1y, P1z km, J_BO) in evaluation order.  min_clearance_km: smallest node clearance, km.
    """

    p1_km: np.ndarray
    j_bo: float
    r: np.ndarray
    v: np.ndarray
    max_penetration_km: float
    clears: bool
    wall_s: float
    init: str
    n_trials: int
    seed: int | None
    tf_s: float
    min_clearance_km: float = 0.0
    accel_unit: str = "m/s^2"
    terms: dict[str, float] = field(default_factory=dict)
    trials: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)), repr=False)

    def start_key(self) -> tuple:
        """What the SCP reference depends on beyond the mission: the init and (for a Bezier) the exact
        control point; the end points are the mission's sites.  Two warm starts with the same key give
        bit-identical references, so one solve serves both (:class:`hoplib.steps.optimize.SolveShare`)."""
        if self.init == "line":
            return ("line",)
        return (self.init, *(float(x) for x in self.p1_km))

    def reference(self, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
        """The same reference resampled on ``n_nodes`` uniform nodes: r (n,3) km, v (n,3) km/s."""
        P0, P2 = self.r[0], self.r[-1]
        if self.init == "line":
            return straight_line(P0, P2, self.tf_s, n_nodes)
        r, dr, _ = bezier_curve(P0, self.p1_km, P2, n_nodes)
        return r, dr / self.tf_s


def _finish(
    cost: BezierCost, P1: np.ndarray, init: str, t0: float, n_trials: int, seed: int | None,
    trials: np.ndarray, clear_tol: float, r: np.ndarray | None = None, v: np.ndarray | None = None,
) -> WarmStart:
    t = cost.terms(P1)
    if r is None:
        r, v = t["r"], t["v"]
    phi = t["phi"] if r is t["r"] else np.asarray(cost.clearance(r), float)
    mn = float(np.min(phi))
    return WarmStart(
        p1_km=np.asarray(P1, float).copy(),
        j_bo=float(t["j_bo"]),
        r=r,
        v=v,
        max_penetration_km=max(0.0, -mn),
        clears=bool(mn >= -clear_tol),
        wall_s=time.perf_counter() - t0,
        init=init,
        n_trials=n_trials,
        seed=seed,
        tf_s=cost.tf,
        min_clearance_km=mn,
        accel_unit=cost.accel_unit,
        terms={k: float(t[k]) for k in ("effort", "clearance", "thrust")},
        trials=trials,
    )


def line_warmstart(leg: WarmStartLeg, gravity: Any, surface: Any, settings: Any,
                   spacecraft: Any) -> WarmStart:
    """Straight-line reference (ablation) with the same diagnostics as :func:`bo_warmstart`.

    The straight line is the Bezier with P1 at the chord midpoint, so j_bo is its J_BO.  Units as there.
    """
    t0 = time.perf_counter()
    cost = leg.cost(gravity, surface, settings, spacecraft)
    r, v = straight_line(cost.P0, cost.P2, cost.tf, cost.n_nodes)
    mid = 0.5 * (cost.P0 + cost.P2)
    clear_tol = float(_settings(settings).clear_tol_km)
    return _finish(cost, mid, "line", t0, 0, None, np.zeros((0, 4)), clear_tol, r, v)


def bo_warmstart(leg: WarmStartLeg, gravity: Any, surface: Any, settings: Any, spacecraft: Any,
                 seed: int) -> WarmStart:
    """Physics-informed BO warm start: minimize J_BO over P1 in [-b, b]^3 km with Optuna's GP sampler.

    leg: :class:`WarmStartLeg` (r0, rf (3,) km departure/arrival sites (P0, P2), tf_s flight time s,
    omega_rad_s rad/s about +z).
    gravity: ``field(P (n,3) km) -> (g (n,3) km/s^2, J)``.  surface: a Shape (uses
    ``hoplib.models.geometry.signed_clearance``), an object with ``signed_clearance(points)``, or a callable
    ``points (n,3) km -> (n,) km`` (+ outside).  settings: the ``warmstart`` config section (dict or
    ``WarmStartSettings``; every key present: the config schema holds the defaults).
    spacecraft: ``Spacecraft`` (uses
    ``u_max_kms2``), the ``spacecraft`` config dict, or u_max in km/s^2.
    seed: seeds the sampler; the same seed gives the same reference.  Side effects: torch is set to one
    thread (``torch.set_num_threads(1)``, needed for bit-reproducible GP fits) and optuna logging to WARNING.

    Returns a :class:`WarmStart` with ``init = "bo"``: r (N+1,3) km on the Bezier of the best trial,
    v = r'(tau) / t_f (km/s).
    """
    import optuna
    import torch

    t0 = time.perf_counter()
    cost = leg.cost(gravity, surface, settings, spacecraft)
    if seed is None or int(seed) != seed:
        raise ValueError(f"seed must be an integer, got {seed!r}")
    seed = int(seed)
    st = _settings(settings)
    b = float(st.control_box_km)
    n_trials = int(st.n_trials)
    n_start = int(st.n_startup_trials)
    transform = str(st.objective_transform)
    if b <= 0:
        raise ValueError(f"warmstart.control_box_km must be positive, got {b}")
    if n_trials < 1 or n_start < 1:
        raise ValueError(f"warmstart.n_trials and n_startup_trials must be >= 1, got {n_trials}, {n_start}")
    if transform not in ("log", "none"):
        raise ValueError(f"warmstart.objective_transform must be 'log' or 'none', got {transform!r}")

    torch.set_num_threads(1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    history: list[tuple[float, float, float, float]] = []

    def objective(trial: optuna.Trial) -> float:
        p = np.array([trial.suggest_float(f"p1_{c}", -b, b) for c in "xyz"])
        j = cost(p)
        history.append((p[0], p[1], p[2], j))
        if transform == "log":
            return math.log(j) if j > 0 else -1e300
        return j

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.GPSampler(seed=seed, n_startup_trials=n_start, deterministic_objective=True)
        study = optuna.create_study(direction="minimize", sampler=sampler)
        lg = logging.getLogger("optuna")
        old = lg.level
        lg.setLevel(logging.WARNING)
        try:
            study.optimize(objective, n_trials=n_trials, gc_after_trial=False)
        finally:
            lg.setLevel(old)
    trials = np.asarray(history, dtype=float).reshape(-1, 4)
    best = int(np.argmin(trials[:, 3]))
    clear_tol = float(st.clear_tol_km)
    return _finish(cost, snap_to_box(trials[best, :3], b), "bo", t0, len(trials), seed, trials, clear_tol)


def read_warmstart(path: Any) -> WarmStart:
    """The :class:`WarmStart` stored by ``hoplib.steps.optimize.run_warmstart`` (trials not restored)."""
    from hoplib.io import read_parquet

    df, md = read_parquet(path)
    return WarmStart(
        p1_km=np.asarray(md["p1_km"], float),
        j_bo=float(md["j_bo"]),
        r=df[["x", "y", "z"]].to_numpy(),
        v=df[["vx", "vy", "vz"]].to_numpy(),
        max_penetration_km=float(md["max_penetration_km"]),
        clears=bool(md["clears"]),
        wall_s=float(md["wall_s"]),
        init=str(md["init"]),
        n_trials=int(md["n_trials"]),
        seed=md["seed"],
        tf_s=float(md["tf_s"]),
        min_clearance_km=float(md["min_clearance_km"]),
        accel_unit=str(md.get("accel_unit", "m/s^2")),
        terms=dict(md.get("terms", {})),
    )
