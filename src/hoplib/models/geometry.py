"""Surface geometry of the polyhedral body: signed clearance, nearest facet, point-in-body.

Signed clearance phi(p) (paper Sec. III-A) is the exact Euclidean distance, km, from p to the
closed triangulated surface, positive outside and negative inside.  The sign comes from the
angle-weighted pseudo-normal of the closest feature (face interior, edge or vertex;
Baerentzen & Aanaes, IEEE TVCG 11(3), 2005), which is correct arbitrarily close to edges and
vertices of a closed, consistently oriented 2-manifold.

The nearest facet (paper Sec. III-B half-spaces, Sec. IV-D audit) is the facet holding the
closest surface point; exact ties go to the lowest facet index.

Acceleration: a bounding-volume hierarchy (BVH) over the triangles with AABB pruning, plus a
coarse uniform grid storing, at every cell centre c, the exact signed distance d_c and the
nearest facet.  That facet is tested first, so the BVH search starts with a radius of at most
|d_c| + |p - c|; and because phi is 1-Lipschitz, |phi(p)| >= |d_c| - |p - c| with the sign of d_c
when positive, which lets the audit kernel skip far points without any triangle test.

Everything is exposed as numba kernels so that other ``@njit`` code can call them through
:class:`SurfaceIndex` (``kernel(*kernel_args, x, y, z)``).
"""

from __future__ import annotations

import hashlib
import weakref
from collections import OrderedDict

import numpy as np
from numba import njit, prange

from hoplib.models.body import Shape

__all__ = [
    "SurfaceIndex",
    "surface_index",
    "signed_clearance",
    "nearest_facet",
    "contains",
    "closest_points",
    "project_site",
]

_LEAF_SIZE = 4
_STACK = 96
_TIE_REL = 1e-12  # relative tolerance on squared distance for "tie -> lowest facet index"


# ---------------------------------------------------------------------------------------------
# numba kernels (plain floats / arrays)
# ---------------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _closest_on_triangle(px, py, pz, A, B, C, t):
    """Closest point q on triangle t, corners (A[t], B[t], C[t]), to p.

    Ericson, Real-Time Collision Detection (2005), Sec. 5.1.5.

    Returns (qx, qy, qz, region) with region 0 = interior, 1/2/3 = vertex a/b/c,
    4/5/6 = edge ab/bc/ca.
    """
    a0, a1, a2 = A[t, 0], A[t, 1], A[t, 2]
    b0, b1, b2 = B[t, 0], B[t, 1], B[t, 2]
    c0, c1, c2 = C[t, 0], C[t, 1], C[t, 2]
    abx = b0 - a0
    aby = b1 - a1
    abz = b2 - a2
    acx = c0 - a0
    acy = c1 - a1
    acz = c2 - a2
    apx = px - a0
    apy = py - a1
    apz = pz - a2
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return a0, a1, a2, 1
    bpx = px - b0
    bpy = py - b1
    bpz = pz - b2
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return b0, b1, b2, 2
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return a0 + v * abx, a1 + v * aby, a2 + v * abz, 4
    cpx = px - c0
    cpy = py - c1
    cpz = pz - c2
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return c0, c1, c2, 3
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return a0 + w * acx, a1 + w * acy, a2 + w * acz, 6
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return b0 + w * (c0 - b0), b1 + w * (c1 - b1), b2 + w * (c2 - b2), 5
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return (a0 + abx * v + acx * w, a1 + aby * v + acy * w, a2 + abz * v + acz * w, 0)


@njit(cache=True, inline="always")
def _aabb_d2(lo, hi, i, px, py, pz):
    """Squared distance, km^2, from p to the box of node i (0 inside)."""
    d = max(lo[i, 0] - px, 0.0, px - hi[i, 0])
    d2 = d * d
    d = max(lo[i, 1] - py, 0.0, py - hi[i, 1])
    d2 += d * d
    d = max(lo[i, 2] - pz, 0.0, pz - hi[i, 2])
    return d2 + d * d


