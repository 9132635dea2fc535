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

__all__ = ["ldl_symbolic", "ldl_pattern", "ldl_numeric", "ldl_numeric_static", "ldl_solve",
           "kkt_solve_refined", "kkt_solve_refined_pair", "kkt_values", "kkt_values_init"]


@njit(cache=True)
def _row_reach(j, Kp, Ki, parent, flag, out):
    """The columns i < j of the entries of row j of L: the reach of column j of K in the elimination
    tree, which it completes on the way (a node without a parent gets j), written to ``out``; returns
    their count.  flag: workspace (n,), flag[i] == j marks i as reached."""
    flag[j] = j
    c = 0
    for p in range(Kp[j], Kp[j + 1]):
        i = Ki[p]
        if i >= j:
            continue
        while flag[i] != j:
            if parent[i] == -1:
                parent[i] = j
            out[c] = i
            c += 1
            flag[i] = j
            i = parent[i]
    return c


@njit(cache=True)
def ldl_symbolic(n, Kp, Ki):
    """Elimination tree and column pointers of L for the upper-triangular pattern (Kp, Ki):
    returns (parent (n,), Lp (n+1,)); parent -1 at a root."""
    parent = -np.ones(n, np.int64)
    flag = -np.ones(n, np.int64)
    lnz = np.zeros(n, np.int64)
    cols = np.empty(n, np.int64)
    for j in range(n):
        for t in range(_row_reach(j, Kp, Ki, parent, flag, cols)):
            lnz[cols[t]] += 1
    Lp = np.zeros(n + 1, np.int64)
    for j in range(n):
        Lp[j + 1] = Lp[j] + lnz[j]
    return parent, Lp


@njit(cache=True)
def ldl_pattern(n, Kp, Ki, parent, Lp):
    """The whole pattern of L for the upper-triangular pattern (Kp, Ki) and its elimination tree:
    returns (Li (nnz,) row indices of L by columns, ascending within each column; Rp (n+1,), Rc, Rq
    (nnz,) the same entries by rows: for row j, the columns Rc[Rp[j]:Rp[j+1]] of its entries in
    ascending order and their positions Rq in Li).  With it the numeric factorization
    (:func:`ldl_numeric_static`) walks no elimination tree.  Rows are visited in order, so each
    column's rows come out ascending; the row form is the transpose of the column form (a counting
    sort), so each row's columns do too."""
    nnz = Lp[n]
    Li = np.empty(nnz, np.int32)
    flag = -np.ones(n, np.int64)
    fill = np.zeros(n, np.int64)
    rowcount = np.zeros(n + 1, np.int64)
    cols = np.empty(n, np.int64)
    tree = parent.copy()  # complete: the reach adds no parent
    for j in range(n):
        c = _row_reach(j, Kp, Ki, tree, flag, cols)
        for t in range(c):
            i = cols[t]
            Li[Lp[i] + fill[i]] = j
            fill[i] += 1
        rowcount[j + 1] = c
    Rp = np.cumsum(rowcount)
    Rc = np.empty(nnz, np.int32)
    Rq = np.empty(nnz, np.int64)
    nxt = Rp[:n].copy()
    for i in range(n):
        for q in range(Lp[i], Lp[i + 1]):
            j = Li[q]
            t = nxt[j]
            Rc[t] = i
            Rq[t] = q
            nxt[j] = t + 1
    return Li, Rp, Rc, Rq


@njit(cache=True)
def ldl_numeric_static(n, Kp, Ki, Kx, Lp, Li, Rp, Rc, Rq, signs, eps, delta):
    """L D L^T of K on the pattern of :func:`ldl_pattern` (the same arithmetic as
    :func:`ldl_numeric`, in another order of the updates: the same factor to rounding); returns
    (Lx, D, number of regularized pivots)."""
    Lx = np.empty(Lp[n])
    D = np.empty(n)
    y = np.zeros(n)
    n_reg = 0
    for j in range(n):
        dj = 0.0
        for p in range(Kp[j], Kp[j + 1]):
            i = Ki[p]
            if i == j:
                dj += Kx[p]
            elif i < j:
                y[i] += Kx[p]
        for t in range(Rp[j], Rp[j + 1]):
            i = Rc[t]
            q = Rq[t]
            yi = y[i]
            y[i] = 0.0
            for p in range(Lp[i], q):
                y[Li[p]] -= Lx[p] * yi
            lji = yi / D[i]
            dj -= yi * lji
            Lx[q] = lji
        if dj * signs[j] <= eps:
            dj = signs[j] * delta
            n_reg += 1
        D[j] = dj
    return Lx, D, n_reg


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
    _ldl_solve_inplace(n, Lp, Li, Lx, D, x)
    return x


