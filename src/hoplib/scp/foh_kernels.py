"""numba kernels of the first-order-hold discretization: the matrix exponential of the augmented
generator (scaled units, see :mod:`hoplib.scp.discretize`) and its powers, one interval at a time.

The generator is mostly zero (only the dynamics rows and the forcing chain carry entries), so every
product skips the zero entries of its left factor and runs over the nonzero columns of each row of
its right factor.  Skipping an exact zero product leaves a sum unchanged, so each product equals the
plain row-times-column loop with the inner index ascending, bit for bit; the series (Taylor terms,
scaling and squaring) is the one of :func:`hoplib.scp.discretize.expm_batch`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["expm_rows", "row_norm_max"]


@njit(cache=True)
def _pattern(B, cols, cnt):
    """Nonzero columns of every row of B (n,n) into cols (n,n) (first cnt[r] of row r)."""
    n = B.shape[0]
    for r in range(n):
        c = 0
        for j in range(n):
            if B[r, j] != 0.0:
                cols[r, c] = j
                c += 1
        cnt[r] = c


@njit(cache=True)
def _matmul(A, B, cols, cnt, C, rows):
    """C[:rows] = A[:rows] @ B (n,n), cols / cnt the pattern of B (:func:`_pattern`)."""
    n = B.shape[0]
    for i in range(rows):
        for j in range(n):
            C[i, j] = 0.0
        for k in range(n):
            a = A[i, k]
            if a != 0.0:
                for q in range(cnt[k]):
                    j = cols[k, q]
                    C[i, j] += a * B[k, j]


@njit(cache=True)
def _expm_one(X, terms, sq, E, T, T2, cols, cnt):
    """E = exp(X) (n,n): up to ``terms`` Taylor terms of X, then ``sq`` squarings (X already scaled).
    Term t = term t-1 times X over t, formed row by row; a row stops once its term is zero, or once
    its remaining terms sum below 2^-60 of each of its entries (rounding level)."""
    n = X.shape[0]
    _pattern(X, cols, cnt)
    nx = 0.0  # infinity norm of X: term t+1 <= term t * nx / (t+1), row by row
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += abs(X[i, j])
        nx = max(nx, acc)
    alive = np.ones(n, np.bool_)
    row = T2[0]
    for i in range(n):
        for j in range(n):
            E[i, j] = 1.0 if i == j else 0.0
            T[i, j] = E[i, j]
    for t in range(1, terms + 1):
        for i in range(n):
            if not alive[i]:
                continue
            for j in range(n):
                row[j] = 0.0
            for k in range(n):
                a = T[i, k]
                if a != 0.0:
                    for q in range(cnt[k]):
                        j = cols[k, q]
                        row[j] += a * X[k, j]
            nz = False
            big = False
            for j in range(n):
                v = row[j] / t
                T[i, j] = v
                E[i, j] += v
                nz = nz or v != 0.0
                big = big or abs(v) > abs(E[i, j]) * 2.0 ** -60
            # the rest of the row's series is below 2^-60 of each entry (the terms at least halve)
            alive[i] = nz and (t + 1 < 2.0 * nx or big)
    for _ in range(sq):
        _pattern(E, cols, cnt)
        _matmul(E, E, cols, cnt, T2, n)
        for i in range(n):
            for j in range(n):
                E[i, j] = T2[i, j]


@njit(cache=True)
def row_norm_max(M, s, d):
    """max over k and rows i < d of sum_{j < d} |M[k, i, j] s[k]|: the infinity norm of the leading
    d x d blocks of the stack M (N,n,n) scaled by the per-matrix factors s (N,)."""
    best = 0.0
    for k in range(M.shape[0]):
        for i in range(d):
            acc = 0.0
            for j in range(d):
                acc += abs(M[k, i, j] * s[k])
            best = max(best, acc)
    return best


@njit(cache=True)
def expm_rows(M, s, sq, terms, powers, out):
    """Rows 0..r-1 of exp(M[k] s[k])^p, p = 1..powers, for every k: out (N, powers, r, n).

    M (N,n,n) generators, s (N,) factors (each exponential is of (M[k] s[k]) / 2^sq, then squared
    ``sq`` times), ``terms`` Taylor terms.  Power p + 1 is power p times the exponential (row i of a
    product needs only row i of its left factor, so only the r rows kept are formed).
    """
    N, n = M.shape[0], M.shape[1]
    r = out.shape[2]
    X = np.empty((n, n))
    E = np.empty((n, n))
    T = np.empty((n, n))
    T2 = np.empty((n, n))
    P = np.empty((n, n))
    cols = np.empty((n, n), np.int64)
    cnt = np.empty(n, np.int64)
    scale = 2.0 ** sq
    for k in range(N):
        for i in range(n):
            for j in range(n):
                X[i, j] = M[k, i, j] * s[k] / scale
        _expm_one(X, terms, sq, E, T, T2, cols, cnt)
        for i in range(r):
            for j in range(n):
                out[k, 0, i, j] = E[i, j]
                P[i, j] = E[i, j]
        if powers > 1:
            _pattern(E, cols, cnt)
        for p in range(1, powers):
            _matmul(P, E, cols, cnt, T2, r)
            for i in range(r):
                for j in range(n):
                    P[i, j] = T2[i, j]
                    out[k, p, i, j] = T2[i, j]