@njit(cache=True)
def _bvh_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn, px, py, pz, r2, t0):
    """Exact closest facet within squared radius r2 (km^2), seeded with candidate triangle t0
    (BVH order, -1 for none).

    Returns (d2, facet index (original numbering, -1 if none within r2), sign +1/-1).
    """
    best_d2 = r2
    best_i = -1
    best_t = -1
    best_qx = 0.0
    best_qy = 0.0
    best_qz = 0.0
    best_reg = 0
    if t0 >= 0:
        qx, qy, qz, reg = _closest_on_triangle(px, py, pz, A, B, C, t0)
        d2 = (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2
        if d2 <= best_d2:
            best_d2 = d2
            best_i = orig[t0]
            best_t = t0
            best_qx = qx
            best_qy = qy
            best_qz = qz
            best_reg = reg
    stack = np.empty(_STACK, np.int64)
    dstack = np.empty(_STACK)  # the box distance of each pushed node (computed once)
    sp = 0
    d_root = _aabb_d2(lo, hi, 0, px, py, pz)
    if d_root <= best_d2 * (1.0 + _TIE_REL):
        stack[0] = 0
        dstack[0] = d_root
        sp = 1
    while sp > 0:
        sp -= 1
        nd = stack[sp]
        if dstack[sp] > best_d2 * (1.0 + _TIE_REL):
            continue
        if left[nd] < 0:
            s = start[nd]
            for t in range(s, s + count[nd]):
                qx, qy, qz, reg = _closest_on_triangle(px, py, pz, A, B, C, t)
                dx = px - qx
                dy = py - qy
                dz = pz - qz
                d2 = dx * dx + dy * dy + dz * dz
                tol = best_d2 * _TIE_REL
                if d2 < best_d2 - tol or (d2 <= best_d2 + tol and (best_i < 0 or orig[t] < best_i)):
                    if d2 < best_d2 or best_i < 0:
                        best_d2 = d2
                    best_i = orig[t]
                    best_t = t
                    best_qx = qx
                    best_qy = qy
                    best_qz = qz
                    best_reg = reg
        else:
            l_ = left[nd]
            r_ = right[nd]
            dl = _aabb_d2(lo, hi, l_, px, py, pz)
            dr = _aabb_d2(lo, hi, r_, px, py, pz)
            # push the farther child first so the nearer one is popped first
            if dl <= dr:
                stack[sp] = r_
                stack[sp + 1] = l_
                dstack[sp] = dr
                dstack[sp + 1] = dl
            else:
                stack[sp] = l_
                stack[sp + 1] = r_
                dstack[sp] = dl
                dstack[sp + 1] = dr
            sp += 2
    if best_i < 0:
        return best_d2, -1, 1.0, -1
    t = best_t
    if best_reg == 0:
        nx, ny, nz = fn[t, 0], fn[t, 1], fn[t, 2]
    elif best_reg <= 3:
        k = best_reg - 1
        nx, ny, nz = vpn[t, k, 0], vpn[t, k, 1], vpn[t, k, 2]
    else:
        k = best_reg - 4
        nx, ny, nz = epn[t, k, 0], epn[t, k, 1], epn[t, k, 2]
    s = (px - best_qx) * nx + (py - best_qy) * ny + (pz - best_qz) * nz
    return best_d2, best_i, (1.0 if s >= 0.0 else -1.0), best_t


@njit(cache=True, inline="always")
def _grid_cell(g_origin, g_h, g_n, px, py, pz):
    """Index of the grid cell holding p, or (-1, ., .) outside the grid; also |p - centre|."""
    i = int(np.floor((px - g_origin[0]) / g_h))
    j = int(np.floor((py - g_origin[1]) / g_h))
    k = int(np.floor((pz - g_origin[2]) / g_h))
    if i < 0 or j < 0 or k < 0 or i >= g_n[0] or j >= g_n[1] or k >= g_n[2]:
        return -1, 0, 0, 0.0
    cx = g_origin[0] + (i + 0.5) * g_h - px
    cy = g_origin[1] + (j + 0.5) * g_h - py
    cz = g_origin[2] + (k + 0.5) * g_h - pz
    return i, j, k, np.sqrt(cx * cx + cy * cy + cz * cz)


@njit(cache=True)
def _facet_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                 g_origin, g_h, g_n, g_vals, g_tri, px, py, pz):
    """(nearest facet index, signed distance km) of one point; grid-seeded BVH search."""
    t0 = -1
    i, j, k, rc = _grid_cell(g_origin, g_h, g_n, px, py, pz)
    if i >= 0:
        t0 = g_tri[i, j, k]  # nearest facet of the cell centre: a close first candidate
    d2, fi, sg, _t = _bvh_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                                px, py, pz, np.inf, t0)
    return fi, sg * np.sqrt(d2)


