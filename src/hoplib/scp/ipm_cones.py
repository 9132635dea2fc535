"""Cone arithmetic of the hop interior-point method (:mod:`hoplib.scp.ipm`), compiled with numba.

The inequality rows of the hop subproblem are ``l`` nonnegative rows followed by ``k`` second-order
cones of dimension 4 (``s0 >= ||(s1, s2, s3)||``).  Every kernel takes the nonnegative part as a
flat array (l,) and the second-order part as an array (k, 4), and works on pure floats.

Nesterov–Todd scaling (Vandenberghe, *The CVXOPT linear and quadratic cone program solvers*, 2010,
Sec. 4): for interior s, z a symmetric positive-definite W with ``W z = W^{-1} s = lam`` (the
scaled point); on a nonnegative row W = sqrt(s / z), on a cone W = eta (2 v v^T - J) with
J = diag(1, -1, -1, -1), eta = (s'Js / z'Jz)^(1/4) and v built from the normalized scaling point.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["nt_scaling", "soc_step", "nonneg_step", "jordan_solve", "jordan_product", "soc_apply",
           "soc_min_eig", "soc_square", "ruiz"]


@njit(cache=True)
def nt_scaling(s_l, z_l, s_q, z_q):
    """NT scaling of (s, z) interior: returns (w_l (l,), W_q (k,4,4), Winv_q (k,4,4), lam_l (l,),
    lam_q (k,4)); w_l is the diagonal of W on the nonnegative rows."""
    w_l = np.sqrt(s_l / z_l)
    lam_l = np.sqrt(s_l * z_l)
    k = s_q.shape[0]
    W = np.empty((k, 4, 4))
    Wi = np.empty((k, 4, 4))
    lam = np.empty((k, 4))
    for c in range(k):
        s0, s1, s2, s3 = s_q[c, 0], s_q[c, 1], s_q[c, 2], s_q[c, 3]
        z0, z1, z2, z3 = z_q[c, 0], z_q[c, 1], z_q[c, 2], z_q[c, 3]
        sn = math.sqrt(max((s0 - s1) * (s0 + s1) - s2 * s2 - s3 * s3, 1e-300))
        zn = math.sqrt(max((z0 - z1) * (z0 + z1) - z2 * z2 - z3 * z3, 1e-300))
        eta = math.sqrt(sn / zn)
        a0, a1, a2, a3 = s0 / sn, s1 / sn, s2 / sn, s3 / sn
        b0, b1, b2, b3 = z0 / zn, z1 / zn, z2 / zn, z3 / zn
        g = math.sqrt(max(0.5 * (1.0 + a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3), 1e-300))
        # normalized scaling point wb (wb' J wb = 1) and v = (wb + e0) / sqrt(2 (wb0 + 1))
        w0 = (a0 + b0) / (2.0 * g)
        w1 = (a1 - b1) / (2.0 * g)
        w2 = (a2 - b2) / (2.0 * g)
        w3 = (a3 - b3) / (2.0 * g)
        f = 1.0 / math.sqrt(2.0 * (w0 + 1.0))
        v = (f * (w0 + 1.0), f * w1, f * w2, f * w3)
        for i in range(4):
            for j in range(4):
                h = 2.0 * v[i] * v[j]
                ji = -1.0 if i > 0 else 1.0
                jj = -1.0 if j > 0 else 1.0
                W[c, i, j] = eta * (h - (ji if i == j else 0.0))
                # W^{-1} = (1/eta) (2 J v v' J - J)
                Wi[c, i, j] = (ji * jj * h - (ji if i == j else 0.0)) / eta
        for i in range(4):
            acc = 0.0
            for j in range(4):
                acc += W[c, i, j] * z_q[c, j]
            lam[c, i] = acc
    return w_l, W, Wi, lam_l, lam


@njit(cache=True)
def soc_apply(M, x):
    """Batched 4x4 products: (k,4,4) @ (k,4) -> (k,4)."""
    k = x.shape[0]
    out = np.empty((k, 4))
    for c in range(k):
        for i in range(4):
            out[c, i] = (M[c, i, 0] * x[c, 0] + M[c, i, 1] * x[c, 1] + M[c, i, 2] * x[c, 2]
                         + M[c, i, 3] * x[c, 3])
    return out


@njit(cache=True)
def soc_square(M):
    """Batched 4x4 squares M @ M, (k,4,4)."""
    k = M.shape[0]
    out = np.zeros((k, 4, 4))
    for c in range(k):
        for i in range(4):
            for j in range(4):
                out[c, i, j] = (M[c, i, 0] * M[c, 0, j] + M[c, i, 1] * M[c, 1, j] + M[c, i, 2] * M[c, 2, j]
                                + M[c, i, 3] * M[c, 3, j])
    return out


@njit(cache=True)
def jordan_product(u, v):
    """Jordan product of the cones, (k,4) x (k,4): (u'v, u0 v1 + v0 u1)."""
    k = u.shape[0]
    out = np.empty((k, 4))
    for c in range(k):
        out[c, 0] = u[c, 0] * v[c, 0] + u[c, 1] * v[c, 1] + u[c, 2] * v[c, 2] + u[c, 3] * v[c, 3]
        for i in range(1, 4):
            out[c, i] = u[c, 0] * v[c, i] + v[c, 0] * u[c, i]
    return out


@njit(cache=True)
def jordan_solve(lam, d):
    """w with lam o w = d on every cone (lam interior), (k,4)."""
    k = lam.shape[0]
    out = np.empty((k, 4))
    for c in range(k):
        l0 = lam[c, 0]
        rho = l0 * l0 - lam[c, 1] ** 2 - lam[c, 2] ** 2 - lam[c, 3] ** 2
        nu = lam[c, 1] * d[c, 1] + lam[c, 2] * d[c, 2] + lam[c, 3] * d[c, 3]
        w0 = (l0 * d[c, 0] - nu) / rho
        out[c, 0] = w0
        for i in range(1, 4):
            out[c, i] = (d[c, i] - w0 * lam[c, i]) / l0
    return out


@njit(cache=True)
def soc_min_eig(x):
    """Smallest Jordan eigenvalue x0 - ||x_1|| of the cones (k,4), the smallest over all (inf if k=0)."""
    m = np.inf
    for c in range(x.shape[0]):
        e = x[c, 0] - math.sqrt(x[c, 1] ** 2 + x[c, 2] ** 2 + x[c, 3] ** 2)
        if e < m:
            m = e
    return m


@njit(cache=True)
def nonneg_step(x, d):
    """Largest alpha in [0, inf) with x + alpha d >= 0 (x > 0)."""
    a = np.inf
    for i in range(x.shape[0]):
        if d[i] < 0.0:
            r = -x[i] / d[i]
            if r < a:
                a = r
    return a


@njit(cache=True)
def soc_step(x, d):
    """Largest alpha in [0, inf) with x + alpha d in every cone (x interior, (k,4))."""
    a_min = np.inf
    for c in range(x.shape[0]):
        x0, d0 = x[c, 0], d[c, 0]
        # f(alpha) = qa alpha^2 + 2 qb alpha + qc, the cone's (x+alpha d)' J (x+alpha d)
        qa = d0 * d0 - d[c, 1] ** 2 - d[c, 2] ** 2 - d[c, 3] ** 2
        qb = x0 * d0 - x[c, 1] * d[c, 1] - x[c, 2] * d[c, 2] - x[c, 3] * d[c, 3]
        qc = max(x0 * x0 - x[c, 1] ** 2 - x[c, 2] ** 2 - x[c, 3] ** 2, 0.0)
        a = np.inf
        if d0 < 0.0:
            a = -x0 / d0
        disc = qb * qb - qa * qc
        if disc >= 0.0:
            sq = math.sqrt(disc)
            qq = -(qb + sq) if qb >= 0.0 else -(qb - sq)
            r1 = qq / qa if qa != 0.0 else np.inf
            r2 = qc / qq if qq != 0.0 else np.inf
            if 0.0 <= r1 < a:
                a = r1
            if 0.0 <= r2 < a:
                a = r2
        if a < a_min:
            a_min = a
    return a_min


@njit(cache=True)
def ruiz(n, m, Ap, Ai, Aabs, cone_of, n_cones, iters):
    """Ruiz equilibration of |A| (CSC: Ap, Ai, Aabs): ``iters`` passes of D_j /= sqrt(max_i |E A D|_ij)
    and E_i /= sqrt(max over row i's cone of max_j |E A D|_ij) (one factor per cone: cone_of (m,)
    maps a row to its cone, n_cones cones), factors bounded to [1e-4, 1e4].  Returns (D (n,), E (m,))."""
    D = np.ones(n)
    E = np.ones(m)
    rn = np.empty(n_cones)
    for _ in range(iters):
        rn[:] = 0.0
        for j in range(n):
            cmax = 0.0
            for p in range(Ap[j], Ap[j + 1]):
                v = E[Ai[p]] * Aabs[p] * D[j]
                if v > cmax:
                    cmax = v
                c = cone_of[Ai[p]]
                if v > rn[c]:
                    rn[c] = v
            if cmax > 0.0:
                D[j] = min(max(D[j] / math.sqrt(cmax), 1e-4), 1e4)
        for i in range(m):
            r = rn[cone_of[i]]
            if r > 0.0:
                E[i] = min(max(E[i] / math.sqrt(r), 1e-4), 1e4)
    return D, E
