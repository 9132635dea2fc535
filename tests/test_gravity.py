"""Exact polyhedral gravity: references are the polyhedral-gravity package (Tsoulis line-integral
formulation, independent code), the closed-form rectangular-prism potential/attraction (Nagy et al. 2000),
Poisson's equation, the point-mass far field, and finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hoplib.bench.gravity import surface_points
from hoplib.models.body import G_KM3_KG_S2, Shape
from hoplib.models.gravity.polyhedron import (
    PolyhedralGravity,
    field_scalar,
    point_accel,
    point_field,
    vatan2,
    vlog,
)

RHO = 2670.0


@pytest.fixture(scope="module")
def shape(core_shape):
    """The mesh under test: the paper's Eros model, or the committed stand-in without the PDS files."""
    return core_shape


@pytest.fixture(scope="module")
def grav(shape) -> PolyhedralGravity:
    return PolyhedralGravity(shape, RHO)


def unit_cube(side: float = 1.0) -> Shape:
    v = np.array([[x, y, z] for x in (0.0, side) for y in (0.0, side) for z in (0.0, side)])
    # outward, counter-clockwise seen from outside; vertex index = 4x + 2y + z
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = []
    for a, b, c, d in quads:
        f += [(a, b, c), (a, c, d)]
    s = Shape(v, np.array(f, dtype=np.int64))
    s.validate()
    return s


def prism_field(p: np.ndarray, lo: np.ndarray, hi: np.ndarray, grho: float):
    """Closed-form potential and attraction of a homogeneous rectangular prism (Nagy, Papp & Benedek 2000,
    J. Geodesy 74, 552, eqs. 14-16): U = G rho sum (-1)^(i+j+k) [xy ln(z+r) + yz ln(x+r) + zx ln(y+r)
    - x^2/2 atan(yz/(xr)) - y^2/2 atan(zx/(yr)) - z^2/2 atan(xy/(zr))], with x = corner - p."""
    U = 0.0
    g = np.zeros(3)
    for i, xs in enumerate((lo[0], hi[0])):
        for j, ys in enumerate((lo[1], hi[1])):
            for k, zs in enumerate((lo[2], hi[2])):
                x, y, z = xs - p[0], ys - p[1], zs - p[2]
                r = np.sqrt(x * x + y * y + z * z)
                sgn = (-1.0) ** (i + j + k + 1)  # upper corner minus lower corner
                U += sgn * (
                    x * y * np.log(z + r) + y * z * np.log(x + r) + z * x * np.log(y + r)
                    - 0.5 * x * x * np.arctan(y * z / (x * r))
                    - 0.5 * y * y * np.arctan(z * x / (y * r))
                    - 0.5 * z * z * np.arctan(x * y / (z * r))
                )
                # g = grad_p U = -(d/dx of the kernel), since x = corner - p
                g[0] -= sgn * (y * np.log(z + r) + z * np.log(y + r) - x * np.arctan(y * z / (x * r)))
                g[1] -= sgn * (z * np.log(x + r) + x * np.log(z + r) - y * np.arctan(z * x / (y * r)))
                g[2] -= sgn * (x * np.log(y + r) + y * np.log(x + r) - z * np.arctan(x * y / (z * r)))
    return grho * U, grho * g