@njit(cache=True)
def _signed_kernel(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                   g_origin, g_h, g_n, g_vals, g_tri, px, py, pz):
    """Exact signed clearance of one point, km (+ outside, - inside)."""
    fi, sd = _facet_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                          g_origin, g_h, g_n, g_vals, g_tri, px, py, pz)
    return sd


@njit(cache=True)
def bounded_kernel(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                    g_origin, g_h, g_n, g_vals, g_tri, px, py, pz, cutoff):
    """Signed clearance, exact whenever |phi| < cutoff (km).

    Otherwise returns v with sign(v) = sign(phi) and cutoff <= |v| <= |phi| (a certified lower
    bound from the coarse grid or the body's bounding box), without a triangle search.
    """
    i, j, k, rc = _grid_cell(g_origin, g_h, g_n, px, py, pz)
    if i < 0:
        lb = np.sqrt(_aabb_d2(lo, hi, 0, px, py, pz))  # outside the padded grid => outside the body
        if lb >= cutoff:
            return lb
    else:
        dc = g_vals[i, j, k]
        lb = abs(dc) - rc
        if lb >= cutoff:
            return lb if dc > 0.0 else -lb
    return _signed_kernel(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                          g_origin, g_h, g_n, g_vals, g_tri, px, py, pz)


@njit(cache=True, parallel=True)
def _batch_signed(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                  g_origin, g_h, g_n, g_vals, g_tri, P, out):
    for n in prange(P.shape[0]):
        out[n] = _signed_kernel(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                                g_origin, g_h, g_n, g_vals, g_tri, P[n, 0], P[n, 1], P[n, 2])


@njit(cache=True, parallel=True)
def _batch_bounded(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                   g_origin, g_h, g_n, g_vals, g_tri, P, cutoff, out):
    for n in prange(P.shape[0]):
        out[n] = bounded_kernel(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                                 g_origin, g_h, g_n, g_vals, g_tri, P[n, 0], P[n, 1], P[n, 2], cutoff)


@njit(cache=True, parallel=True)
def _batch_facet(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                 g_origin, g_h, g_n, g_vals, g_tri, P, idx, out):
    for n in prange(P.shape[0]):
        fi, sd = _facet_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                              g_origin, g_h, g_n, g_vals, g_tri, P[n, 0], P[n, 1], P[n, 2])
        idx[n] = fi
        out[n] = sd


@njit(cache=True)
def _batch_signed_path(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                       g_origin, g_h, g_n, g_vals, g_tri, P, idx, out):
    """Nearest facets idx (n,) and exact signed clearance out (n,) km of the points P (n,3) km of a
    path, in order: each search is :func:`_facet_query`'s (seeded with the grid cell's facet) within
    the distance of the previous point's closest facet, widened past the tie tolerance (the boxes
    beyond it hold no facet the search could keep or tie with: the same result, fewer boxes)."""
    tp = -1
    for n in range(P.shape[0]):
        px, py, pz = P[n, 0], P[n, 1], P[n, 2]
        r2 = np.inf
        if tp >= 0:
            qx, qy, qz, _r = _closest_on_triangle(px, py, pz, A, B, C, tp)
            dx = px - qx
            dy = py - qy
            dz = pz - qz
            r2 = (dx * dx + dy * dy + dz * dz) * (1.0 + 16.0 * _TIE_REL) + 1e-24
        t0 = -1
        i, j, k, rc = _grid_cell(g_origin, g_h, g_n, px, py, pz)
        if i >= 0:
            t0 = g_tri[i, j, k]
        d2, fi, sg, tp = _bvh_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                                    px, py, pz, r2, t0)
        if fi < 0:  # nothing within the bound (rounding at the bound): the unbounded search
            d2, fi, sg, tp = _bvh_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                                        px, py, pz, np.inf, t0)
        idx[n] = fi
        out[n] = sg * np.sqrt(d2)


@njit(cache=True, parallel=True)
def _grid_values(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn, P, out, tri):
    for n in prange(P.shape[0]):
        d2, fi, sg, t = _bvh_query(lo, hi, left, right, start, count, A, B, C, orig, fn, vpn, epn,
                                   P[n, 0], P[n, 1], P[n, 2], np.inf, -1)
        out[n] = sg * np.sqrt(d2)
        tri[n] = t


