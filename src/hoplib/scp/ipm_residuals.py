"""The residuals and stopping measures of the hop interior-point method (:mod:`hoplib.scp.ipm`) in
one pass over the data, compiled with numba.

The method works on the equilibrated problem  min qs'x  s.t.  As x + s = bs  (As = E A D, qs = D q,
bs = E b) of the homogeneous embedding (x, s, z, tau, kappa); its stopping tests are made on the
unscaled point (D x / tau, s / (E tau), E z / tau).  :func:`embedding_residuals` returns the scaled
residuals the Newton step needs and every unscaled measure of the tests, so that an iteration makes
one pass over A instead of a dozen vector operations.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["embedding_residuals"]


@njit(cache=True)
def embedding_residuals(Ap, Ai, Ax, x, s, z, tau, kappa, qs, bs, D, E):
    """Residuals of the embedding at (x, s, z, tau, kappa) for As = (Ap, Ai, Ax) in CSC form:

    rx = As'z + qs tau (n,), rz = As x + s - bs tau (m,), and a vector ``m`` of measures:
    [0] rt = qs'x + bs'z + kappa; [1] q'xu (primal cost); [2] -b'zu (dual cost); [3], [4] the
    infinity norms of the unscaled primal and dual residuals rz / (E tau), rx / (D tau); [5] the
    objective error they allow, |rd'xu| + |rp'zu|; [6], [7], [8] the infinity norms of xu, su, zu;
    [9] b'y and [10] |y|_inf of y = E z; [11] |A'y|_inf = |rx - qs tau|_inf / D.
    (xu, su, zu: the unscaled point; q = qs / D and b = bs / E; one division per entry of D and E.)"""
    n = x.shape[0]
    m = s.shape[0]
    rx = np.empty(n)
    rz = np.empty(m)
    for i in range(m):
        rz[i] = s[i] - bs[i] * tau
    out = np.zeros(12)
    it = 1.0 / tau
    rt = kappa
    pc = 0.0
    res_d = 0.0
    err_d = 0.0
    nx = 0.0
    aty = 0.0
    for j in range(n):
        xj = x[j]
        acc = 0.0
        for p in range(Ap[j], Ap[j + 1]):
            r = Ai[p]
            acc += Ax[p] * z[r]
            rz[r] += Ax[p] * xj
        rx[j] = acc + qs[j] * tau
        rt += qs[j] * xj
        dj = D[j]
        idj = 1.0 / dj
        xu = dj * xj * it
        pc += qs[j] * idj * xu
        rd = rx[j] * idj * it
        res_d = max(res_d, abs(rd))
        err_d += rd * xu
        nx = max(nx, abs(xu))
        aty = max(aty, abs(acc * idj))
    dc = 0.0
    res_p = 0.0
    err_p = 0.0
    ns = 0.0
    nz = 0.0
    by = 0.0
    ny = 0.0
    for i in range(m):
        rt += bs[i] * z[i]
        ei = E[i]
        iei = 1.0 / ei
        y = ei * z[i]
        zu = y * it
        bu = bs[i] * iei
        dc -= bu * zu
        rp = rz[i] * iei * it
        res_p = max(res_p, abs(rp))
        err_p += rp * zu
        ns = max(ns, abs(s[i] * iei * it))
        nz = max(nz, abs(zu))
        by += bu * y
        ny = max(ny, abs(y))
    out[0] = rt
    out[1] = pc
    out[2] = dc
    out[3] = res_p
    out[4] = res_d
    out[5] = abs(err_d) + abs(err_p)
    out[6] = nx
    out[7] = ns
    out[8] = nz
    out[9] = by
    out[10] = ny
    out[11] = aty
    return rx, rz, out
