"""The data of one convex subproblem: the dynamics, mass and clearance models linearized about the
current reference (scaled units, see :mod:`hoplib.scp.problem`).

Gravity model on interval k: g(r) ~ f_k(s) + J_k r with J_k the Jacobian at the interval's
reference midpoint and f_k the quadratic in time through g(p) - J_k p at the reference node,
midpoint and node (Simpson points).  Clearance model at a clearance point p (a node, or an interior
point of an interval): grad_p . (r(p) - q_p) >= d_safe - s_p, with q_p and grad_p the closest
surface point of the reference point and the clearance gradient there ("distance"), or the nearest
facet's centroid and normal ("facet", the paper's half-spaces).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from hoplib.scp.discretize import foh_interior, hermite_points
from hoplib.scp.problem import HopProblem

__all__ = ["SubproblemData", "gravity_forcing", "clearance_model", "build_data", "interior_taus"]


@dataclasses.dataclass
class SubproblemData:
    """Scaled data of one subproblem (N intervals, m interior clearance points per interval,
    P = N+1 + N m clearance points: the nodes first, then interval k's points at N+1 + k m + j).

    h, cm = dt u_max / (2 v_ex), zdry; sites r0, rf, unit normals n0, nf; FOH blocks Phi (N,6,6),
    Gm, Gp (N,6,3), c (N,6); gravity model J_hat (N,3,3), f0, fm, f1 (N,3); thrust bound
    coefficients ta = e^{-zbar}, tb = e^{-zbar}(1 + zbar) (N+1,); glide0, glidef (N+1,) bool;
    interior position maps Pi (N,m,3,6), Gmi, Gpi (N,m,3,3), ci (N,m,3); clearance gradients
    clear_n (P,3), offsets clear_q (P,) = grad . q + d_safe, active mask clear_on (P,) bool;
    trust centre rbar (N+1,3) and radius delta; the reference points the clearance model was built at
    clear_p (P,3) km and the interval fractions of the interior points inner_tau (N,m)."""

    n: int
    m: int
    h: float
    cm: float
    zdry: float
    r0: np.ndarray
    rf: np.ndarray
    n0: np.ndarray
    nf: np.ndarray
    Phi: np.ndarray
    Gm: np.ndarray
    Gp: np.ndarray
    c: np.ndarray
    J_hat: np.ndarray
    f0: np.ndarray
    fm: np.ndarray
    f1: np.ndarray
    ta: np.ndarray
    tb: np.ndarray
    glide0: np.ndarray
    glidef: np.ndarray
    Pi: np.ndarray
    Gmi: np.ndarray
    Gpi: np.ndarray
    ci: np.ndarray
    clear_n: np.ndarray
    clear_q: np.ndarray
    clear_on: np.ndarray
    rbar: np.ndarray
    delta: float
    clear_p: np.ndarray | None = None
    inner_tau: np.ndarray | None = None

    @property
    def cruise(self) -> np.ndarray:
        """(N+1,) nodes outside both glide regions."""
        return ~(self.glide0 | self.glidef)


def interior_taus(m: int) -> np.ndarray:
    """(m,) interval fractions j/(m+1), j = 1..m, of the interior clearance points."""
    return np.arange(1, m + 1) / (m + 1.0)


_QUARTIC = np.linalg.inv(np.vander(np.linspace(0.0, 1.0, 5), 5, increasing=True))


def gravity_forcing(problem: HopProblem, rbar: np.ndarray, lin: dict) -> tuple:
    """(J_hat, f0, fm, f1, a1, a2, higher) of the gravity model from the reference's gravity samples
    ``lin`` (mid (N,3) km, g_mid (N,3) km/s^2, J_mid (N,3,3) 1/s^2, g_nodes (N+1,3) km/s^2 or None,
    optionally quarter points q_pts (N,2,3) km with gravity g_q (N,2,3) km/s^2: then the forcing is
    the quartic through the five samples and ``higher`` = (a3, a4), else the quadratic through three
    and ``higher`` None)."""
    a0, t0, h = problem.a0_kms2, problem.t0_s, problem.h
    J_hat = np.asarray(lin["J_mid"], float) * t0 * t0
    fm = np.asarray(lin["g_mid"], float) / a0 - np.einsum("kij,kj->ki", J_hat, lin["mid"])
    if lin.get("g_nodes") is None:
        return J_hat, fm, fm, fm, None, None
    gn = np.asarray(lin["g_nodes"], float) / a0
    f0 = gn[:-1] - np.einsum("kij,kj->ki", J_hat, rbar[:-1])
    f1 = gn[1:] - np.einsum("kij,kj->ki", J_hat, rbar[1:])
    if lin.get("g_q") is not None:
        gq = np.asarray(lin["g_q"], float) / a0 - np.einsum("kij,kqj->kqi", J_hat, lin["q_pts"])
        y = np.stack([f0, gq[:, 0], fm, gq[:, 1], f1], axis=1)  # (N,5,3) at tau = 0, 1/4, ..., 1
        c = np.einsum("ij,kjl->kil", _QUARTIC, y) / (h ** np.arange(5))[None, :, None]
        return J_hat, f0, fm, f1, c[:, 1], c[:, 2], (c[:, 3], c[:, 4])
    a1 = (-3.0 * f0 + 4.0 * fm - f1) / h
    a2 = (2.0 * f0 - 4.0 * fm + 2.0 * f1) / (h * h)
    return J_hat, f0, fm, f1, a1, a2, None


_DENSE = np.arange(1, 16) / 16.0


def worst_taus(shape: Any, r: np.ndarray, v: np.ndarray, dt_s: float) -> np.ndarray:
    """(N,) fraction of each interval where the reference's cubic-Hermite path (nodes r (N+1,3) km,
    v (N+1,3) km/s, step dt_s s) is nearest the surface of ``shape``, among 15 equally spaced
    interior samples: the in-interval minimum the adaptive clearance point linearizes at (the
    gradient of min_tau phi(r(tau)) is the gradient at the minimizer)."""
    from hoplib.models.geometry import surface_index

    P = hermite_points(r, v, dt_s, _DENSE)
    phi = surface_index(shape).path_clearance(P.reshape(-1, 3)).reshape(P.shape[:2])
    return _DENSE[np.argmin(phi, axis=1)]


def glide_masks(points: np.ndarray, problem: HopProblem, glide_radius_km: float) -> tuple:
    """(near origin, near target) bool masks of points (..., 3) km within the glide radius."""
    g0 = np.linalg.norm(points - problem.r0, axis=-1) <= glide_radius_km
    gf = np.linalg.norm(points - problem.rf, axis=-1) <= glide_radius_km
    return g0, gf


def clearance_model(shape: Any, points: np.ndarray, mode: str, d_safe_km: float) -> tuple:
    """Half-space data (grad (n,3), offset q (n,) = grad . anchor + d_safe) at reference points
    (n,3) km on ``shape`` (in path order where they can be: each search bounded by the previous
    point's facet): mode "distance" (closest point and clearance gradient) or "facet"
    (nearest facet's normal and centroid, the paper's half-spaces)."""
    if mode == "distance":
        from hoplib.models.geometry import closest_points

        q, _, grad = closest_points(shape, points, path=True)
        return grad, np.einsum("ij,ij->i", grad, q) + d_safe_km
    if mode == "facet":
        from hoplib.models.geometry import nearest_facet

        _, fn, fc, _ = nearest_facet(shape, points)
        return fn, np.einsum("ij,ij->i", fn, fc) + d_safe_km
    raise ValueError(f"clearance linearization must be 'distance' or 'facet', got {mode!r}")


def _extra_taus(shape: Any, ref: dict, problem: HopProblem, f: Any,
                kept: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(N, E) fractions of the extra interior points (the adaptive point, then the kept one when
    ``f.keep_active_points``) and the (N, E) mask of those in use (a kept slot without a point
    repeats the adaptive fraction, unused); (None, None) without the adaptive point."""
    if not f.adaptive_point:
        return None, None
    t_worst = worst_taus(shape, ref["rbar"], ref["vbar"], problem.dt_s)
    if not f.keep_active_points:
        return t_worst[:, None], np.ones((len(t_worst), 1), bool)
    k = np.full(len(t_worst), np.nan) if kept is None else np.asarray(kept, float)
    use = np.isfinite(k) & (np.abs(k - t_worst) > 1e-9)
    return np.stack([t_worst, np.where(use, k, t_worst)], axis=1), np.stack([np.ones_like(use), use], axis=1)


def build_data(problem: HopProblem, formulation: Any, ref: dict, shape: Any,
               delta_km: float, kept_taus: np.ndarray | None = None,
               glide_held: tuple[np.ndarray, np.ndarray] | None = None) -> SubproblemData:
    """Subproblem data about the reference ``ref`` (rbar (N+1,3) km, vbar (N+1,3) km/s, zbar (N+1,)
    ln(m/m_wet), and the gravity samples of :func:`gravity_forcing`) with the clearance constraints
    from ``shape`` (km); ``formulation``: the resolved :class:`hoplib.scp.settings.Formulation`;
    kept_taus (N,): per interval the fraction of a kept clearance point (NaN: none), used when
    ``formulation.keep_active_points``; glide_held: (origin, target) (N+1,) bool node masks that carry
    the glide cones in place of the nodes of the reference within the glide radius
    (``formulation.glide_membership``; None: by position); a node within the radius that is not held
    keeps its clearance constraint, a held node outside it has both."""
    f = formulation
    N, m = problem.n_intervals, f.interior_points
    rbar, zbar = ref["rbar"], ref["zbar"]
    J_hat, f0, fm, f1, a1, a2, hi = gravity_forcing(problem, rbar, ref)
    taus = np.broadcast_to(interior_taus(m), (N, m))
    extra, extra_on = _extra_taus(shape, ref, problem, f, kept_taus)
    if extra is not None:
        taus = np.concatenate([taus, extra], axis=1)
    (Phi, Gm, Gp, c), (Pi, Gmi, Gpi, ci) = foh_interior(J_hat, f0, problem.omega_hat, problem.h, m,
                                                        (a1, a2, hi), extra)
    m = Pi.shape[1]
    glide0, glidef = glide_masks(rbar, problem, f.glide_radius_km)
    glide0[0] = True
    glidef[-1] = True
    on = ~(glide0 | glidef)
    if glide_held is not None:
        on = ~((glide0 | glidef) & (glide_held[0] | glide_held[1]))
        glide0, glidef = glide_held[0].copy(), glide_held[1].copy()
        glide0[0] = True
        glidef[-1] = True
        on[[0, -1]] = False
    pts = rbar
    if m:
        inner = hermite_points(rbar, ref["vbar"], problem.dt_s, taus).reshape(-1, 3)
        g0i, gfi = glide_masks(inner, problem, f.glide_radius_km)
        in_use = np.ones((N, m), bool)
        if extra_on is not None:
            in_use[:, m - extra_on.shape[1]:] = extra_on
        pts = np.vstack([rbar, inner])
        on = np.concatenate([on, ~(g0i | gfi) & in_use.reshape(-1)])
    grad, q = clearance_model(shape, pts, f.clearance_linearization, f.d_safe_km)
    ea = np.exp(-zbar)
    return SubproblemData(
        n=N, m=m, h=problem.h, cm=problem.h * problem.t0_s * problem.a0_kms2 / (2.0 * problem.v_ex_kms),
        zdry=problem.zdry, r0=problem.r0, rf=problem.rf, n0=problem.n0, nf=problem.nf,
        Phi=Phi, Gm=Gm, Gp=Gp, c=c, J_hat=J_hat, f0=f0, fm=fm, f1=f1, ta=ea, tb=ea * (1.0 + zbar),
        glide0=glide0, glidef=glidef, Pi=Pi[:, :, 0:3, :], Gmi=Gmi[:, :, 0:3, :], Gpi=Gpi[:, :, 0:3, :],
        ci=ci[:, :, 0:3], clear_n=grad, clear_q=q, clear_on=on, rbar=rbar, delta=float(delta_km),
        clear_p=pts, inner_tau=np.asarray(taus, float),
    )
