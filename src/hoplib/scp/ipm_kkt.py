"""The Newton system of the hop interior-point method, ordered stage by stage.

For the conic problem A x + s = b (rows: m0 zero, l nonnegative, k SOC(4)) the system is

    K = [ delta I      A^T             ]
        [ A        -(W^T W + delta I) ]

with W the Nesterov–Todd scaling of the inequality rows (diagonal on the nonnegative rows, a 4x4
block per cone; W^T W = 0 on the zero rows) and delta the static regularization.  Its size is n + m
(variables, then rows).

Elimination order (the structure of the hop, :class:`hoplib.scp.families.Layout`): every variable
and every row gets the stage of the node it belongs to (a row: the first node among its variables;
an interval's nu and t and a clearance point's slack: the interval's, or node's, stage).  Within a
stage: first the rows that touch only per-interval variables, then those variables (nu, t, slacks),
then the inequality rows that touch node variables, then the node variables (r, v, u, sigma, z),
then the equality rows.  A variable is eliminated after its inequality rows, so that its pivot holds
their A' W^-2 A rather than the regularization alone.  Every row of the hop couples at most two
neighbouring nodes, so the factor fills only within neighbouring stages: the cost of a factorization
grows linearly with N.  The ordering and the symbolic factorization depend on the pattern only;
:func:`kkt_structure` caches them per pattern (the same for every SCP iteration of a hop with the
same active clearance points).

Condensing: a nonnegative row with one or two entries (a variable bound, a slack row such as
-s <= v <= s, a clearance slack s >= 0) has a diagonal block -(w_i^2 + delta) in K, so it is
eliminated before the factorization: dz_i = (a_i'dx - r_i) / (w_i^2 + delta) adds a_i a_i' /
(w_i^2 + delta) to the variables' block (a 1x1 or 2x2 term, no fill that its row pivot would not
have made) and a_i r_i / (w_i^2 + delta) to their right-hand side, and dz_i is recovered after the
solve (:func:`hoplib.scp.ipm_ldl.condensed_solve`).  The factored system is smaller by those rows
(on the hop's subproblems about half of the rows, a quarter of K), the same in exact arithmetic.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import scipy.sparse as sp

from hoplib.scp.families import Layout
from hoplib.scp.ipm_ldl import ldl_pattern, ldl_symbolic

__all__ = ["KKTStructure", "kkt_structure", "stage_order"]

_CACHE: dict[str, KKTStructure] = {}
_CACHE_MAX = 16


@dataclasses.dataclass
class KKTStructure:
    """The pattern of the factored K (the rows condensed out) in elimination order and its symbolic
    factorization.

    perm (nr,): K index (variables 0..n-1, rows n..n+m-1) of each elimination position (nr = n + m
    less the condensed rows); ipos (n,): elimination position of each variable; Kp, Ki:
    upper-triangular CSC pattern of the permuted K; src (nnz,): index into the value vector of
    :func:`hoplib.scp.ipm_ldl.kkt_values` for each stored entry (its last slot holds 0, the start of
    a condensed 2x2 term between two variables); signs (nr,): +1 variable, -1 row, in elimination
    order; parent, Lp: elimination tree and column pointers of L; Li, Rp, Rc, Rq: the pattern of L by
    columns and by rows (:func:`hoplib.scp.ipm_ldl.ldl_pattern`).  Condensed rows (see the module
    doc): crow (nc,) their indices among the rows, in increasing order; Cp (nc+1,), Cj, Cq: their
    entries by rows (column, index into A's data); ct_dst, ct_row, ct_a, ct_b: the terms they add to
    the stored entries of K, Kx[ct_dst] += Ax[ct_a] Ax[ct_b] / h[ct_row] (h: their w^2 + delta).
    The refined solves keep their vectors in the order ``order`` (n+m,): perm, then the condensed rows;
    Arow (nnz,): the position in it of the row of each entry of A (CSC order); lpos (l,), qpos (k, 4):
    those of the nonnegative and the cone rows."""

    n: int
    m: int
    perm: np.ndarray
    ipos: np.ndarray
    Kp: np.ndarray
    Ki: np.ndarray
    src: np.ndarray
    signs: np.ndarray
    parent: np.ndarray
    Lp: np.ndarray
    Li: np.ndarray
    Rp: np.ndarray
    Rc: np.ndarray
    Rq: np.ndarray
    crow: np.ndarray
    Cp: np.ndarray
    Cj: np.ndarray
    Cq: np.ndarray
    ct_dst: np.ndarray
    ct_row: np.ndarray
    ct_a: np.ndarray
    ct_b: np.ndarray
    order: np.ndarray
    Arow: np.ndarray
    lpos: np.ndarray
    qpos: np.ndarray

    @property
    def nnz_l(self) -> int:
        """Stored entries of L (strictly lower triangle)."""
        return int(self.Lp[-1])


def _variable_stages(lay: Layout, m_interior: int) -> tuple[np.ndarray, np.ndarray]:
    """(stage, node?) of every variable of the layout; m_interior: interior clearance points per
    interval (slack p >= N+1 belongs to interval (p - N - 1) // m_interior)."""
    n1 = lay.n + 1
    stage = np.empty(lay.size, np.int64)
    node = np.zeros(lay.size, bool)
    k1 = np.arange(n1)
    for off in (lay.oR, lay.oV, lay.oU):
        stage[off:off + 3 * n1] = np.repeat(k1, 3)
        node[off:off + 3 * n1] = True
    for off in (lay.oS, lay.oZ):
        stage[off:off + n1] = k1
        node[off:off + n1] = True
    kn = np.repeat(np.arange(lay.n), 6)
    stage[lay.oNU:lay.oNU + 6 * lay.n] = kn
    stage[lay.oT:lay.oT + 6 * lay.n] = kn
    p = np.arange(lay.p)
    sp_stage = np.where(p < n1, p, (p - n1) // max(m_interior, 1))
    stage[lay.oSL:lay.oSL + lay.p] = np.minimum(sp_stage, lay.n)
    return stage, node


def stage_order(A: sp.csc_matrix, m_zero: int, lay: Layout | None, m_interior: int) -> np.ndarray:
    """Elimination order of K (see the module doc): K indices, variables 0..n-1 then rows n..n+m-1.
    Without a hop layout of A's size: the inequality rows, the variables, the equality rows."""
    n, m = A.shape[1], A.shape[0]
    if lay is None or lay.size != n:
        # not a hop layout: inequality rows, then variables, then equality rows
        cls = np.concatenate([np.ones(n, np.int64), np.where(np.arange(m) < m_zero, 2, 0)])
        return np.lexsort((np.arange(n + m), cls))
    vstage, vnode = _variable_stages(lay, m_interior)
    R = A.tocsr()
    rows = np.repeat(np.arange(m), np.diff(R.indptr))
    cols = R.indices
    big = np.iinfo(np.int64).max
    on = vnode[cols]
    rnode = np.zeros(m, bool)
    rnode[rows[on]] = True
    rstage = np.full(m, big, np.int64)
    np.minimum.at(rstage, rows[on], vstage[cols[on]])
    other = np.full(m, big, np.int64)
    np.minimum.at(other, rows, vstage[cols])
    rstage = np.where(rnode, rstage, other)
    rstage[rstage == big] = 0
    # class within a stage: 0 rows touching only per-interval variables, 1 per-interval variables,
    # 2 inequality rows on node variables, 3 node variables, 4 equality rows on node variables
    vcls = np.where(vnode, 3, 1)
    rcls = np.where(~rnode, 0, np.where(np.arange(m) < m_zero, 4, 2))
    stage = np.concatenate([vstage, rstage])
    cls = np.concatenate([vcls, rcls])
    return np.lexsort((np.arange(n + m), cls, stage))


def _pattern_key(A: sp.csc_matrix, m_zero: int, lay: Layout | None, m_interior: int, condense: bool) -> str:
    h = hashlib.blake2b(digest_size=16)
    sizes = (-1, -1) if lay is None else (lay.n, lay.p)
    for arr in (A.indptr, A.indices, np.array([m_zero, *sizes, m_interior, *A.shape, int(condense)])):
        h.update(np.ascontiguousarray(arr, np.int64).tobytes())
    return h.hexdigest()


def _condensed_rows(A: sp.csc_matrix, m_zero: int, n_nonneg: int, condense: bool) -> tuple:
    """The nonnegative rows of at most two entries (none unless condense): (mask (m,), crow, Cp, Cj,
    Cq) as in :class:`KKTStructure`."""
    m = A.shape[0]
    count = np.bincount(A.indices, minlength=m)
    mask = np.zeros(m, bool)
    if condense:
        mask[m_zero:m_zero + n_nonneg] = count[m_zero:m_zero + n_nonneg] <= 2
    crow = np.flatnonzero(mask)
    cols_a = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
    q = np.flatnonzero(mask[A.indices])
    q = q[np.argsort(A.indices[q], kind="stable")]  # by row, columns ascending within a row
    Cp = np.zeros(len(crow) + 1, np.int64)
    Cp[1:] = np.cumsum(count[crow])
    return mask, crow, Cp, cols_a[q].astype(np.int64), q.astype(np.int64)


def _condensed_terms(n: int, crow: np.ndarray, Cp: np.ndarray, Cj: np.ndarray, Cq: np.ndarray) -> tuple:
    """The terms a_i a_i' / h_i of the condensed rows: (pairs (P, 2) the distinct variable pairs
    j1 < j2 that they couple; terms (T, 5): destination (variable j of a diagonal, or n + P-index of
    a pair), condensed row, the two indices into A's data)."""
    nc = len(crow)
    rows = np.repeat(np.arange(nc), np.diff(Cp))
    diag = np.stack([Cj, rows, Cq, Cq], axis=1)
    two = np.flatnonzero(np.diff(Cp) == 2)
    if len(two) == 0:
        return np.zeros((0, 2), np.int64), diag.astype(np.int64)
    p1 = Cp[two]
    # the distinct pairs in lexicographic order, by the key j1 n + j2 (a sort of integers, not of rows)
    keys, inv = np.unique(Cj[p1].astype(np.int64) * n + Cj[p1 + 1], return_inverse=True)
    pairs = np.stack([keys // n, keys % n], axis=1)
    off = np.stack([n + inv.reshape(-1), two, Cq[p1], Cq[p1 + 1]], axis=1)
    return pairs, np.concatenate([diag, off.reshape(-1, 4)]).astype(np.int64)


def kkt_structure(A: sp.csc_matrix, m_zero: int, n_nonneg: int, n_soc: int, lay: Layout | None,
                  m_interior: int, condense: bool = True) -> KKTStructure:
    """The (cached) structure of K for the pattern of A, its short nonnegative rows condensed out
    unless not condense.  Value vector layout (see :func:`hoplib.scp.ipm_ldl.kkt_values`): n
    variable diagonals, A's nnz entries (CSC order), m0 zero-row diagonals, l nonnegative diagonals,
    10 upper entries per cone, one 0."""
    key = _pattern_key(A, m_zero, lay, m_interior, condense)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    n, m = A.shape[1], A.shape[0]
    mask, crow, Cp, Cj, Cq = _condensed_rows(A, m_zero, n_nonneg, condense)
    pairs, terms = _condensed_terms(n, crow, Cp, Cj, Cq)
    # K entries (row, col) in K index space, tagged by their value-vector index; the pairs after
    cols_a = np.repeat(np.arange(n), np.diff(A.indptr))
    rr = [np.arange(n), n + A.indices, n + np.arange(m_zero + n_nonneg)]
    cc = [np.arange(n), cols_a, n + np.arange(m_zero + n_nonneg)]
    c0 = n + m_zero + n_nonneg + 4 * np.arange(n_soc)
    iu, ju = np.triu_indices(4)
    rr.append((c0[:, None] + iu[None]).ravel())
    cc.append((c0[:, None] + ju[None]).ravel())
    r, c = np.concatenate(rr), np.concatenate(cc)
    n_vals = len(r)
    keep = ~(mask[np.maximum(r - n, 0)] & (r >= n)) & ~(mask[np.maximum(c - n, 0)] & (c >= n))
    tag = np.concatenate([np.flatnonzero(keep), n_vals + np.arange(len(pairs))])
    r = np.concatenate([r[keep], pairs[:, 0]])
    c = np.concatenate([c[keep], pairs[:, 1]])
    perm = stage_order(A, m_zero, lay, m_interior)
    perm = perm[~((perm >= n) & mask[np.maximum(perm - n, 0)])]
    N = len(perm)
    inv = np.full(n + m, -1, np.int64)
    inv[perm] = np.arange(N)
    pr, pc = inv[r], inv[c]
    M = sp.csc_matrix((tag + 1.0, (np.minimum(pr, pc), np.maximum(pr, pc))), shape=(N, N))
    M.sort_indices()
    order = M.data.astype(np.int64) - 1
    src = np.minimum(order, n_vals)
    pos = np.empty(n_vals + len(pairs), np.int64)
    pos[order] = np.arange(len(order))
    dst = pos[np.where(terms[:, 0] < n, terms[:, 0], n_vals + terms[:, 0] - n)]
    signs = np.where(perm < n, 1.0, -1.0)
    Kp, Ki = M.indptr.astype(np.int64), M.indices.astype(np.int64)
    parent, Lp = ldl_symbolic(N, Kp, Ki)
    order = np.concatenate([perm, n + crow])
    at = np.empty(n + m, np.int64)
    at[order] = np.arange(n + m)
    rows = at[n:]
    lpos, qpos = rows[m_zero:m_zero + n_nonneg].copy(), rows[m_zero + n_nonneg:].reshape(n_soc, 4).copy()
    out = KKTStructure(n, m, perm, inv[:n].copy(), Kp, Ki, src, signs, parent, Lp,
                       *ldl_pattern(N, Kp, Ki, parent, Lp), crow, Cp, Cj, Cq, dst, terms[:, 1].copy(),
                       terms[:, 2].copy(), terms[:, 3].copy(), order, rows[A.indices], lpos, qpos)
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = out
    return out