def test_matches_polyhedral_gravity_package(shape, grav):
    """Reference: polyhedral-gravity 3.x (Tsoulis 2012 formulation) on the same mesh, km and kg/km^3.
    1200 points from 50 m to 100 km above the surface."""
    pg = pytest.importorskip("polyhedral_gravity")
    P = surface_points(shape, 1200, 0.05, 100.0, seed=3)
    poly = pg.Polyhedron(
        (shape.vertices, shape.faces), RHO * 1e9,
        integrity_check=pg.PolyhedronIntegrity.DISABLE, metric_unit=pg.MetricUnit.KILOMETER,
    )
    res = pg.GravityEvaluable(poly)(P)
    Ur = np.array([r[0] for r in res])
    gr = np.array([r[1] for r in res])
    t = np.array([r[2] for r in res])  # Vxx Vyy Vzz Vxy Vxz Vyz
    Jr = np.stack([t[:, [0, 3, 4]], t[:, [3, 1, 5]], t[:, [4, 5, 2]]], axis=1)
    U, g, J, _ = grav.evaluate(P)
    assert np.all(U > 0)
    eg = np.linalg.norm(g - gr, axis=1) / np.linalg.norm(gr, axis=1)
    eJ = np.linalg.norm(J - Jr, axis=(1, 2)) / np.linalg.norm(Jr, axis=(1, 2))
    eU = np.abs(U - Ur) / np.abs(Ur)
    assert eg.max() <= 1e-9, eg.max()
    assert eJ.max() <= 1e-7, eJ.max()
    assert eU.max() <= 1e-9, eU.max()
    # g points toward the body: it has a negative component along the outward radial direction
    assert np.all(np.einsum("ij,ij->i", g, P - shape.centroid) < 0)


def test_single_point_kernel_matches_batched(shape, grav):
    """Reference: the batched (expanded-form) evaluator vs the relative-vector single-point kernel."""
    P = surface_points(shape, 64, 0.05, 50.0, seed=4)
    g1, J1 = grav.field(P)
    n = len(P)
    U2, W2, g2, J2 = np.empty(n), np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
    field_scalar(*grav.kernel_args, P, U2, g2, J2, W2)
    np.testing.assert_allclose(g1, g2, rtol=0, atol=1e-12 * np.abs(g2).max())
    np.testing.assert_allclose(J1, J2, rtol=0, atol=1e-12 * np.abs(J2).max())
    go, Jo = np.empty(3), np.empty((3, 3))
    u = grav.kernel(*grav.kernel_args, *P[5], go, Jo)
    np.testing.assert_allclose(go, g2[5], rtol=1e-13)
    np.testing.assert_allclose(Jo, J2[5], rtol=1e-12, atol=1e-14 * np.abs(Jo).max())
    assert u == pytest.approx(U2[5], rel=1e-13)


def test_batched_matches_point_kernel_near_the_surface(shape, grav):
    """Reference: the single-point kernel (relative vectors instead of the expanded form) point by point on
    hop-like points 50 m to 3 km up, on mesh vertices (the mission sites) and inside: U, g and the solid-angle
    sum to rounding, J too off the vertices (on a vertex J diverges and the two kernels keep different finite
    parts)."""
    rng = np.random.default_rng(14)
    f = rng.integers(0, len(shape.faces), 50)
    w = rng.dirichlet(np.ones(3), 50)
    inside = np.einsum("ni,nij->nj", w, shape.face_vertices[f]) - 0.1 * shape.face_normals[f]
    P = np.vstack([surface_points(shape, 300, 0.05, 3.0, seed=15), shape.vertices[::40], inside])
    nv = len(shape.vertices[::40])
    U1, g1, J1, W1 = grav.evaluate(P)
    g2, J2 = np.empty(3), np.empty((3, 3))
    for i, p in enumerate(P):
        u2 = point_field(*grav.kernel_args, *p, g2, J2)
        assert abs(U1[i] - u2) <= 1e-12 * abs(u2)
        assert np.linalg.norm(g1[i] - g2) <= 1e-12 * np.linalg.norm(g2)
        if not 300 <= i < 300 + nv:
            assert np.linalg.norm(J1[i] - J2) <= 1e-12 * np.linalg.norm(J2)
    assert np.all(np.abs(W1[-50:] - 4 * np.pi) < 1e-12)
    assert np.all(np.abs(W1[:300]) < 1e-12)


