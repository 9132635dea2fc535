"""Sparse LDL^T of the quasi-definite Newton system of :mod:`hoplib.scp.ipm`, compiled with numba.

The matrix is given by its upper triangle (diagonal included) in compressed-column form, already in
the elimination order (the stage order of :mod:`hoplib.scp.ipm_kkt`).  The symbolic step (elimination
tree, column counts of L) depends on the pattern only and is done once per pattern; the numeric step
is the up-looking row-by-row factorization (Davis, *Direct Methods for Sparse Linear Systems*, 2006,
Ch. 4).  Quasi-definite: every pivot has a known sign (+1 for a variable, -1 for a constraint row);
a pivot of the wrong sign or smaller than ``eps`` in magnitude is replaced by ``sign * delta``
(dynamic regularization), and the count of replaced pivots is returned.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["ldl_symbolic", "ldl_numeric", "ldl_solve"]


@njit(cache=True)
def ldl_symbolic(n, Kp, Ki):
    """Elimination tree and column pointers of L for the upper-triangular pattern (Kp, Ki):
    returns (parent (n,), Lp (n+1,)); parent -1 at a root."""
    parent = -np.ones(n, np.int64)
    flag = -np.ones(n, np.int64)
    lnz = np.zeros(n, np.int64)
    for j in range(n):
        flag[j] = j
        for p in range(Kp[j], Kp[j + 1]):
            i = Ki[p]
            if i >= j:
                continue
            while flag[i] != j:
                if parent[i] == -1:
                    parent[i] = j
                lnz[i] += 1
                flag[i] = j
                i = parent[i]
    Lp = np.zeros(n + 1, np.int64)
    for j in range(n):
        Lp[j + 1] = Lp[j] + lnz[j]
    return parent, Lp


@njit(cache=True)
def ldl_numeric(n, Kp, Ki, Kx, parent, Lp, signs, eps, delta):
    """L (strictly lower, by columns: Li rows, Lx values over Lp) and D of K = L D L^T; returns
    (Li, Lx, D, number of regularized pivots)."""
    nnz = Lp[n]
    Li = np.empty(nnz, np.int64)
    Lx = np.empty(nnz)
    D = np.empty(n)
    y = np.zeros(n)
    flag = -np.ones(n, np.int64)
    fill = np.zeros(n, np.int64)
    stack = np.empty(n, np.int64)
    path = np.empty(n, np.int64)
    n_reg = 0
    for j in range(n):
        top = n
        flag[j] = j
        dj = 0.0
        for p in range(Kp[j], Kp[j + 1]):
            i = Ki[p]
            if i == j:
                dj += Kx[p]
                continue
            if i > j:
                continue
            y[i] += Kx[p]
            ln = 0
            while flag[i] != j:
                path[ln] = i
                ln += 1
                flag[i] = j
                i = parent[i]
            while ln > 0:
                ln -= 1
                top -= 1
                stack[top] = path[ln]
        for t in range(top, n):
            i = stack[t]
            yi = y[i]
            y[i] = 0.0
            p0 = Lp[i]
            for p in range(p0, p0 + fill[i]):
                y[Li[p]] -= Lx[p] * yi
            lji = yi / D[i]
            dj -= yi * lji
            q = p0 + fill[i]
            Li[q] = j
            Lx[q] = lji
            fill[i] += 1
        if dj * signs[j] <= eps:
            dj = signs[j] * delta
            n_reg += 1
        D[j] = dj
    return Li, Lx, D, n_reg


@njit(cache=True)
def ldl_solve(n, Lp, Li, Lx, D, b):
    """x with L D L^T x = b (all in the elimination order)."""
    x = b.copy()
    for j in range(n):
        xj = x[j]
        for p in range(Lp[j], Lp[j + 1]):
            x[Li[p]] -= Lx[p] * xj
    for j in range(n):
        x[j] /= D[j]
    for j in range(n - 1, -1, -1):
        acc = x[j]
        for p in range(Lp[j], Lp[j + 1]):
            acc -= Lx[p] * x[Li[p]]
        x[j] = acc
    return x
