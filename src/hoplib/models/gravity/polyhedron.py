"""Constant-density polyhedron gravity (Werner & Scheeres 1996, Celest. Mech. 65, 313).

    U(r)  = 1/2 G rho [ sum_e r_e.E_e.r_e L_e - sum_f r_f.F_f.r_f w_f ]         km^2/s^2, U > 0
    g(r)  = grad U = -G rho [ sum_e E_e r_e L_e - sum_f F_f r_f w_f ]           km/s^2, toward the body
    J(r)  = dg/dr  =  G rho [ sum_e E_e L_e     - sum_f F_f w_f ]               1/s^2, symmetric

with r_e, r_f vectors from the field point to a point of edge e / face f, E_e = n_A n_12^A + n_B n_21^B,
F_f = n_f n_f, L_e = ln((a + b + e)/(a + b - e)) and w_f the signed solid angle of face f
(sum_f w_f = 4 pi inside, 0 outside, so trace J = -4 pi G rho inside, 0 outside).

Singular points (the mission sites are mesh vertices) are handled by limits:
* on an edge segment the term E_e r_e L_e -> 0 (E_e r_e vanishes linearly, L_e diverges logarithmically),
  so g and U are exact there; J diverges logarithmically at an edge of non-zero dihedral angle, and the
  value returned there is the finite part (the edge's L_e E_e term is dropped);
* on a face plane inside the triangle, F_f r_f = 0 so g and U are exact; w_f jumps by 4 pi across the face and
  the value 0 (the mean of the two one-sided limits) is used, giving trace J = -2 pi G rho on a face.

Units: positions km, density kg/m^3 (converted to kg/km^3 with 1e9), G in km^3/(kg s^2).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

from hoplib.models.body import G_KM3_KG_S2, Shape

__all__ = ["PolyhedralGravity", "polyhedron_dyads", "point_field", "point_accel"]

# A point closer than ~1e-9 edge lengths to an edge segment counts as on the edge (L_e E_e dropped);
# a point whose face triple product is below 1e-13 |r1||r2||r3| counts as on that face plane (w_f = 0).
_EDGE_TOL = 1e-18
_FACE_TOL = 1e-13


def polyhedron_dyads(shape: Shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edge list, edge dyads and face normals of a closed outward-oriented mesh.

    Returns (edges (ne, 2) int64, E (ne, 6) float64 symmetric edge dyads as [xx, yy, zz, xy, xz, yz],
    normals (nf, 3) outward unit face normals).  Dimensionless.
    """
    v = np.asarray(shape.vertices, dtype=np.float64)
    f = np.asarray(shape.faces, dtype=np.int64)
    nv = len(v)
    n = shape.face_normals
    a = f
    b = np.roll(f, -1, axis=1)  # directed edges a->b of each face, counter-clockwise from outside
    start = a.ravel()
    end = b.ravel()
    face_of = np.repeat(np.arange(len(f)), 3)
    key = np.minimum(start, end) * nv + np.maximum(start, end)
    uniq, inv = np.unique(key, return_inverse=True)
    edges = np.stack([uniq // nv, uniq % nv], axis=1).astype(np.int64)
    d = v[end] - v[start]
    d /= np.linalg.norm(d, axis=1)[:, None]
    nf = n[face_of]
    ne_in = np.cross(d, nf)  # in-plane edge normal, pointing out of the face
    dyad = nf[:, :, None] * ne_in[:, None, :]
    E9 = np.zeros((len(uniq), 3, 3))
    np.add.at(E9, inv, dyad)
    counts = np.bincount(inv, minlength=len(uniq))
    if np.any(counts != 2):
        raise ValueError("every edge must border exactly two faces (closed manifold mesh)")
    E9 = 0.5 * (E9 + E9.transpose(0, 2, 1))
    E = np.stack([E9[:, 0, 0], E9[:, 1, 1], E9[:, 2, 2], E9[:, 0, 1], E9[:, 0, 2], E9[:, 1, 2]], axis=1)
    return edges, np.ascontiguousarray(E), np.ascontiguousarray(n)


_KB = 128  # edges or faces per block of the single-point kernel


@njit(cache=True, fastmath=False, error_model="numpy")
def _point(verts, faces, edges, E, normals, grho, x, y, z, full, g_out, J_out):
    """Acceleration g_out (3,) km/s^2 at (x, y, z) km and, if full, the gravity gradient J_out (3,3) 1/s^2;
    returns (U km^2/s^2, sum of solid angles sr), both 0 unless full.

    The sums run edge by edge, then face by face, in mesh order.  The terms are computed _KB edges or faces
    at a time: the block's vertex vectors, dyads and normals are first gathered into the rows of A, so that
    the branch-free arithmetic (vlog, vatan2) runs on contiguous rows and vectorizes; T holds the terms."""
    nv = verts.shape[0]
    rv = np.empty((nv, 4))
    for i in range(nv):
        dx = verts[i, 0] - x
        dy = verts[i, 1] - y
        dz = verts[i, 2] - z
        rv[i, 0] = dx
        rv[i, 1] = dy
        rv[i, 2] = dz
        rv[i, 3] = math.sqrt(dx * dx + dy * dy + dz * dz)
    A = np.empty((16, _KB))
    T = np.empty((11, _KB))
    s = np.zeros(11)  # g (3), u, J (xx yy zz xy xz yz), w
    ne = edges.shape[0]
    for k0 in range(0, ne, _KB):
        nk = min(_KB, ne - k0)
        for j in range(nk):
            i1 = edges[k0 + j, 0]
            i2 = edges[k0 + j, 1]
            for c in range(4):
                A[c, j] = rv[i1, c]
                A[4 + c, j] = rv[i2, c]
            for c in range(6):
                A[8 + c, j] = E[k0 + j, c]
        for j in range(nk):
            ax = A[0, j]
            ay = A[1, j]
            az = A[2, j]
            ra = A[3, j]
            ex = A[4, j] - ax
            ey = A[5, j] - ay
            ez = A[6, j] - az
            rb = A[7, j]
            el = math.sqrt(ex * ex + ey * ey + ez * ez)
            # den = ra + rb - el evaluated without cancellation: (ra + t1) + (rb - t2), t = r.u
            t1 = (ax * ex + ay * ey + az * ez) / el
            t2 = t1 + el
            cx = ay * ez - az * ey
            cy = az * ex - ax * ez
            cz = ax * ey - ay * ex
            d2 = (cx * cx + cy * cy + cz * cz) / (el * el)  # squared distance to the edge line
            qa = ra - t1
            qb = rb + t2
            pa = ra + t1 if t1 >= 0.0 else (d2 / qa if qa > 0.0 else 0.0)
            pb = rb - t2 if t2 <= 0.0 else (d2 / qb if qb > 0.0 else 0.0)
            den = pa + pb
            # on the edge segment (den <= tol): E_e r_e L_e -> 0, finite part of J
            le = vlog((ra + rb + el) / den if den > _EDGE_TOL * el else 1.0)
            exx = A[8, j]
            eyy = A[9, j]
            ezz = A[10, j]
            exy = A[11, j]
            exz = A[12, j]
            eyz = A[13, j]
            erx = exx * ax + exy * ay + exz * az
            ery = exy * ax + eyy * ay + eyz * az
            erz = exz * ax + eyz * ay + ezz * az
            T[0, j] = erx * le
            T[1, j] = ery * le
            T[2, j] = erz * le
            if not full:
                continue
            T[3, j] = (ax * erx + ay * ery + az * erz) * le
            T[4, j] = exx * le
            T[5, j] = eyy * le
            T[6, j] = ezz * le
            T[7, j] = exy * le
            T[8, j] = exz * le
            T[9, j] = eyz * le
        for j in range(nk):
            for c in range(10 if full else 3):
                s[c] += T[c, j]
    nfc = faces.shape[0]
    for f0 in range(0, nfc, _KB):
        nf = min(_KB, nfc - f0)
        for j in range(nf):
            for v in range(3):
                i = faces[f0 + j, v]
                for c in range(4):
                    A[4 * v + c, j] = rv[i, c]
            for c in range(3):
                A[12 + c, j] = normals[f0 + j, c]
        for j in range(nf):
            x1 = A[0, j]
            y1 = A[1, j]
            z1 = A[2, j]
            r1 = A[3, j]
            x2 = A[4, j]
            y2 = A[5, j]
            z2 = A[6, j]
            r2 = A[7, j]
            x3 = A[8, j]
            y3 = A[9, j]
            z3 = A[10, j]
            r3 = A[11, j]
            w = _solid_angle(x1, y1, z1, r1, x2, y2, z2, r2, x3, y3, z3, r3)
            nx = A[12, j]
            ny = A[13, j]
            nz = A[14, j]
            nr = nx * x1 + ny * y1 + nz * z1
            wn = w * nr
            T[0, j] = nx * wn
            T[1, j] = ny * wn
            T[2, j] = nz * wn
            if not full:
                continue
            T[3, j] = nr * nr * w
            T[4, j] = nx * nx * w
            T[5, j] = ny * ny * w
            T[6, j] = nz * nz * w
            T[7, j] = nx * ny * w
            T[8, j] = nx * nz * w
            T[9, j] = ny * nz * w
            T[10, j] = w
        for j in range(nf):
            for c in range(11 if full else 3):
                s[c] -= T[c, j]
    g_out[0] = -grho * s[0]
    g_out[1] = -grho * s[1]
    g_out[2] = -grho * s[2]
    if full:
        J_out[0, 0] = grho * s[4]
        J_out[1, 1] = grho * s[5]
        J_out[2, 2] = grho * s[6]
        J_out[0, 1] = grho * s[7]
        J_out[1, 0] = grho * s[7]
        J_out[0, 2] = grho * s[8]
        J_out[2, 0] = grho * s[8]
        J_out[1, 2] = grho * s[9]
        J_out[2, 1] = grho * s[9]
    return 0.5 * grho * s[3], -s[10]


@njit(cache=True, fastmath=False, error_model="numpy")
def point_field(verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out):
    """Single-point kernel: fills g_out (3,) km/s^2 and J_out (3,3) 1/s^2 at (x, y, z) km.

    Returns the potential U, km^2/s^2."""
    u, _ = _point(verts, faces, edges, E, normals, grho, x, y, z, True, g_out, J_out)
    return u


@njit(cache=True, fastmath=False, error_model="numpy")
def point_accel(verts, faces, edges, E, normals, grho, x, y, z, g_out, J_out):
    """Acceleration only: fills g_out (3,) km/s^2 at (x, y, z) km with the arithmetic of
    :func:`point_field` (the same g, bit for bit), without the potential and the gravity gradient
    (J_out is left as it is; the argument keeps the point-kernel signature).  Returns 0."""
    _point(verts, faces, edges, E, normals, grho, x, y, z, False, g_out, J_out)
    return 0.0


def batch_coefficients(verts, faces, edges, E, normals):
    """Per-edge and per-face constant rows for the batched evaluation (expanded form r = v - p).

    CE (ne, 10): [E (xx yy zz xy xz yz), E v_a (3), v_a.E.v_a];
    CF (nf, 10): [n n (6), c n (3), c^2] with c = n.v_1.
    Edge geometry EG (ne, 4): [unit direction (3), length km].
    """
    va = verts[edges[:, 0]]
    d = verts[edges[:, 1]] - va
    el = np.linalg.norm(d, axis=1)
    EG = np.concatenate([d / el[:, None], el[:, None]], axis=1)
    M = np.empty((len(E), 3, 3))
    M[:, 0, 0], M[:, 1, 1], M[:, 2, 2] = E[:, 0], E[:, 1], E[:, 2]
    M[:, 0, 1] = M[:, 1, 0] = E[:, 3]
    M[:, 0, 2] = M[:, 2, 0] = E[:, 4]
    M[:, 1, 2] = M[:, 2, 1] = E[:, 5]
    Ev = np.einsum("kij,kj->ki", M, va)
    CE = np.concatenate([E, Ev, np.einsum("ki,ki->k", va, Ev)[:, None]], axis=1)
    n = normals
    c = np.einsum("ki,ki->k", n, verts[faces[:, 0]])
    nn = np.stack([n[:, 0] ** 2, n[:, 1] ** 2, n[:, 2] ** 2, n[:, 0] * n[:, 1], n[:, 0] * n[:, 2],
                   n[:, 1] * n[:, 2]], axis=1)
    CF = np.concatenate([nn, c[:, None] * n, (c * c)[:, None]], axis=1)
    return (np.ascontiguousarray(CE), np.ascontiguousarray(CF), np.ascontiguousarray(EG))


# Branch-free log and atan2 for both kernels: no library call, so that LLVM vectorizes the edge and face
# loops (across the batch's points, across a block of edges or faces at one point).  Both are within about
# one unit in the last place of the correctly rounded value (polynomial error below 0.01 ulp; the rest is the
# rounding of the argument reduction), so the field differs from one evaluated with the C library's
# log/atan2 at the rounding level only.  Coefficients: Chebyshev fits (50-digit arithmetic) of
# (atan(z)/z - 1)/z^2 on z^2 in [0, tan^2(pi/8)] and of (2 atanh(s)/s - 2)/s^2 on s^2 in
# [0, ((sqrt 2 - 1)/(sqrt 2 + 1))^2].
_A0, _A1, _A2, _A3, _A4, _A5, _A6, _A7, _A8, _A9, _A10, _A11 = (
    -0.3333333333333333, 0.19999999999999804, -0.14285714285659828, 0.11111111105155447,
    -0.09090908753500877, 0.07692296375032143, -0.06666424885738255, 0.05878928997834775,
    -0.05230454270650244, 0.04551593220626549, -0.034570561981427744, 0.016285756855221028)
_L0, _L1, _L2, _L3, _L4, _L5, _L6, _L7 = (
    0.6666666666666666, 0.4000000000000088, 0.28571428570803614, 0.22222222391713917,
    0.18181795640132906, 0.15386239702814658, 0.13268773138656886, 0.13086626147840102)
_TAN_PI_8 = 0.41421356237309503
_SQRT2 = 1.4142135623730951
_LN2_HI = 0.6931471803691238  # 32 significant bits: e * _LN2_HI is exact for |e| < 2^20
_LN2_LO = 1.9082149292705877e-10
# multiples of pi/4 as a rounded value and its remainder
_PI_4_HI, _PI_4_LO = 0.7853981633974483, 3.061616997868383e-17
_PI_2_HI, _PI_2_LO = 1.5707963267948966, 6.123233995736766e-17
_PI3_4_HI, _PI3_4_LO = 2.356194490192345, 9.184850993605148e-17
_PI_HI, _PI_LO = 3.141592653589793, 1.2246467991473532e-16
_MANT = (1 << 52) - 1
_ONE_BITS = 1023 << 52


@intrinsic
def _bits(typingctx, x):
    """The IEEE-754 bits of a float64 as an int64 (a register bitcast)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose IEEE-754 bits are the int64 i (a register bitcast)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


@njit(cache=True, fastmath=False, error_model="numpy")
def vlog(q):
    """Natural log of a positive normal float64 q (dimensionless), branch-free; about 1 ulp."""
    b = _bits(q)
    e = (b >> 52) - 1023
    m = _from_bits((b & _MANT) | _ONE_BITS)  # q = m 2^e, m in [1, 2)
    big = m > _SQRT2
    m = 0.5 * m if big else m  # m in [sqrt(1/2), sqrt 2)
    dk = float(e + 1) if big else float(e)
    f = m - 1.0  # exact
    s = f / (2.0 + f)
    z = s * s
    p = _L0 + z * (_L1 + z * (_L2 + z * (_L3 + z * (_L4 + z * (_L5 + z * (_L6 + z * _L7))))))
    hfsq = 0.5 * f * f
    # log(1 + f) = 2 atanh(s) = f - hfsq + s (hfsq + z p)
    return dk * _LN2_HI + (f - (hfsq - (s * (hfsq + z * p) + dk * _LN2_LO)))


@njit(cache=True, fastmath=False, error_model="numpy")
def vatan2(y, x):
    """atan2(y, x) in (-pi, pi], rad, branch-free, for y != 0 (the face kernel's case); about 1 ulp."""
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    hi = ay if swap else ax
    lo = ax if swap else ay
    big = lo > _TAN_PI_8 * hi
    # z = t or (t - 1)/(t + 1) with t = lo/hi, so that |z| <= tan(pi/8); atan(t) = atan(z) + (pi/4 if big)
    z = (lo - hi) / (lo + hi) if big else lo / hi
    z2 = z * z
    p = _A0 + z2 * (_A1 + z2 * (_A2 + z2 * (_A3 + z2 * (_A4 + z2 * (_A5 + z2 * (
        _A6 + z2 * (_A7 + z2 * (_A8 + z2 * (_A9 + z2 * (_A10 + z2 * _A11))))))))))
    a = z + z * (z2 * p)
    # the angle of (|x|, |y|) is off + atan(z) (off - atan(z) if swap); x < 0 mirrors it to pi - angle
    neg = x < 0.0
    a = -a if swap != neg else a
    if big:
        ohi = _PI3_4_HI if neg else _PI_4_HI
        olo = _PI3_4_LO if neg else _PI_4_LO
    else:
        ohi = _PI_2_HI if swap else (_PI_HI if neg else 0.0)
        olo = _PI_2_LO if swap else (_PI_LO if neg else 0.0)
    r = ohi + (a + olo)
    return -r if y < 0.0 else r


@njit(inline="always", fastmath=False, error_model="numpy")
def _solid_angle(x1, y1, z1, r1, x2, y2, z2, r2, x3, y3, z3, r3):
    """Signed solid angle (sr) of a face seen from the point, from the face's vertex vectors (km) relative
    to the point and their lengths (Van Oosterom & Strackee's formula, 2 atan2(r1.(r2 x r3), ...)); 0 on
    the face's plane (F_f r_f = 0 there, w_f -> the mean of the one-sided limits).  Inlined into both
    kernels, so that their loops stay vectorizable."""
    num = x1 * (y2 * z3 - z2 * y3) + y1 * (z2 * x3 - x2 * z3) + z1 * (x2 * y3 - y2 * x3)
    r123 = r1 * r2 * r3
    dn = (
        r123
        + r1 * (x2 * x3 + y2 * y3 + z2 * z3)
        + r2 * (x3 * x1 + y3 * y1 + z3 * z1)
        + r3 * (x1 * x2 + y1 * y2 + z1 * z2)
    )
    return 2.0 * vatan2(num, dn) if abs(num) > _FACE_TOL * r123 else 0.0


_B = 16  # points per vectorised batch


@njit(cache=True, fastmath=False, error_model="numpy")
def _batch(verts, faces, edges, EG, CE, CF, grho, P, i0, i1, U, g, J, W):
    nb = i1 - i0
    nv = verts.shape[0]
    r4 = np.empty((nv, 4, _B))  # one block per vertex: x, y, z, |r| of the batch's points
    rx = r4[:, 0, :]
    ry = r4[:, 1, :]
    rz = r4[:, 2, :]
    rn = r4[:, 3, :]
    px = np.zeros(_B)
    py = np.zeros(_B)
    pz = np.zeros(_B)
    for b in range(nb):
        px[b] = P[i0 + b, 0]
        py[b] = P[i0 + b, 1]
        pz[b] = P[i0 + b, 2]
    for b in range(nb, _B):  # pad with a copy of the first point
        px[b] = px[0]
        py[b] = py[0]
        pz[b] = pz[0]
    for i in range(nv):
        vx = verts[i, 0]
        vy = verts[i, 1]
        vz = verts[i, 2]
        for b in range(_B):
            dx = vx - px[b]
            dy = vy - py[b]
            dz = vz - pz[b]
            rx[i, b] = dx
            ry[i, b] = dy
            rz[i, b] = dz
            rn[i, b] = math.sqrt(dx * dx + dy * dy + dz * dz)
    se = np.zeros((10, _B))
    for k in range(edges.shape[0]):
        ia = edges[k, 0]
        ib = edges[k, 1]
        ux = EG[k, 0]
        uy = EG[k, 1]
        uz = EG[k, 2]
        el = EG[k, 3]
        tol = _EDGE_TOL * el
        c0 = CE[k, 0]
        c1 = CE[k, 1]
        c2 = CE[k, 2]
        c3 = CE[k, 3]
        c4 = CE[k, 4]
        c5 = CE[k, 5]
        c6 = CE[k, 6]
        c7 = CE[k, 7]
        c8 = CE[k, 8]
        c9 = CE[k, 9]
        for b in range(_B):
            ax = rx[ia, b]
            ay = ry[ia, b]
            az = rz[ia, b]
            ra = rn[ia, b]
            rb = rn[ib, b]
            t1 = ax * ux + ay * uy + az * uz
            t2 = t1 + el
            cx = ay * uz - az * uy
            cy = az * ux - ax * uz
            cz = ax * uy - ay * ux
            d2 = cx * cx + cy * cy + cz * cz
            pa = ra + t1 if t1 >= 0.0 else d2 / (ra - t1)
            pb = rb - t2 if t2 <= 0.0 else d2 / (rb + t2)
            den = pa + pb
            le = vlog((ra + rb + el) / den if den > tol else 1.0)  # vlog(1) = +0
            se[0, b] += c0 * le
            se[1, b] += c1 * le
            se[2, b] += c2 * le
            se[3, b] += c3 * le
            se[4, b] += c4 * le
            se[5, b] += c5 * le
            se[6, b] += c6 * le
            se[7, b] += c7 * le
            se[8, b] += c8 * le
            se[9, b] += c9 * le
    sf = np.zeros((10, _B))
    ws = np.zeros(_B)
    for f in range(faces.shape[0]):
        i1_ = faces[f, 0]
        i2_ = faces[f, 1]
        i3_ = faces[f, 2]
        c0 = CF[f, 0]
        c1 = CF[f, 1]
        c2 = CF[f, 2]
        c3 = CF[f, 3]
        c4 = CF[f, 4]
        c5 = CF[f, 5]
        c6 = CF[f, 6]
        c7 = CF[f, 7]
        c8 = CF[f, 8]
        c9 = CF[f, 9]
        for b in range(_B):
            x1 = rx[i1_, b]
            y1 = ry[i1_, b]
            z1 = rz[i1_, b]
            x2 = rx[i2_, b]
            y2 = ry[i2_, b]
            z2 = rz[i2_, b]
            x3 = rx[i3_, b]
            y3 = ry[i3_, b]
            z3 = rz[i3_, b]
            r1 = rn[i1_, b]
            r2 = rn[i2_, b]
            r3 = rn[i3_, b]
            w = _solid_angle(x1, y1, z1, r1, x2, y2, z2, r2, x3, y3, z3, r3)
            ws[b] += w
            sf[0, b] += c0 * w
            sf[1, b] += c1 * w
            sf[2, b] += c2 * w
            sf[3, b] += c3 * w
            sf[4, b] += c4 * w
            sf[5, b] += c5 * w
            sf[6, b] += c6 * w
            sf[7, b] += c7 * w
            sf[8, b] += c8 * w
            sf[9, b] += c9 * w
    for b in range(nb):
        x = px[b]
        y = py[b]
        z = pz[b]
        # S = sum_e L E - sum_f w F (symmetric), s = sum_e L E v - sum_f w c n, q = sum_e L vEv - sum_f w c^2
        sxx = se[0, b] - sf[0, b]
        syy = se[1, b] - sf[1, b]
        szz = se[2, b] - sf[2, b]
        sxy = se[3, b] - sf[3, b]
        sxz = se[4, b] - sf[4, b]
        syz = se[5, b] - sf[5, b]
        s0 = se[6, b] - sf[6, b]
        s1 = se[7, b] - sf[7, b]
        s2 = se[8, b] - sf[8, b]
        q = se[9, b] - sf[9, b]
        spx = sxx * x + sxy * y + sxz * z
        spy = sxy * x + syy * y + syz * z
        spz = sxz * x + syz * y + szz * z
        i = i0 + b
        # sum L E r = s - S p ;  sum L r.E.r = q - 2 p.s + p.S.p
        g[i, 0] = -grho * (s0 - spx)
        g[i, 1] = -grho * (s1 - spy)
        g[i, 2] = -grho * (s2 - spz)
        U[i] = 0.5 * grho * (q - 2.0 * (x * s0 + y * s1 + z * s2) + (x * spx + y * spy + z * spz))
        J[i, 0, 0] = grho * sxx
        J[i, 1, 1] = grho * syy
        J[i, 2, 2] = grho * szz
        J[i, 0, 1] = grho * sxy
        J[i, 1, 0] = grho * sxy
        J[i, 0, 2] = grho * sxz
        J[i, 2, 0] = grho * sxz
        J[i, 1, 2] = grho * syz
        J[i, 2, 1] = grho * syz
        W[i] = ws[b]


@njit(parallel=True, fastmath=False, cache=True, error_model="numpy")
def _field_batched(verts, faces, edges, EG, CE, CF, grho, P, U, g, J, W):
    n = P.shape[0]
    nbatch = (n + _B - 1) // _B
    for ib in prange(nbatch):
        i0 = ib * _B
        i1 = min(n, i0 + _B)
        _batch(verts, faces, edges, EG, CE, CF, grho, P, i0, i1, U, g, J, W)


@njit(parallel=True, fastmath=False, cache=True, error_model="numpy")
def field_scalar(verts, faces, edges, E, normals, grho, P, U, g, J, W):
    for i in prange(P.shape[0]):
        u, w = _point(verts, faces, edges, E, normals, grho, P[i, 0], P[i, 1], P[i, 2], True, g[i], J[i])
        U[i] = u
        W[i] = w


class PolyhedralGravity:
    """Exact gravity of a constant-density polyhedron (Werner & Scheeres 1996).

    shape: closed outward-oriented :class:`hoplib.models.body.Shape` (vertices in km).
    density_kg_m3: bulk density, kg/m^3.
    All evaluation methods take P (n, 3) or (3,) in km.
    Conventions: U > 0, g = grad U points toward the body.
    """

    def __init__(self, shape: Shape, density_kg_m3: float = 2670.0) -> None:
        if not (np.isfinite(density_kg_m3) and density_kg_m3 > 0):
            raise ValueError(f"density_kg_m3 must be a positive finite number, got {density_kg_m3!r}")
        self.shape = shape
        self.density_kg_m3 = float(density_kg_m3)
        #: G rho, 1/s^2
        self.grho = G_KM3_KG_S2 * self.density_kg_m3 * 1e9
        self.edges, self.E, self.normals = polyhedron_dyads(shape)
        self._verts = np.ascontiguousarray(shape.vertices, dtype=np.float64)
        self._faces = np.ascontiguousarray(shape.faces, dtype=np.int64)
        #: njit single-point kernel: ``kernel(*kernel_args, x, y, z, g_out, J_out) -> U``
        self.kernel = point_field
        self.kernel_args = (self._verts, self._faces, self.edges, self.E, self.normals, self.grho)
        self._CE, self._CF, self._EG = batch_coefficients(
            self._verts, self._faces, self.edges, self.E, self.normals
        )

    @property
    def mu(self) -> float:
        """G rho V, km^3/s^2."""
        return self.grho * self.shape.volume

    @staticmethod
    def _points(P) -> np.ndarray:
        P = np.asarray(P, dtype=np.float64)
        if P.ndim == 1:
            P = P.reshape(1, -1)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3) km, got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError("points contain NaN or infinite coordinates")
        return np.ascontiguousarray(P)

    def evaluate(self, P) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(U (n,) km^2/s^2, g (n,3) km/s^2, J (n,3,3) 1/s^2, solid-angle sum (n,) sr) at P (n,3) km."""
        P = self._points(P)
        n = len(P)
        U = np.empty(n)
        W = np.empty(n)
        g = np.empty((n, 3))
        J = np.empty((n, 3, 3))
        args = (self._verts, self._faces, self.edges, self._EG, self._CE, self._CF, self.grho)
        _field_batched(*args, P, U, g, J, W)
        return U, g, J, W

    def field(self, P) -> tuple[np.ndarray, np.ndarray]:
        """(g (n,3) km/s^2, J = dg/dr (n,3,3) 1/s^2) at P (n,3) km, in one pass."""
        _, g, J, _ = self.evaluate(P)
        return g, J

    def acceleration(self, P) -> np.ndarray:
        """g = grad U, (n,3) km/s^2, at P (n,3) km."""
        return self.evaluate(P)[1]

    def potential(self, P) -> np.ndarray:
        """U, (n,) km^2/s^2 (positive), at P (n,3) km."""
        return self.evaluate(P)[0]

    def gradient(self, P) -> np.ndarray:
        """dg/dr, (n,3,3) 1/s^2, at P (n,3) km."""
        return self.evaluate(P)[2]

    def inside(self, P) -> np.ndarray:
        """(n,) bool: P strictly inside the polyhedron (solid-angle sum > 2 pi)."""
        return self.evaluate(P)[3] > 2.0 * np.pi