def test_branch_free_log_and_atan2_to_the_ulp():
    """Reference: math.log and math.atan2.  The batched kernel's own log and atan2 are within 2 ulp of them
    over the kernel's arguments: log of 1 + 1e-13 .. 1e12 and of [0.7, 1.5]; atan2 in all four quadrants,
    |y/x| from 1e-10 to 1e10, and x = +-0."""
    rng = np.random.default_rng(16)
    q = np.concatenate([1 + np.exp(rng.uniform(np.log(1e-13), 0, 2000)), np.exp(rng.uniform(0, 28, 2000)),
                        rng.uniform(0.7, 1.5, 2000), [1.0, 2.0, 0.5, np.sqrt(2.0)]])
    for x in q:
        ref = math.log(x)
        assert abs(vlog(x) - ref) <= 2 * np.spacing(abs(ref)), x
    assert vlog(1.0) == 0.0
    y = rng.normal(size=4000) * np.exp(rng.uniform(-12, 12, 4000))
    x = rng.normal(size=4000) * np.exp(rng.uniform(-12, 12, 4000))
    y = np.concatenate([y, [1.0, -1.0, 2.0, -3.0, 1.0, -1.0]])
    x = np.concatenate([x, [0.0, 0.0, -0.0, -0.0, 1.0, -1.0]])
    for a, b in zip(y, x, strict=True):
        ref = math.atan2(a, b)
        assert abs(vatan2(a, b) - ref) <= 2 * np.spacing(abs(ref)), (a, b)


def test_acceleration_kernel_is_the_point_kernels_g(shape, grav):
    """The replay's acceleration-only kernel gives the single-point kernel's g bit for bit, also on the
    vertices (the mission sites) and next to them."""
    P = np.vstack([surface_points(shape, 64, 0.05, 50.0, seed=5), shape.vertices[:20],
                   shape.vertices[:20] + 1e-4])
    g1, J1, g2, J2 = np.empty(3), np.empty((3, 3)), np.empty(3), np.zeros((3, 3))
    for p in P:
        point_field(*grav.kernel_args, *p, g1, J1)
        point_accel(*grav.kernel_args, *p, g2, J2)
        assert np.array_equal(g1, g2)
    assert np.all(J2 == 0.0)  # the gradient argument is left as it is


def test_poisson_laplace(shape, grav):
    """Reference: Poisson's equation, trace(dg/dr) = -4 pi G rho inside, 0 outside."""
    rng = np.random.default_rng(6)
    f = rng.integers(0, len(shape.faces), 100)
    w = rng.dirichlet(np.ones(3), 100)
    base = np.einsum("ni,nij->nj", w, shape.face_vertices[f])
    inside = base - rng.uniform(0.02, 0.3, 100)[:, None] * shape.face_normals[f]
    inside = np.vstack([inside, shape.centroid[None, :]])
    _, _, J, W = grav.evaluate(inside)
    inn = W > 2 * np.pi
    assert inn.sum() >= 90
    tr = np.trace(J, axis1=1, axis2=2)
    np.testing.assert_allclose(tr[inn], -4 * np.pi * grav.grho, rtol=1e-11)
    out = surface_points(shape, 200, 0.05, 100.0, seed=7)
    _, _, J, W = grav.evaluate(out)
    assert np.all(np.abs(W) < 1e-9)
    assert np.all(np.abs(np.trace(J, axis1=1, axis2=2)) <= 1e-11 * np.linalg.norm(J, axis=(1, 2)).max())