@njit(cache=True)
def _ldl_solve_inplace(n, Lp, Li, Lx, D, x):
    """x <- (L D L^T)^{-1} x: the forward solve with the diagonal's division fused into it (x[j] is
    final once column j is done), then the backward solve."""
    for j in range(n):
        xj = x[j]
        for p in range(Lp[j], Lp[j + 1]):
            x[Li[p]] -= Lx[p] * xj
        x[j] = xj / D[j]
    for j in range(n - 1, -1, -1):
        acc = x[j]
        for p in range(Lp[j], Lp[j + 1]):
            acc -= Lx[p] * x[Li[p]]
        x[j] = acc


@njit(cache=True)
def _residual(cs, Ap, Arow, Ax, w2_l, W2, rhs, v, out):
    """out = rhs - K0 v for K0 = [[0, A'], [A, -W'W]] (zero rows: 0 block), v, rhs and out (n+m,) in
    the order of the refined solves (:func:`kkt_solve_refined`; Arow: the positions of A's rows);
    returns |out|_inf."""
    ipos, _, _, _, _, lpos, qpos = cs
    for i in range(out.shape[0]):
        out[i] = rhs[i]
    for j in range(ipos.shape[0]):
        pj = ipos[j]
        acc = 0.0
        vj = v[pj]
        for p in range(Ap[j], Ap[j + 1]):
            r = Arow[p]
            acc += Ax[p] * v[r]
            out[r] -= Ax[p] * vj
        out[pj] -= acc
    for i in range(lpos.shape[0]):
        out[lpos[i]] += w2_l[i] * v[lpos[i]]
    for c in range(W2.shape[0]):
        p0, p1, p2, p3 = qpos[c, 0], qpos[c, 1], qpos[c, 2], qpos[c, 3]
        for i in range(4):
            out[qpos[c, i]] += (W2[c, i, 0] * v[p0] + W2[c, i, 1] * v[p1] + W2[c, i, 2] * v[p2]
                                + W2[c, i, 3] * v[p3])
    e = 0.0
    for i in range(out.shape[0]):
        e = max(e, abs(out[i]))
    return e


@njit(cache=True)
def _condense_rhs(nr, cs, res, work):
    """work (nr,) <- the right-hand side of the factored system for the residual res (n+m,) of K0 in
    the order of the refined solves (:mod:`hoplib.scp.ipm_kkt`, condensing): res at the factored
    positions, plus a_i res_i / h_i on the variables of every condensed row i (position nr + i).
    cs = (ipos, Cp, Cj, Cx, hc, lpos, qpos): positions of the variables, the condensed rows' entries
    by rows (columns, values), their h = w^2 + delta, the positions of the nonnegative and cone
    rows."""
    ipos, Cp, Cj, Cx, hc, _, _ = cs
    for i in range(nr):
        work[i] = res[i]
    for c in range(hc.shape[0]):
        f = res[nr + c] / hc[c]
        for p in range(Cp[c], Cp[c + 1]):
            work[ipos[Cj[p]]] += Cx[p] * f


@njit(cache=True)
def _expand(nr, cs, work, res, sol, trial):
    """trial <- sol + the solution of K for the residual res, from the factored system's solution
    work (see :func:`_condense_rhs`): dz_i = (a_i'dx - res_i) / h_i on the condensed rows."""
    ipos, Cp, Cj, Cx, hc, _, _ = cs
    for i in range(nr):
        trial[i] = sol[i] + work[i]
    for c in range(hc.shape[0]):
        acc = -res[nr + c]
        for p in range(Cp[c], Cp[c + 1]):
            acc += Cx[p] * work[ipos[Cj[p]]]
        trial[nr + c] = sol[nr + c] + acc / hc[c]


@njit(cache=True)
def _permuted(order, v):
    """v in the order of the refined solves."""
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = v[order[i]]
    return out


