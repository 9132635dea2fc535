"""One Mehrotra predictor–corrector step of the hop interior-point method (:mod:`hoplib.scp.ipm`)
after the Newton system is factored, compiled with numba: the two solves of the predictor (the
embedding's constant right-hand side and the affine-scaling one, sharing their refinement passes),
the centring parameter, Mehrotra's second-order correction, the corrector's solve and the step to the
boundary, in one call.

Notation of the module doc of :mod:`hoplib.scp.ipm`: rows m0 zero, l nonnegative, k SOC(4); the NT
scaling W (w_l diagonal on the nonnegative rows, W (k,4,4) on the cones), lam = W z = W^{-1} s;
the Newton system K (dx, dz) = (rx, rz) of :mod:`hoplib.scp.ipm_kkt`, factored as L D L^T.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hoplib.scp.ipm_cones import (
    jordan_product,
    jordan_solve,
    nonneg_step,
    nt_scaling,
    soc_apply,
    soc_square,
    soc_step,
)
from hoplib.scp.ipm_ldl import kkt_solve_refined, kkt_solve_refined_pair

__all__ = ["newton_step", "scaling_at", "finite_direction", "advance"]


@njit(cache=True)
def scaling_at(s, z, m0, l):
    """The NT scaling at (s, z) interior on the inequality rows (:func:`nt_scaling`: w_l, W, W^{-1},
    lam_l, lam_q) and W'W (w2_l (l,) = w_l^2, W2 (k,4,4)): returns (w_l, W, Wi, lam_l, lam_q, w2_l,
    W2)."""
    k = (s.shape[0] - m0 - l) // 4
    sq = np.ascontiguousarray(s[m0 + l:]).reshape(k, 4)
    zq = np.ascontiguousarray(z[m0 + l:]).reshape(k, 4)
    w_l, W, Wi, lam_l, lam_q = nt_scaling(s[m0:m0 + l], z[m0:m0 + l], sq, zq)
    return w_l, W, Wi, lam_l, lam_q, w_l * w_l, soc_square(W)


@njit(cache=True)
def finite_direction(dx, dz, dtau, dk):
    """Whether every entry of the direction (dx, dz, dtau, dkappa) is finite."""
    for v in dx:
        if not np.isfinite(v):
            return False
    for v in dz:
        if not np.isfinite(v):
            return False
    return bool(np.isfinite(dtau + dk))


@njit(cache=True)
def advance(x, s, z, dx, ds, dz, alpha, m0):
    """In place: (x, s, z) += alpha (dx, ds, dz), then s = 0 on the m0 zero rows."""
    for j in range(x.shape[0]):
        x[j] += alpha * dx[j]
    for i in range(s.shape[0]):
        s[i] += alpha * ds[i]
        z[i] += alpha * dz[i]
    for i in range(m0):
        s[i] = 0.0


@njit(cache=True)
def _target_rhs(n, m0, l, rx, rz, eta, w_l, W, lam_l, lam_q, d_l, d_q):
    """Right-hand side (n + m,) of the Newton system for residuals reduced by eta and the
    complementarity target d: (-eta rx, -eta rz + W (lam \\ d))."""
    m = rz.shape[0]
    out = np.empty(n + m)
    for j in range(n):
        out[j] = -eta * rx[j]
    for i in range(m):
        out[n + i] = -eta * rz[i]
    for i in range(l):
        out[n + m0 + i] += w_l[i] * (d_l[i] / lam_l[i])
    wq = soc_apply(W, jordan_solve(lam_q, d_q))
    o = n + m0 + l
    for c in range(wq.shape[0]):
        for r in range(4):
            out[o + 4 * c + r] += wq[c, r]
    return out


@njit(cache=True)
def _complete(n, m0, l, v, v1, den0, qs, bs, tau, d_k, eta, rt, w_l, W, lam_l, lam_q, d_l, d_q):
    """The embedding's direction from the solve v of the target right-hand side and v1 of the
    constant one: (dx, dz, ds, dtau, dkappa, W dz on the nonnegative rows, W dz on the cones)."""
    N = v.shape[0]
    m = N - n
    acc = 0.0
    for j in range(n):
        acc += qs[j] * v[j]
    for i in range(m):
        acc += bs[i] * v[n + i]
    dtau = (-d_k / tau + eta * rt + acc) / den0
    dx = v[:n] + dtau * v1[:n]
    dz = v[n:] + dtau * v1[n:]
    # ds = -W (lam \ d + W dz) on the inequality rows, 0 on the zero rows
    ds = np.zeros(m)
    wdz_l = w_l * dz[m0:m0 + l]
    for i in range(l):
        ds[m0 + i] = -w_l[i] * (d_l[i] / lam_l[i] + wdz_l[i])
    k = W.shape[0]
    dzq = np.ascontiguousarray(dz[m0 + l:]).reshape(k, 4)
    wdz_q = soc_apply(W, dzq)
    dsq = soc_apply(W, jordan_solve(lam_q, d_q) + wdz_q)
    o = m0 + l
    for c in range(k):
        for r in range(4):
            ds[o + 4 * c + r] = -dsq[c, r]
    dk = -eta * rt
    for j in range(n):
        dk -= qs[j] * dx[j]
    for i in range(m):
        dk -= bs[i] * dz[i]
    return dx, dz, ds, dtau, dk, wdz_l, wdz_q


@njit(cache=True)
def _max_step(s, z, tau, kappa, ds, dz, dtau, dk, m0, l):
    """Largest step keeping the inequality parts of s and z in their cones and tau, kappa > 0."""
    m = s.shape[0]
    k = (m - m0 - l) // 4
    a = min(nonneg_step(s[m0:m0 + l], ds[m0:m0 + l]), nonneg_step(z[m0:m0 + l], dz[m0:m0 + l]))
    sq = np.ascontiguousarray(s[m0 + l:]).reshape(k, 4)
    zq = np.ascontiguousarray(z[m0 + l:]).reshape(k, 4)
    dsq = np.ascontiguousarray(ds[m0 + l:]).reshape(k, 4)
    dzq = np.ascontiguousarray(dz[m0 + l:]).reshape(k, 4)
    a = min(a, soc_step(sq, dsq), soc_step(zq, dzq))
    if dtau < 0.0:
        a = min(a, -tau / dtau)
    if dk < 0.0:
        a = min(a, -kappa / dk)
    return a


@njit(cache=True)
def newton_step(n, m0, l, order, Lp, Li, Lx, D, cs, Ap, Arow, Ax, w2_l, W2, w_l, W, Wi, lam_l, lam_q, s, z,
                tau, kappa, rx, rz, rt, qs, bs, mu, refine_steps, tol, step_fraction):
    """The predictor–corrector direction at (x, s, z, tau, kappa) with residuals (rx, rz, rt) and
    complementarity mu, for the factor (Lp, Li, Lx, D) of the Newton system of the scaling (w2_l,
    W2 = W'W; w_l, W, Wi = W^{-1}, lam), its solves in the order ``order`` with the condensed rows
    cs and A (Ap, Arow: the positions of its rows, Ax) of :func:`hoplib.scp.ipm_ldl.kkt_solve_refined`:
    returns (dx, dz, ds, dtau, dkappa,
    alpha (the step, step_fraction of the way to the boundary, at most 1), triangular solves made)."""
    k = W.shape[0]
    lam_q2 = jordan_product(lam_q, lam_q)
    d_l = lam_l * lam_l
    rhs_c = np.concatenate((-qs, bs))
    rhs_a = _target_rhs(n, m0, l, rx, rz, 1.0, w_l, W, lam_l, lam_q, d_l, lam_q2)
    v1, va, passes = kkt_solve_refined_pair(Lp, Li, Lx, D, order, cs, Ap, Arow, Ax, w2_l, W2, rhs_c, rhs_a,
                                            refine_steps, tol)
    acc = 0.0
    for j in range(n):
        acc += qs[j] * v1[j]
    for i in range(bs.shape[0]):
        acc += bs[i] * v1[n + i]
    den0 = max(kappa / tau - acc, 1e-300)
    dxa, dza, dsa, dta, dka, wdz_l, wdz_q = _complete(n, m0, l, va, v1, den0, qs, bs, tau, tau * kappa, 1.0,
                                                      rt, w_l, W, lam_l, lam_q, d_l, lam_q2)
    a_aff = min(1.0, _max_step(s, z, tau, kappa, dsa, dza, dta, dka, m0, l))
    sigma = (1.0 - a_aff) ** 3
    # corrector: Mehrotra's second-order term (W^{-1} ds_a) o (W dz_a)
    wids_l = dsa[m0:m0 + l] / w_l
    wids_q = soc_apply(Wi, np.ascontiguousarray(dsa[m0 + l:]).reshape(k, 4))
    d_l2 = lam_l * lam_l + wids_l * wdz_l - sigma * mu
    d_q2 = lam_q2 + jordan_product(wids_q, wdz_q)
    for c in range(k):
        d_q2[c, 0] -= sigma * mu
    d_k = tau * kappa + dta * dka - sigma * mu
    eta = 1.0 - sigma
    rhs = _target_rhs(n, m0, l, rx, rz, eta, w_l, W, lam_l, lam_q, d_l2, d_q2)
    v2, _, p2 = kkt_solve_refined(Lp, Li, Lx, D, order, cs, Ap, Arow, Ax, w2_l, W2, rhs, refine_steps, tol)
    dx, dz, ds, dtau, dk, _, _ = _complete(n, m0, l, v2, v1, den0, qs, bs, tau, d_k, eta, rt, w_l, W, lam_l,
                                           lam_q, d_l2, d_q2)
    alpha = min(1.0, step_fraction * _max_step(s, z, tau, kappa, ds, dz, dtau, dk, m0, l))
    return dx, dz, ds, dtau, dk, alpha, passes + p2