# ---------------------------------------------------------------------------------------------
# construction (numpy)
# ---------------------------------------------------------------------------------------------


def _build_bvh(tri: np.ndarray):
    """Median-split BVH over triangles tri (m, 3, 3).  Returns node arrays and the triangle order."""
    m = len(tri)
    cen = tri.mean(axis=1)
    tlo = tri.min(axis=1)
    thi = tri.max(axis=1)
    order = np.arange(m)
    lo, hi, left, right, start, count = [], [], [], [], [], []

    def new_node(s: int, e: int) -> int:
        idx = order[s:e]
        lo.append(tlo[idx].min(axis=0))
        hi.append(thi[idx].max(axis=0))
        left.append(-1)
        right.append(-1)
        start.append(s)
        count.append(e - s)
        return len(lo) - 1

    root = new_node(0, m)
    todo = [(root, 0, m)]
    while todo:
        nd, s, e = todo.pop()
        if e - s <= _LEAF_SIZE:
            continue
        idx = order[s:e]
        c = cen[idx]
        axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
        srt = idx[np.argsort(c[:, axis], kind="stable")]
        order[s:e] = srt
        mid = (s + e) // 2
        ln = new_node(s, mid)
        rn = new_node(mid, e)
        left[nd] = ln
        right[nd] = rn
        count[nd] = 0
        todo.append((ln, s, mid))
        todo.append((rn, mid, e))
    return (np.array(lo, np.float64), np.array(hi, np.float64), np.array(left, np.int64),
            np.array(right, np.int64), np.array(start, np.int64), np.array(count, np.int64), order)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _pseudo_normals(vertices: np.ndarray, faces: np.ndarray):
    """Face normals (m,3), per-corner vertex pseudo-normals (m,3,3), per-edge pseudo-normals (m,3,3).

    Vertex pseudo-normal: incident face normals weighted by the incident angle.  Edge
    pseudo-normal: sum of the two adjacent face normals.  Edge k of a face joins corners k, k+1.
    """
    fv = vertices[faces]
    fn = _unit(np.cross(fv[:, 1] - fv[:, 0], fv[:, 2] - fv[:, 0]))
    ang = np.empty((len(faces), 3))
    for k in range(3):
        u = _unit(fv[:, (k + 1) % 3] - fv[:, k])
        w = _unit(fv[:, (k + 2) % 3] - fv[:, k])
        ang[:, k] = np.arccos(np.clip(np.einsum("ij,ij->i", u, w), -1.0, 1.0))
    vacc = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(vacc, faces[:, k], ang[:, k, None] * fn)
    vn = _unit(vacc)
    vpn = vn[faces]
    # edges: directed (i, j) of face f, local edge k; its twin (j, i) lives in the adjacent face
    nv = len(vertices)
    d_from = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2]]).astype(np.int64)
    d_to = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0]]).astype(np.int64)
    d_face = np.tile(np.arange(len(faces)), 3)
    key = d_from * nv + d_to
    rkey = d_to * nv + d_from
    srt = np.argsort(key)
    pos = np.searchsorted(key[srt], rkey)
    pos = np.minimum(pos, len(key) - 1)
    twin = srt[pos]
    if not np.all(key[twin] == rkey):
        raise ValueError("surface is not closed: an edge borders only one face")
    en = _unit(fn[d_face] + fn[d_face[twin]])
    epn = np.stack([en[: len(faces)], en[len(faces): 2 * len(faces)], en[2 * len(faces):]], axis=1)
    return fn, vpn, epn


def _content_key(shape: Shape) -> str:
    h = hashlib.blake2b(digest_size=16)
    v = np.ascontiguousarray(shape.vertices, np.float64)
    f = np.ascontiguousarray(shape.faces, np.int64)
    h.update(str(v.shape).encode())
    h.update(v.tobytes())
    h.update(str(f.shape).encode())
    h.update(f.tobytes())
    return h.hexdigest()


_BVH_KEYS = ("lo", "hi", "left", "right", "start", "count", "A", "B", "C", "orig", "fn", "vpn", "epn")
#: meshes with at least this many facets keep their index on disk (:mod:`hoplib.models.index_cache`)
_CACHE_MIN_FACES = 1000


