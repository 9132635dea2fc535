"""Numba kernels of the gravity grid (:mod:`hoplib.models.gravity.grid.field`): the tricubic Hermite data of
a level, one level's and the blended multi-level evaluation at a point (``grid_point``, the kernel the flight
integrators take), a batch over points and the marking of the cells that surface samples fall in.

Units: km, s; g km/s^2, J 1/s^2.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from hoplib.models.gravity.polyhedron import point_field

__all__ = ["hermite_data", "grid_point", "grid_many", "mark_cells"]

# ----------------------------------------------------------------------------------------- numba kernels


@njit(cache=True)
def _lookup(index, i, j, k):
    if i < 0 or j < 0 or k < 0 or i >= index.shape[0] or j >= index.shape[1] or k >= index.shape[2]:
        return -1
    return index[i, j, k]


@njit(cache=True)
def _d1(vals, index, i, j, k, axis, c, h):
    """Derivative along ``axis`` of column c of vals at node (i,j,k): central, else one-sided."""
    di = 1 if axis == 0 else 0
    dj = 1 if axis == 1 else 0
    dk = 1 if axis == 2 else 0
    p1 = _lookup(index, i + di, j + dj, k + dk)
    m1 = _lookup(index, i - di, j - dj, k - dk)
    n0 = index[i, j, k]
    if p1 >= 0 and m1 >= 0:
        return (vals[p1, c] - vals[m1, c]) / (2.0 * h)
    if p1 >= 0:
        p2 = _lookup(index, i + 2 * di, j + 2 * dj, k + 2 * dk)
        if p2 >= 0:
            return (-3.0 * vals[n0, c] + 4.0 * vals[p1, c] - vals[p2, c]) / (2.0 * h)
        return (vals[p1, c] - vals[n0, c]) / h
    if m1 >= 0:
        m2 = _lookup(index, i - 2 * di, j - 2 * dj, k - 2 * dk)
        if m2 >= 0:
            return (3.0 * vals[n0, c] - 4.0 * vals[m1, c] + vals[m2, c]) / (2.0 * h)
        return (vals[n0, c] - vals[m1, c]) / h
    return 0.0


# J column index of J_ij in the 9-vector [J00 J01 J02 J10 ... J22]
@njit(parallel=True, cache=True)
def hermite_data(ijk, index, gj, h):
    """Node data (n, 24): per component i, [g, h dx, h dy, h dz, h^2 dxy, h^2 dxz, h^2 dyz, h^3 dxyz] of g_i.

    gj (n, 12): g (3) and J (9, row-major) at the nodes."""
    n = ijk.shape[0]
    q = np.empty((n, 9))  # second derivatives d_xy, d_xz, d_yz of g_i, i = 0..2
    for m in prange(n):
        i, j, k = ijk[m, 0], ijk[m, 1], ijk[m, 2]
        for c in range(3):
            jx = 3 + 3 * c
            # d_xy g_c = (d_y J_cx + d_x J_cy) / 2, etc.
            q[m, 3 * c + 0] = 0.5 * (
                _d1(gj, index, i, j, k, 1, jx + 0, h) + _d1(gj, index, i, j, k, 0, jx + 1, h)
            )
            q[m, 3 * c + 1] = 0.5 * (
                _d1(gj, index, i, j, k, 2, jx + 0, h) + _d1(gj, index, i, j, k, 0, jx + 2, h)
            )
            q[m, 3 * c + 2] = 0.5 * (
                _d1(gj, index, i, j, k, 2, jx + 1, h) + _d1(gj, index, i, j, k, 1, jx + 2, h)
            )
    out = np.empty((n, 24))
    for m in prange(n):
        i, j, k = ijk[m, 0], ijk[m, 1], ijk[m, 2]
        for c in range(3):
            o = 8 * c
            out[m, o + 0] = gj[m, c]
            out[m, o + 1] = h * gj[m, 3 + 3 * c + 0]
            out[m, o + 2] = h * gj[m, 3 + 3 * c + 1]
            out[m, o + 3] = h * gj[m, 3 + 3 * c + 2]
            out[m, o + 4] = h * h * q[m, 3 * c + 0]
            out[m, o + 5] = h * h * q[m, 3 * c + 1]
            out[m, o + 6] = h * h * q[m, 3 * c + 2]
            dxyz = (
                _d1(q, index, i, j, k, 2, 3 * c + 0, h)
                + _d1(q, index, i, j, k, 1, 3 * c + 1, h)
                + _d1(q, index, i, j, k, 0, 3 * c + 2, h)
            ) / 3.0
            out[m, o + 7] = h * h * h * dxyz
    return out


@njit(cache=True)
def _basis(t, corner):
    """Cubic Hermite basis on [0, 1] for the value and derivative data of corner 0 or 1, and d/dt."""
    t2 = t * t
    t3 = t2 * t
    if corner == 0:
        return 2 * t3 - 3 * t2 + 1.0, t3 - 2 * t2 + t, 6 * t2 - 6 * t, 3 * t2 - 4 * t + 1.0
    return -2 * t3 + 3 * t2, t3 - t2, -6 * t2 + 6 * t, 3 * t2 - 2 * t


@njit(cache=True)
def _level_eval(data, index, ci, cj, ck, tx, ty, tz, h, g, J):
    """Hermite interpolant of cell (ci,cj,ck) at local coordinates t in [0,1]^3: writes g (3,) and J (3,3).

    Sum factorisation (z, then y, then x).  Returns False if a corner node is missing."""
    for a in range(2):
        for b in range(2):
            for c in range(2):
                if index[ci + a, cj + b, ck + c] < 0:
                    return False
    x00, x01, dx00, dx01 = _basis(tx, 0)
    x10, x11, dx10, dx11 = _basis(tx, 1)
    y00, y01, dy00, dy01 = _basis(ty, 0)
    y10, y11, dy10, dy11 = _basis(ty, 1)
    z00, z01, dz00, dz01 = _basis(tz, 0)
    z10, z11, dz10, dz11 = _basis(tz, 1)
    inv_h = 1.0 / h
    for comp in range(3):
        o = 8 * comp
        gv = 0.0
        jx = 0.0
        jy = 0.0
        jz = 0.0
        for a in range(2):
            for p in range(2):
                t = 0.0
                ty_ = 0.0
                tz_ = 0.0
                for b in range(2):
                    n0 = index[ci + a, cj + b, ck]
                    n1 = index[ci + a, cj + b, ck + 1]
                    for q in range(2):
                        # data slots of (p, q, r=0) and (p, q, r=1)
                        pq = p + 2 * q
                        s0 = 0 if pq == 0 else (1 if pq == 1 else (2 if pq == 2 else 4))
                        s1 = 3 if pq == 0 else (5 if pq == 1 else (6 if pq == 2 else 7))
                        v00 = data[n0, o + s0]
                        v01 = data[n0, o + s1]
                        v10 = data[n1, o + s0]
                        v11 = data[n1, o + s1]
                        sv = v00 * z00 + v01 * z01 + v10 * z10 + v11 * z11
                        sz = v00 * dz00 + v01 * dz01 + v10 * dz10 + v11 * dz11
                        if b == 0:
                            yb = y00 if q == 0 else y01
                            dyb = dy00 if q == 0 else dy01
                        else:
                            yb = y10 if q == 0 else y11
                            dyb = dy10 if q == 0 else dy11
                        t += sv * yb
                        ty_ += sv * dyb
                        tz_ += sz * yb
                if a == 0:
                    xb = x00 if p == 0 else x01
                    dxb = dx00 if p == 0 else dx01
                else:
                    xb = x10 if p == 0 else x11
                    dxb = dx10 if p == 0 else dx11
                gv += t * xb
                jx += t * dxb
                jy += ty_ * xb
                jz += tz_ * xb
        g[comp] = gv
        J[comp, 0] = jx * inv_h
        J[comp, 1] = jy * inv_h
        J[comp, 2] = jz * inv_h
    return True


@njit(cache=True)
def _smooth(t):
    return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)


@njit(cache=True)
def _inner_point(
    lo,
    hc,
    ncell,
    cdata,
    cindex,
    wnode,
    cellflag,
    m,
    fdata,
    findex,
    verts,
    faces,
    edges,
    E,
    normals,
    grho,
    x,
    y,
    z,
    g_out,
    J_out,
):
    """Coarse + fine levels at (x, y, z) km: fills g_out (3,) km/s^2 and J_out (3,3) 1/s^2.

    Returns 0 when interpolated, 1 when it fell back to the exact polyhedral gravity."""
    ux = (x - lo[0]) / hc
    uy = (y - lo[1]) / hc
    uz = (z - lo[2]) / hc
    if not (0.0 <= ux <= ncell[0] and 0.0 <= uy <= ncell[1] and 0.0 <= uz <= ncell[2]):
        point_field(verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out)
        return 1
    ci = min(int(ux), ncell[0] - 1)
    cj = min(int(uy), ncell[1] - 1)
    ck = min(int(uz), ncell[2] - 1)
    if cellflag[ci, cj, ck] == 2:  # entirely inside the body, outside the fine band
        point_field(verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out)
        return 1
    tx = ux - ci
    ty = uy - cj
    tz = uz - ck
    # blend weight (C1): sum of corner weights times smoothstep products
    w = 0.0
    dw0 = 0.0
    dw1 = 0.0
    dw2 = 0.0
    if cellflag[ci, cj, ck] == 1:
        sx, dsx = _smooth(tx)
        sy, dsy = _smooth(ty)
        sz, dsz = _smooth(tz)
        for a in range(2):
            ax = sx if a == 1 else 1.0 - sx
            dax = dsx if a == 1 else -dsx
            for b in range(2):
                ay = sy if b == 1 else 1.0 - sy
                day = dsy if b == 1 else -dsy
                for c in range(2):
                    az = sz if c == 1 else 1.0 - sz
                    daz = dsz if c == 1 else -dsz
                    wn = wnode[ci + a, cj + b, ck + c]
                    w += wn * ax * ay * az
                    dw0 += wn * dax * ay * az
                    dw1 += wn * ax * day * az
                    dw2 += wn * ax * ay * daz
    if w <= 0.0:
        _level_eval(cdata, cindex, ci, cj, ck, tx, ty, tz, hc, g_out, J_out)
        return 0
    hf = hc / m
    vx = min(ux * m, ncell[0] * m - 1e-9)
    vy = min(uy * m, ncell[1] * m - 1e-9)
    vz = min(uz * m, ncell[2] * m - 1e-9)
    fi = min(max(int(vx), ci * m), ci * m + m - 1)
    fj = min(max(int(vy), cj * m), cj * m + m - 1)
    fk = min(max(int(vz), ck * m), ck * m + m - 1)
    _level_eval(fdata, findex, fi, fj, fk, vx - fi, vy - fj, vz - fk, hf, g_out, J_out)
    if w >= 1.0:
        return 0
    gc = np.empty(3)
    Jc = np.empty((3, 3))
    _level_eval(cdata, cindex, ci, cj, ck, tx, ty, tz, hc, gc, Jc)
    inv = 1.0 / hc
    dw = (dw0 * inv, dw1 * inv, dw2 * inv)
    for i in range(3):
        d = g_out[i] - gc[i]
        g_out[i] = gc[i] + w * d
        for j in range(3):
            J_out[i, j] = Jc[i, j] + w * (J_out[i, j] - Jc[i, j]) + d * dw[j]
    return 0


@njit(cache=True)
def _box_weight(lo, hi, b, x, y, z, dw):
    """C1 weight of the coarse box: prod_a smoothstep(min(x_a - lo_a, hi_a - x_a) / b), clipped to [0, 1];
    1 deeper than b (km) inside the box, 0 on and outside its faces.  Writes its gradient (1/km) to dw."""
    p = (x, y, z)
    s = np.empty(3)
    ds = np.empty(3)
    for a in range(3):
        dlo = p[a] - lo[a]
        dhi = hi[a] - p[a]
        d = dlo if dlo < dhi else dhi
        sgn = 1.0 if dlo < dhi else -1.0
        t = d / b
        if t <= 0.0:
            s[a] = 0.0
            ds[a] = 0.0
        elif t >= 1.0:
            s[a] = 1.0
            ds[a] = 0.0
        else:
            s[a] = t * t * (3.0 - 2.0 * t)
            ds[a] = sgn * 6.0 * t * (1.0 - t) / b
    dw[0] = ds[0] * s[1] * s[2]
    dw[1] = s[0] * ds[1] * s[2]
    dw[2] = s[0] * s[1] * ds[2]
    return s[0] * s[1] * s[2]


@njit(cache=True)
def _outer_point(olo, ho, oncell, odata, oindex, x, y, z, g_out, J_out):
    """Outer level at (x, y, z) km; False when the point is outside the outer box or a corner is missing."""
    if oncell[0] == 0:
        return False
    ux = (x - olo[0]) / ho
    uy = (y - olo[1]) / ho
    uz = (z - olo[2]) / ho
    if not (0.0 <= ux <= oncell[0] and 0.0 <= uy <= oncell[1] and 0.0 <= uz <= oncell[2]):
        return False
    ci = min(int(ux), oncell[0] - 1)
    cj = min(int(uy), oncell[1] - 1)
    ck = min(int(uz), oncell[2] - 1)
    return _level_eval(odata, oindex, ci, cj, ck, ux - ci, uy - cj, uz - ck, ho, g_out, J_out)


@njit(cache=True)
def grid_point(
    lo,
    hc,
    ncell,
    cdata,
    cindex,
    wnode,
    cellflag,
    m,
    fdata,
    findex,
    olo,
    ho,
    oncell,
    odata,
    oindex,
    blend_km,
    verts,
    faces,
    edges,
    E,
    normals,
    grho,
    x,
    y,
    z,
    g_out,
    J_out,
):
    """Single-point grid kernel: fills g_out (3,) km/s^2 and J_out (3,3) 1/s^2 at (x, y, z) km.

    Inside the coarse box: coarse/fine levels, blended (C1) into the outer level over the last blend_km
    km next to the box faces; between the coarse and the outer box: the outer level; beyond: exact gravity.
    Returns 0 when interpolated, 1 when it fell back to the exact polyhedral gravity."""
    hi0 = lo[0] + hc * ncell[0]
    hi1 = lo[1] + hc * ncell[1]
    hi2 = lo[2] + hc * ncell[2]
    inside = lo[0] <= x <= hi0 and lo[1] <= y <= hi1 and lo[2] <= z <= hi2
    if oncell[0] == 0 or (
        inside
        and lo[0] + blend_km <= x <= hi0 - blend_km
        and lo[1] + blend_km <= y <= hi1 - blend_km
        and lo[2] + blend_km <= z <= hi2 - blend_km
    ):
        return _inner_point(
            lo, hc, ncell, cdata, cindex, wnode, cellflag, m, fdata, findex,
            verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out,
        )  # fmt: skip
    if not inside:
        if _outer_point(olo, ho, oncell, odata, oindex, x, y, z, g_out, J_out):
            return 0
        point_field(verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out)
        return 1
    # blend zone of the coarse box: w g_inner + (1 - w) g_outer, J = its derivative
    dw = np.empty(3)
    w = _box_weight(lo, (hi0, hi1, hi2), blend_km, x, y, z, dw)
    go = np.empty(3)
    Jo = np.empty((3, 3))
    if not _outer_point(olo, ho, oncell, odata, oindex, x, y, z, go, Jo):  # cannot happen for built grids
        point_field(verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out)
        return 1
    if w <= 0.0:
        g_out[:] = go
        J_out[:, :] = Jo
        return 0
    r = _inner_point(
        lo, hc, ncell, cdata, cindex, wnode, cellflag, m, fdata, findex,
        verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out,
    )  # fmt: skip
    if r != 0:
        return r
    for i in range(3):
        d = g_out[i] - go[i]
        g_out[i] = go[i] + w * d
        for j in range(3):
            J_out[i, j] = Jo[i, j] + w * (J_out[i, j] - Jo[i, j]) + d * dw[j]
    return 0


@njit(parallel=True, cache=True)
def grid_many(
    lo,
    hc,
    ncell,
    cdata,
    cindex,
    wnode,
    cellflag,
    m,
    fdata,
    findex,
    olo,
    ho,
    oncell,
    odata,
    oindex,
    blend_km,
    verts,
    faces,
    edges,
    E,
    normals,
    grho,
    P,
    g,
    J,
    fb,
):
    for i in prange(P.shape[0]):
        fb[i] = grid_point(
            lo,
            hc,
            ncell,
            cdata,
            cindex,
            wnode,
            cellflag,
            m,
            fdata,
            findex,
            olo,
            ho,
            oncell,
            odata,
            oindex,
            blend_km,
            verts,
            faces,
            edges,
            E,
            normals,
            grho,
            P[i, 0],
            P[i, 1],
            P[i, 2],
            g[i],
            J[i],
        )


@njit(cache=True)
def mark_cells(pts, lo, hc, ncell, mark):
    for p in range(pts.shape[0]):
        i = int((pts[p, 0] - lo[0]) / hc)
        j = int((pts[p, 1] - lo[1]) / hc)
        k = int((pts[p, 2] - lo[2]) / hc)
        if 0 <= i < ncell[0] and 0 <= j < ncell[1] and 0 <= k < ncell[2]:
            mark[i, j, k] = True