@njit(cache=True)
def _natural(order, v):
    """v back in K's natural order."""
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[order[i]] = v[i]
    return out


@njit(cache=True)
def kkt_solve_refined(Lp, Li, Lx, D, order, cs, Ap, Arow, Ax, w2_l, W2, rhs, max_steps, rel_tol):
    """Solve K0 v = rhs (K0 of :func:`_residual`; rhs and v in K's natural order) with the factor
    L D L' of the regularized K, condensed, and iterative refinement against K0: at most
    ``max_steps`` refinement passes, stopping at a residual of rel_tol (1 + |rhs|_inf) or when a pass
    gains less than a factor 2 (a pass that gains nothing is not taken).  The vectors of the passes
    are in the order ``order`` (:class:`hoplib.scp.ipm_kkt.KKTStructure`: the elimination order, then
    the condensed rows; cs of :func:`_condense_rhs`).  Returns (v, residual inf-norm, triangular
    solves made)."""
    N = rhs.shape[0]
    nr = Lp.shape[0] - 1
    b = _permuted(order, rhs)
    norm = 0.0
    for i in range(N):
        norm = max(norm, abs(b[i]))
    sol = np.zeros(N)
    res = b.copy()
    work = np.empty(nr)
    trial = np.empty(N)
    kv = np.empty(N)
    best = np.inf
    passes = 0
    for _ in range(max_steps + 1):
        passes += 1
        _condense_rhs(nr, cs, res, work)
        _ldl_solve_inplace(nr, Lp, Li, Lx, D, work)
        _expand(nr, cs, work, res, sol, trial)
        e = _residual(cs, Ap, Arow, Ax, w2_l, W2, b, trial, kv)
        if e >= best:
            break
        improved = e < 0.5 * best
        sol, trial = trial, sol
        res, kv = kv, res
        best = e
        if e <= rel_tol * (1.0 + norm) or not improved:
            break
    return _natural(order, sol), best, passes


@njit(cache=True)
def _ldl_solve_pair(n, Lp, Li, Lx, D, x, y):
    """x <- (L D L^T)^{-1} x and y <- (L D L^T)^{-1} y in one traversal of L (the same arithmetic as
    :func:`ldl_solve` on each)."""
    for j in range(n):
        xj = x[j]
        yj = y[j]
        for p in range(Lp[j], Lp[j + 1]):
            li = Li[p]
            lx = Lx[p]
            x[li] -= lx * xj
            y[li] -= lx * yj
        x[j] = xj / D[j]
        y[j] = yj / D[j]
    for j in range(n - 1, -1, -1):
        ax = x[j]
        ay = y[j]
        for p in range(Lp[j], Lp[j + 1]):
            li = Li[p]
            lx = Lx[p]
            ax -= lx * x[li]
            ay -= lx * y[li]
        x[j] = ax
        y[j] = ay


@njit(cache=True)
def kkt_solve_refined_pair(Lp, Li, Lx, D, order, cs, Ap, Arow, Ax, w2_l, W2, rhs1, rhs2, max_steps, rel_tol):
    """:func:`kkt_solve_refined` of two right-hand sides with the same arithmetic on each (the same
    solutions, residuals and passes), their triangular solves sharing one traversal of L while both
    are still being refined.  Returns (v1, v2, triangular solves made, summed over the two)."""
    N = rhs1.shape[0]
    nr = Lp.shape[0] - 1
    b1, b2 = _permuted(order, rhs1), _permuted(order, rhs2)
    norm1 = 0.0
    norm2 = 0.0
    for i in range(N):
        norm1 = max(norm1, abs(b1[i]))
        norm2 = max(norm2, abs(b2[i]))
    sol1, sol2 = np.zeros(N), np.zeros(N)
    res1, res2 = b1.copy(), b2.copy()
    w1, w2 = np.empty(nr), np.empty(nr)
    trial1, trial2 = np.empty(N), np.empty(N)
    kv1, kv2 = np.empty(N), np.empty(N)
    best1 = best2 = np.inf
    on1 = on2 = True
    passes = 0
    for _ in range(max_steps + 1):
        if not (on1 or on2):
            break
        if on1:
            _condense_rhs(nr, cs, res1, w1)
        if on2:
            _condense_rhs(nr, cs, res2, w2)
        if on1 and on2:
            _ldl_solve_pair(nr, Lp, Li, Lx, D, w1, w2)
            passes += 2
        elif on1:
            _ldl_solve_inplace(nr, Lp, Li, Lx, D, w1)
            passes += 1
        else:
            _ldl_solve_inplace(nr, Lp, Li, Lx, D, w2)
            passes += 1
        if on1:
            _expand(nr, cs, w1, res1, sol1, trial1)
            e = _residual(cs, Ap, Arow, Ax, w2_l, W2, b1, trial1, kv1)
            on1 = e < best1
            if on1:
                on1 = e < 0.5 * best1 and e > rel_tol * (1.0 + norm1)
                sol1, trial1 = trial1, sol1
                res1, kv1 = kv1, res1
                best1 = e
        if on2:
            _expand(nr, cs, w2, res2, sol2, trial2)
            e = _residual(cs, Ap, Arow, Ax, w2_l, W2, b2, trial2, kv2)
            on2 = e < best2
            if on2:
                on2 = e < 0.5 * best2 and e > rel_tol * (1.0 + norm2)
                sol2, trial2 = trial2, sol2
                res2, kv2 = kv2, res2
                best2 = e
    return _natural(order, sol1), _natural(order, sol2), passes