def _build_index(v: np.ndarray, f: np.ndarray, grid_cells: int) -> dict[str, np.ndarray]:
    """The arrays of a :class:`SurfaceIndex`: the BVH (``_BVH_KEYS``) over the facets f of the vertices v
    (km) and the grid (origin km, spacing h km, cells g_n) of exact signed distances ``vals`` (km) and
    nearest facets ``tri`` at the cell centres."""
    fn, vpn, epn = _pseudo_normals(v, f)
    tri = v[f]
    lo, hi, left, right, start, count, order = _build_bvh(tri)
    A = np.ascontiguousarray(tri[order, 0])
    B = np.ascontiguousarray(tri[order, 1])
    C = np.ascontiguousarray(tri[order, 2])
    bvh = (lo, hi, left, right, start, count, A, B, C, order.astype(np.int64),
           np.ascontiguousarray(fn[order]), np.ascontiguousarray(vpn[order]),
           np.ascontiguousarray(epn[order]))
    # coarse grid of exact signed distances at cell centres
    vmin, vmax = v.min(axis=0), v.max(axis=0)
    h = float(np.max(vmax - vmin)) / int(grid_cells)
    g_origin = vmin - 2.0 * h
    g_n = (np.ceil((vmax + 2.0 * h - g_origin) / h)).astype(np.int64)
    centres = np.stack(
        np.meshgrid(*[g_origin[k] + (np.arange(g_n[k]) + 0.5) * h for k in range(3)], indexing="ij"),
        axis=-1,
    ).reshape(-1, 3)
    vals = np.empty(len(centres))
    tri_c = np.empty(len(centres), np.int64)
    _grid_values(*bvh, centres, vals, tri_c)
    return {**dict(zip(_BVH_KEYS, bvh, strict=True)), "g_origin": g_origin, "h": np.float64(h), "g_n": g_n,
            "vals": vals, "tri": tri_c}


def _cached_index(shape: Shape, grid_cells: int) -> dict[str, np.ndarray]:
    """:func:`_build_index` of ``shape``, kept on disk for a mesh of at least ``_CACHE_MIN_FACES`` facets."""
    v = np.ascontiguousarray(shape.vertices, np.float64)
    f = np.ascontiguousarray(shape.faces, np.int64)
    if len(f) < _CACHE_MIN_FACES:
        return _build_index(v, f, grid_cells)
    import hoplib.models.index_cache as index_cache

    try:
        source = _source_text()
    except OSError:  # no readable source (e.g. a zipped install): no key, build
        return _build_index(v, f, grid_cells)
    key = index_cache.index_key(_content_key(shape), grid_cells, source)
    arrays = index_cache.load_index(key)
    if arrays is None:
        arrays = _build_index(v, f, grid_cells)
        index_cache.store_index(key, arrays)
    return arrays


def _source_text() -> str:
    """This module's source (part of the index cache key: a change to the building code rebuilds)."""
    with open(__file__, encoding="utf-8") as fh:
        return fh.read()