def test_far_field_point_mass(shape, grav):
    """Reference: Newtonian point mass mu = G rho V at the centre of mass; the residual is the quadrupole
    (~(17 km / r)^2) at 1000 km and, at 10^4 km, shrinks further only if the mass centre is used."""
    assert grav.mu == pytest.approx(G_KM3_KG_S2 * RHO * 1e9 * shape.volume, rel=1e-15)
    assert 2400 < shape.volume < 2600  # Eros ~ 2500 km^3
    rng = np.random.default_rng(8)
    d = rng.normal(size=(100, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]

    def err(r: float, c: np.ndarray) -> float:
        P = d * r
        g = grav.acceleration(P)
        q = c - P
        gp = grav.mu * q / np.linalg.norm(q, axis=1)[:, None] ** 3
        return float(np.max(np.linalg.norm(g - gp, axis=1) / np.linalg.norm(gp, axis=1)))

    e1000 = err(1000.0, shape.centroid)
    e1e4 = err(1e4, shape.centroid)
    assert e1000 < 3e-4
    assert e1e4 < 5e-6
    assert e1e4 < 0.1 * e1000  # ~ r^-2 decay
    assert err(1e4, np.zeros(3)) > 2 * e1e4  # the 0.05 km mass-centre offset is visible at 1e4 km


@pytest.mark.parametrize("where", ["outside", "inside"])
def test_unit_cube_vs_analytic_prism(where):
    """Reference: closed-form prism potential and attraction (Nagy et al. 2000) for a 1 km cube."""
    cube = unit_cube(1.0)
    gr = PolyhedralGravity(cube, RHO)
    rng = np.random.default_rng(9)
    if where == "outside":
        P = rng.uniform(-3, 4, size=(300, 3))
        P = P[np.max(np.abs(P - 0.5), axis=1) > 0.55][:100]
    else:
        P = rng.uniform(0.05, 0.95, size=(100, 3))
    U, g, J, _ = gr.evaluate(P)
    for i in range(len(P)):
        Ua, ga = prism_field(P[i], np.zeros(3), np.ones(3), gr.grho)
        assert U[i] == pytest.approx(Ua, rel=1e-11)
        np.testing.assert_allclose(g[i], ga, rtol=0, atol=1e-11 * np.linalg.norm(ga))


def test_gradient_is_derivative_of_acceleration(shape, grav):
    """Reference: central finite differences of g (step 1 m); J symmetric."""
    P = surface_points(shape, 30, 0.2, 20.0, seed=10)
    _, J = grav.field(P)
    h = 1e-3
    Jfd = np.empty_like(J)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        Jfd[:, :, k] = (grav.acceleration(P + e) - grav.acceleration(P - e)) / (2 * h)
    err = np.linalg.norm(J - Jfd, axis=(1, 2)) / np.linalg.norm(J, axis=(1, 2))
    assert err.max() < 1e-5
    np.testing.assert_array_equal(J, J.transpose(0, 2, 1))
    # and g is the derivative of U
    gfd = np.stack(
        [(grav.potential(P + e) - grav.potential(P - e)) / (2 * h) for e in np.eye(3) * h], axis=1
    )
    g = grav.acceleration(P)
    assert np.max(np.linalg.norm(g - gfd, axis=1) / np.linalg.norm(g, axis=1)) < 1e-6


def test_finite_on_vertices_edges_faces(shape, grav):
    """Reference: continuity of g (W&S: g is continuous everywhere) - the value on every vertex, edge midpoint
    and face centroid is finite and matches the value 1e-6 km away along the outward normal."""
    mids = 0.5 * (shape.vertices[grav.edges[:, 0]] + shape.vertices[grav.edges[:, 1]])
    for pts, nrm in (
        (shape.vertices, shape.vertex_normals),
        (mids, shape.vertex_normals[grav.edges[:, 0]]),
        (shape.face_centroids, shape.face_normals),
    ):
        U, g, J, W = grav.evaluate(pts)
        assert np.all(np.isfinite(U)) and np.all(np.isfinite(g)) and np.all(np.isfinite(J))
        g2 = grav.acceleration(pts + 1e-6 * nrm)
        rel = np.linalg.norm(g - g2, axis=1) / np.linalg.norm(g2, axis=1)
        assert rel.max() < 1e-5
    # the single-point kernel too, at a mission-site-like vertex
    go, Jo = np.empty(3), np.empty((3, 3))
    u = grav.kernel(*grav.kernel_args, *shape.vertices[0], go, Jo)
    assert np.isfinite(u) and np.all(np.isfinite(go)) and np.all(np.isfinite(Jo))


def test_bad_input(shape, grav):
    with pytest.raises(ValueError, match="shape"):
        grav.field(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="NaN"):
        grav.field(np.array([[np.nan, 0, 0]]))
    with pytest.raises(ValueError, match="density"):
        PolyhedralGravity(shape, -1.0)
