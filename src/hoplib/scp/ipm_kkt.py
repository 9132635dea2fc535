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
    """The pattern of K in elimination order and its symbolic factorization.

    perm (n+m,): K index (variables 0..n-1, rows n..n+m-1) of each elimination position; Kp, Ki:
    upper-triangular CSC pattern of the permuted K; src (nnz,): index into the value vector of
    :func:`hoplib.scp.ipm.kkt_values` for each stored entry; signs (n+m,): +1 variable, -1 row,
    in elimination order; parent, Lp: elimination tree and column pointers of L; Li, Rp, Rc, Rq: the
    pattern of L by columns and by rows (:func:`hoplib.scp.ipm_ldl.ldl_pattern`)."""

    n: int
    m: int
    perm: np.ndarray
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


def _pattern_key(A: sp.csc_matrix, m_zero: int, lay: Layout | None, m_interior: int) -> str:
    h = hashlib.blake2b(digest_size=16)
    sizes = (-1, -1) if lay is None else (lay.n, lay.p)
    for arr in (A.indptr, A.indices, np.array([m_zero, *sizes, m_interior, *A.shape])):
        h.update(np.ascontiguousarray(arr, np.int64).tobytes())
    return h.hexdigest()


def kkt_structure(A: sp.csc_matrix, m_zero: int, n_nonneg: int, n_soc: int, lay: Layout | None,
                  m_interior: int) -> KKTStructure:
    """The (cached) structure of K for the pattern of A.  Value vector layout (see
    :func:`hoplib.scp.ipm.kkt_values`): n variable diagonals, A's nnz entries (CSC order), m0
    zero-row diagonals, l nonnegative diagonals, 10 upper entries per cone."""
    key = _pattern_key(A, m_zero, lay, m_interior)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    n, m = A.shape[1], A.shape[0]
    N = n + m
    # K entries (row, col) in K index space, in value-vector order
    cols_a = np.repeat(np.arange(n), np.diff(A.indptr))
    rr = [np.arange(n), n + A.indices, n + np.arange(m_zero + n_nonneg)]
    cc = [np.arange(n), cols_a, n + np.arange(m_zero + n_nonneg)]
    c0 = n + m_zero + n_nonneg + 4 * np.arange(n_soc)
    iu, ju = np.triu_indices(4)
    rr.append((c0[:, None] + iu[None]).ravel())
    cc.append((c0[:, None] + ju[None]).ravel())
    r = np.concatenate(rr)
    c = np.concatenate(cc)
    inv = np.empty(N, np.int64)
    perm = stage_order(A, m_zero, lay, m_interior)
    inv[perm] = np.arange(N)
    pr, pc = inv[r], inv[c]
    lo, hi = np.minimum(pr, pc), np.maximum(pr, pc)
    M = sp.csc_matrix((np.arange(1, len(r) + 1, dtype=float), (lo, hi)), shape=(N, N))
    M.sort_indices()
    src = M.data.astype(np.int64) - 1
    signs = np.where(perm < n, 1.0, -1.0)
    Kp = M.indptr.astype(np.int64)
    Ki = M.indices.astype(np.int64)
    parent, Lp = ldl_symbolic(N, Kp, Ki)
    out = KKTStructure(n, m, perm, Kp, Ki, src, signs, parent, Lp, *ldl_pattern(N, Kp, Ki, parent, Lp))
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = out
    return out