class SurfaceIndex:
    """Reusable acceleration structure for distance queries on one closed shape.

    ``SurfaceIndex(shape, grid_cells=128)``: BVH over the facets plus a uniform grid of exact
    signed distances (km) at the cell centres, spacing = longest body extent / ``grid_cells``,
    padded by 2 cells around the body.  Build it through :func:`surface_index` to reuse one per
    shape.

    njit-callable kernels (all lengths in km, body-fixed frame):

    - ``kernel(*kernel_args, x, y, z) -> float``: exact signed clearance (+ outside, - inside).
    - ``facet_kernel(*kernel_args, x, y, z) -> (int, float)``: nearest facet index (ties to the
      lowest index) and the signed clearance.
    - ``bounded_kernel(*kernel_args, x, y, z, cutoff) -> float``: exact signed clearance when
      |phi| < cutoff, otherwise a value v of the right sign with cutoff <= |v| <= |phi|.
    """

    # staticmethod: read through an instance, a dispatcher class attribute would be a bound method (not
    # the kernel itself, e.g. for montecarlo's lookup of its cached specializations)
    kernel = staticmethod(_signed_kernel)
    facet_kernel = staticmethod(_facet_query)
    bounded_kernel = staticmethod(bounded_kernel)

    def __init__(self, shape: Shape, grid_cells: int = 128) -> None:
        if not isinstance(shape, Shape):
            raise TypeError(f"SurfaceIndex needs a hoplib.models.body.Shape, got {type(shape).__name__}")
        if int(grid_cells) < 1:
            raise ValueError(f"grid_cells must be >= 1, got {grid_cells}")
        f = np.ascontiguousarray(shape.faces, np.int64)
        if len(f) == 0:
            raise ValueError("shape has no faces")
        self.n_faces = len(f)
        a = _cached_index(shape, int(grid_cells))
        g_n = a["g_n"]
        self.n_nodes = len(a["lo"])
        self.grid_spacing_km = float(a["h"])
        self.grid_shape = tuple(int(x) for x in g_n)
        bvh = tuple(a[k] for k in _BVH_KEYS)
        self.kernel_args = (*bvh, a["g_origin"], float(a["h"]), g_n, a["vals"].reshape(tuple(g_n)),
                            a["tri"].reshape(tuple(g_n)))

    def _points(self, points) -> np.ndarray:
        P = np.asarray(points, dtype=np.float64)
        if P.ndim == 1 and P.shape == (3,):
            P = P[None, :]
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3) in km, got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError("points contain NaN or infinite coordinates")
        return np.ascontiguousarray(P)

    def signed_clearance(self, points) -> np.ndarray:
        """(n,) exact signed distance, km, of points (n, 3) km: + outside, - inside."""
        P = self._points(points)
        out = np.empty(len(P))
        _batch_signed(*self.kernel_args, P, out)
        return out

    def path_clearance(self, points) -> np.ndarray:
        """(n,) exact signed distance, km, of the points (n, 3) km of a path (consecutive points close
        together): :meth:`signed_clearance`, each search seeded with the previous point's facet too."""
        return self.path_facet_index(points)[1]

    def path_facet_index(self, points) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`nearest_facet_index` of the points (n, 3) km of a path, each search seeded with the
        previous point's facet too."""
        P = self._points(points)
        idx = np.empty(len(P), np.int64)
        out = np.empty(len(P))
        _batch_signed_path(*self.kernel_args, P, idx, out)
        return idx, out

    def bounded_clearance(self, points, cutoff_km: float) -> np.ndarray:
        """(n,) signed distance, km, exact where |phi| < cutoff_km (km); elsewhere a same-sign
        value v with cutoff_km <= |v| <= |phi|."""
        if not np.isfinite(cutoff_km) or cutoff_km < 0:
            raise ValueError(f"cutoff_km must be finite and >= 0, got {cutoff_km}")
        P = self._points(points)
        out = np.empty(len(P))
        _batch_bounded(*self.kernel_args, P, float(cutoff_km), out)
        return out

    def nearest_facet_index(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(index (n,) int64, signed distance (n,) km) of the facet holding the closest point."""
        P = self._points(points)
        idx = np.empty(len(P), np.int64)
        out = np.empty(len(P))
        _batch_facet(*self.kernel_args, P, idx, out)
        return idx, out


_CACHE: OrderedDict[str, SurfaceIndex] = OrderedDict()
_BY_ID: dict[int, tuple[weakref.ref, str]] = {}
_CACHE_SIZE = 8


def surface_index(shape: Shape) -> SurfaceIndex:
    """The cached :class:`SurfaceIndex` of ``shape`` (keyed on the vertex/face content)."""
    ent = _BY_ID.get(id(shape))
    key = None
    if ent is not None and ent[0]() is shape:
        key = ent[1]
    if key is None:
        if not isinstance(shape, Shape):
            raise TypeError(f"expected a hoplib.models.body.Shape, got {type(shape).__name__}")
        key = _content_key(shape)
        if len(_BY_ID) > 64:  # drop entries of shapes that no longer exist
            for k in [k for k, (r, _) in _BY_ID.items() if r() is None]:
                del _BY_ID[k]
        try:
            _BY_ID[id(shape)] = (weakref.ref(shape), key)
        except TypeError:
            pass
    idx = _CACHE.get(key)
    if idx is None:
        idx = SurfaceIndex(shape)
        _CACHE[key] = idx
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return idx


def signed_clearance(shape: Shape, points) -> np.ndarray:
    """Signed surface clearance phi (paper Sec. III-A).

    shape: closed outward-oriented polyhedron (km).  points: (n, 3) or (3,) km, body-fixed.
    Returns (n,) km: exact point-to-triangle distance to the surface, + outside, - inside.
    """
    return surface_index(shape).signed_clearance(points)


def nearest_facet(shape: Shape, points) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Facet holding the closest surface point (paper Sec. III-B half-spaces).

    points: (n, 3) or (3,) km.  Returns (index (n,) int64 (ties -> lowest index),
    outward unit normal (n, 3), centroid (n, 3) km, unsigned distance (n,) km).
    """
    idx, sd = surface_index(shape).nearest_facet_index(points)
    return idx, shape.face_normals[idx], shape.face_centroids[idx], np.abs(sd)


def contains(shape: Shape, points) -> np.ndarray:
    """(n,) bool: point (km) strictly inside the body (signed clearance < 0)."""
    return surface_index(shape).signed_clearance(points) < 0.0



@njit(cache=True)
def _batch_closest(V, F, idx, P, out):
    """Closest points on the facets idx (n,) of mesh (V, F) to P (n,3) km, into out (n,3)."""
    A = np.empty((1, 3))
    B = np.empty((1, 3))
    C = np.empty((1, 3))
    for i in range(P.shape[0]):
        f = idx[i]
        for q in range(3):
            A[0, q] = V[F[f, 0], q]
            B[0, q] = V[F[f, 1], q]
            C[0, q] = V[F[f, 2], q]
        qx, qy, qz, _ = _closest_on_triangle(P[i, 0], P[i, 1], P[i, 2], A, B, C, 0)
        out[i, 0] = qx
        out[i, 1] = qy
        out[i, 2] = qz


def closest_points(shape: Shape, points, path: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest surface points and the clearance gradient.

    points: (n, 3) km.  Returns (q (n, 3) km closest surface points, signed clearance (n,) km,
    unit gradient of the signed clearance (n, 3): (p - q)/|p - q| outside, (q - p)/|p - q| inside,
    the facet normal where |p - q| < 1e-9 km).  phi(p') ~ phi(p) + grad . (p' - p) = grad . (p' - q)
    to first order: the clearance half-space of the SCP.  ``path``: consecutive points lie close
    together (the searches seeded along them, :meth:`SurfaceIndex.path_facet_index`).
    """
    index = surface_index(shape)
    P = index._points(points)
    idx, sd = index.path_facet_index(P) if path else index.nearest_facet_index(P)
    q = np.empty_like(P)
    _batch_closest(np.ascontiguousarray(shape.vertices, np.float64),
                   np.ascontiguousarray(shape.faces, np.int64), idx, P, q)
    d = P - q
    nd = np.linalg.norm(d, axis=1)
    grad = shape.face_normals[idx].copy()
    ok = nd > 1e-9
    grad[ok] = d[ok] / nd[ok, None] * np.sign(sd[ok])[:, None]
    return q, sd, grad


def project_site(shape: Shape, site, normal_radius_km: float):
    """A :class:`hoplib.models.body.Site` moved onto ``shape``: position = the closest surface point of
    ``shape`` to ``site.position`` (km), normal = the normalized area-weighted mean of the normals of
    the facets of ``shape`` whose centroids lie within ``normal_radius_km`` (km) of it (the facet
    holding it when none does).  ``vertex`` is -1; ``snap_km`` is the distance from the requested
    coordinates."""
    from hoplib.models.body import Site, tangent_basis

    if not normal_radius_km > 0:
        raise ValueError(f"normal_radius_km must be positive, got {normal_radius_km}")
    q, _, _ = closest_points(shape, np.asarray(site.position, float).reshape(1, 3))
    p = q[0]
    near = np.linalg.norm(shape.face_centroids - p, axis=1) <= normal_radius_km
    if not near.any():
        near = np.zeros(len(shape.faces), bool)
        near[surface_index(shape).nearest_facet_index(p[None])[0][0]] = True
    n = (shape.face_normals[near] * shape.face_areas[near, None]).sum(axis=0)
    n = n / np.linalg.norm(n)
    return Site(site.name, -1, np.asarray(site.requested, float), p.copy(),
                float(np.linalg.norm(p - site.requested)), n, tangent_basis(n))
def cruise_mask(r, r0, rf, glide_radius_km: float) -> np.ndarray:
    """(n,) bool: the points r (n,3) km farther than ``glide_radius_km`` (km) from both sites r0 and rf
    (3,) km, i.e. in the cruise phase of paper Sec. II-B (where the clearance constraint applies)."""
    r = np.asarray(r, float)
    return (np.linalg.norm(r - np.asarray(r0, float), axis=1) > glide_radius_km) & (
        np.linalg.norm(r - np.asarray(rf, float), axis=1) > glide_radius_km
    )