@njit(cache=True)
def kkt_values(vals, Kx, dyn, src, n, nnz, m0, w2_l, W2, reg, cl, ct_dst, ct_row, ct_a, ct_b, Ax):
    """The stored entries Kx of K (:class:`hoplib.scp.ipm_kkt.KKTStructure`) at the scaling (w2_l
    (l,), W2 (k,4,4)) and static regularization reg, written in place at the positions dyn (those of
    the entries that are not A's: A's entries stay from the first call, :func:`kkt_values_init`), and
    hc (nc,) = w^2 + reg of the condensed rows (cl: their indices among the nonnegative rows), returned.
    vals: workspace for the value vector (n variable diagonals, A's nnz entries (CSC order; left as they
    are), m0 zero-row diagonals, l nonnegative diagonals, 10 upper entries per cone, one 0);
    Kx[dyn] = vals[src[dyn]], plus the condensed rows' terms Ax[ct_a] Ax[ct_b] / hc[ct_row] at ct_dst
    (all among dyn: entries between variables)."""
    n_l = w2_l.shape[0]
    for j in range(n):
        vals[j] = reg
    o = n + nnz
    for i in range(m0):
        vals[o + i] = -reg
    o += m0
    for i in range(n_l):
        vals[o + i] = -(w2_l[i] + reg)
    o += n_l
    for c in range(W2.shape[0]):
        for i in range(4):
            vals[o] = -(W2[c, i, i] + reg)
            o += 1
            for j in range(i + 1, 4):
                vals[o] = -W2[c, i, j]
                o += 1
    vals[o] = 0.0
    for t in range(dyn.shape[0]):
        p = dyn[t]
        Kx[p] = vals[src[p]]
    hc = np.empty(cl.shape[0])
    for c in range(cl.shape[0]):
        hc[c] = w2_l[cl[c]] + reg
    for t in range(ct_dst.shape[0]):
        Kx[ct_dst[t]] += Ax[ct_a[t]] * Ax[ct_b[t]] / hc[ct_row[t]]
    return hc


@njit(cache=True)
def kkt_values_init(vals, src, n, Ax):
    """The workspace of :func:`kkt_values` with A's entries Ax in place (vals[n:n+nnz]), the stored
    entries Kx of K with A's entries at theirs (the others are written by :func:`kkt_values`), and
    dyn, the positions of those others (the entries whose src is not among A's)."""
    nnz = Ax.shape[0]
    for p in range(nnz):
        vals[n + p] = Ax[p]
    Kx = np.zeros(src.shape[0])
    c = 0
    for t in range(src.shape[0]):
        if n <= src[t] < n + nnz:
            Kx[t] = vals[src[t]]
        else:
            c += 1
    dyn = np.empty(c, np.int64)
    c = 0
    for t in range(src.shape[0]):
        if not (n <= src[t] < n + nnz):
            dyn[c] = t
            c += 1
    return Kx, dyn
