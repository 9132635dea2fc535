"""Spherical-harmonic gravity: NEAR15A reader, Cunningham evaluation, polyhedron coefficients.

References: closed-form second-degree coefficients of a homogeneous box and triaxial ellipsoid (from the
inertia integrals; e.g. Scheeres, *Orbital Motion in Strongly Perturbed Environments*, 2012, Sec. 2.4),
scipy's associated Legendre functions (an independent evaluation of the series), the exact polyhedral
gravity (Werner & Scheeres 1996, ``hoplib.models.gravity.polyhedron``) far out, and the NEAR15A PDS label.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import find_data

from hoplib.models.body import Shape
from hoplib.models.gravity.polyhedron import PolyhedralGravity
from hoplib.models.gravity.sh import (
    SHField,
    SHFormatError,
    brillouin_radius_km,
    normalization,
    polyhedron_coefficients,
    read_near15a,
    sphere_points,
)


def box(a: float, b: float, c: float, shift=(0.0, 0.0, 0.0)) -> Shape:
    """Box of half-sides a, b, c (km) centred at ``shift``, 12 outward triangles."""
    v = np.array([[x, y, z] for x in (-a, a) for y in (-b, b) for z in (-c, c)]) + np.asarray(shift)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = []
    for p, q, r, s in quads:
        f += [(p, q, r), (p, r, s)]
    sh = Shape(v, np.array(f, dtype=np.int64))
    sh.validate()
    return sh


def icosphere(level: int, axes=(1.0, 1.0, 1.0)) -> Shape:
    """Subdivided icosahedron projected on the unit sphere, then scaled by ``axes`` (km)."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
         [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11],
         [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(level):
        mid: dict = {}

        def midpoint(i, j, mid=mid):
            k = (min(i, j), max(i, j))
            if k not in mid:
                p = verts[i] + verts[j]
                verts.append(p / np.linalg.norm(p))
                mid[k] = len(verts) - 1
            return mid[k]

        nf = []
        for a, b, c in f:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            nf += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = nf
    sh = Shape(np.array(verts) * np.asarray(axes), np.array(f, dtype=np.int64))
    sh.validate()
    return sh


def test_box_second_degree_closed_form():
    """Box of half-sides a, b, c: C20 = (2c^2 - a^2 - b^2)/(6 R^2), C22 = (a^2 - b^2)/(12 R^2) (unnormalized),
    and every odd-degree and (2,1), (2,2)-sine term vanishes by symmetry."""
    a, b, c, R = 3.0, 2.0, 1.0, 4.0
    f = polyhedron_coefficients(box(a, b, c), 6, R)
    assert f.C[0, 0] == pytest.approx(1.0, abs=1e-13)
    c20 = (2 * c * c - a * a - b * b) / (6 * R * R)
    assert f.C[2, 0] * normalization(2, 0) == pytest.approx(c20, rel=1e-12)
    assert f.C[2, 2] * normalization(2, 2) == pytest.approx((a * a - b * b) / (12 * R * R), rel=1e-12)
    assert np.max(np.abs(f.C[1::2])) < 1e-14 and np.max(np.abs(f.S)) < 1e-14
    assert abs(f.C[2, 1]) < 1e-14
    assert f.gm_km3_s2 == pytest.approx(6.67430e-20 * 2670.0e9 * 8 * a * b * c, rel=1e-12)


def test_box_degree_one_is_centroid():
    """Degree 1 of a shifted box: sqrt(3) R (C11, S11, C10) = centre of mass (km)."""
    shift = np.array([0.3, -0.2, 0.5])
    f = polyhedron_coefficients(box(3.0, 2.0, 1.0, shift), 3, 5.0)
    np.testing.assert_allclose(f.center_of_mass_km(), shift, atol=1e-13)


def test_sphere_gives_only_c00():
    """A polyhedral sphere: C00 = 1 and all of degree 1..6 vanish as the mesh is refined (they are the mesh's
    departure from the sphere: icosahedral symmetry kills degrees 1-5, degree 6 shrinks ~4x per level)."""
    worst = []
    for level in (2, 3):
        f = polyhedron_coefficients(icosphere(level, (2.0, 2.0, 2.0)), 6, 2.0)
        assert f.C[0, 0] == pytest.approx(1.0, abs=1e-13)
        rest = np.abs(np.concatenate([f.C[1:].ravel(), f.S.ravel()]))
        assert np.max(np.abs(np.concatenate([f.C[1:6].ravel(), f.S[:6].ravel()]))) < 1e-12
        worst.append(rest.max())
    assert worst[1] < 1e-3 and worst[1] < worst[0] / 3.0


def test_ellipsoid_second_degree_closed_form():
    """Homogeneous triaxial ellipsoid: C20 = (2c^2 - a^2 - b^2)/(10 R^2), C22 = (a^2 - b^2)/(20 R^2)
    (unnormalized); the polyhedral approximation converges to them (error ~ h^2)."""
    a, b, c, R = 3.0, 2.0, 1.5, 3.0
    c20 = (2 * c * c - a * a - b * b) / (10 * R * R)
    c22 = (a * a - b * b) / (20 * R * R)
    errs = []
    for level in (3, 4):
        f = polyhedron_coefficients(icosphere(level, (a, b, c)), 4, R)
        e20 = abs(f.C[2, 0] * normalization(2, 0) - c20) / abs(c20)
        e22 = abs(f.C[2, 2] * normalization(2, 2) - c22) / abs(c22)
        errs.append(max(e20, e22))
    assert errs[1] < 2e-3 and errs[1] < errs[0] / 3.0


def _scipy_potential(f: SHField, p: np.ndarray) -> float:
    """The series summed with scipy.special.lpmv (Condon-Shortley phase removed): independent evaluation."""
    sp = pytest.importorskip("scipy.special")
    r = np.linalg.norm(p)
    lat = math.asin(p[2] / r)
    lon = math.atan2(p[1], p[0])
    u = 0.0
    for n in range(f.degree + 1):
        for m in range(n + 1):
            pnm = (-1) ** m * sp.lpmv(m, n, math.sin(lat)) * normalization(n, m)
            trig = f.C[n, m] * math.cos(m * lon) + f.S[n, m] * math.sin(m * lon)
            u += (f.ref_radius_km / r) ** n * pnm * trig
    return f.gm_km3_s2 / r * u


def _random_field(degree: int, seed: int = 1) -> SHField:
    rng = np.random.default_rng(seed)
    C = np.tril(rng.normal(0, 0.05, (degree + 1, degree + 1)))
    S = np.tril(rng.normal(0, 0.05, (degree + 1, degree + 1)))
    S[:, 0] = 0.0
    C[0, 0] = 1.0
    z = np.zeros_like(C)
    return SHField(4.46e-4, 16.0, C, S, z, z, 0.0, 0.0, "random")


def test_potential_matches_scipy_legendre_and_gradient_is_its_derivative():
    f = _random_field(8)
    pts = np.array([[20.0, 5.0, 3.0], [-3.0, 18.0, -9.0], [1.0, -2.0, 25.0], [0.0, 0.0, -30.0]])
    U, g = f.evaluate(pts)
    for p, u in zip(pts, U, strict=True):
        assert u == pytest.approx(_scipy_potential(f, p), rel=1e-12)
    h = 1e-3
    for k, e in enumerate(np.eye(3)):
        fd = (f.potential(pts + h * e) - f.potential(pts - h * e)) / (2 * h)
        np.testing.assert_allclose(g[:, k], fd, rtol=1e-7, atol=1e-9 * np.abs(g).max())


def test_degree_zero_is_point_mass():
    f = _random_field(4)
    p = np.array([[30.0, -10.0, 7.0]])
    r = np.linalg.norm(p)
    np.testing.assert_allclose(f.acceleration(p, degree=0), -f.gm_km3_s2 * p / r**3, rtol=1e-14)


def test_polyhedron_expansion_matches_exact_polyhedral_gravity_far_out(shape):
    """Outside the Brillouin sphere the degree-L expansion of the polyhedron converges to its exact
    (Werner-Scheeres) gravity; the error shrinks with degree and with radius."""
    rb = brillouin_radius_km(shape)
    f = polyhedron_coefficients(shape, 8, 16.0)
    grav = PolyhedralGravity(shape, 2670.0)
    assert f.gm_km3_s2 == pytest.approx(grav.mu, rel=1e-12)
    for fac in (1.5, 2.0):
        P = sphere_points(300, fac * rb)
        ge = grav.acceleration(P)
        errs = [np.max(np.linalg.norm(f.acceleration(P, L) - ge, axis=1)) / np.max(np.linalg.norm(ge, axis=1))
                for L in (0, 2, 4, 6, 8)]
        assert all(b < a for a, b in zip(errs, errs[1:], strict=False)), errs
        assert errs[-1] < (5e-3 if fac < 2.0 else 5e-4)  # measured 3.3e-3, 2.2e-4


def test_near15a_label_values_and_layout():
    f = read_near15a(find_data("n15acoeff.tab"))
    assert f.degree == 15 and f.C[0, 0] == 1.0
    assert f.gm_km3_s2 == 4.46275472004e-04 and f.gm_sigma_km3_s2 == 2.19591611330e-09
    assert f.ref_radius_km == 16.0
    assert f.C[2, 0] == -5.24618393097e-02 and f.S[2, 2] == -2.81095559016e-02
    assert f.C_sigma[2, 2] == 2.17880711503e-06 and f.S_sigma[2, 2] == 3.44958838024e-06
    np.testing.assert_array_equal(f.center_of_mass_km(), 0.0)  # degree 1 fixed: origin at the centre of mass


def test_near15a_refuses_points_inside_brillouin_sphere(shape):
    rb = brillouin_radius_km(shape)
    f = read_near15a(find_data("n15acoeff.tab")).with_min_radius(rb)
    f.acceleration([[rb * 1.01, 0.0, 0.0]])
    with pytest.raises(ValueError, match="inside the Brillouin sphere"):
        f.acceleration([[0.0, 0.0, 0.0 + 0.9 * rb]])


@pytest.mark.parametrize("damage", ["truncate", "duplicate", "garbage", "order", "nolabel"])
def test_near15a_corrupt_file(tmp_path, damage):
    src = find_data("n15acoeff.tab")
    lines = src.read_text().splitlines()
    label = src.with_suffix(".lbl").read_text()
    if damage == "truncate":
        lines = lines[:-3]
    elif damage == "duplicate":
        lines[5] = lines[4]
    elif damage == "garbage":
        lines[7] = lines[7][:30] + "x.y" + lines[7][33:]
    elif damage == "order":
        lines[3] = "    2    3" + lines[3][10:]
    p = tmp_path / "n15acoeff.tab"
    p.write_text("\n".join(lines) + "\n")
    if damage != "nolabel":
        (tmp_path / "n15acoeff.lbl").write_text(label)
        with pytest.raises(SHFormatError, match="n15acoeff.tab"):
            read_near15a(p)
    else:
        with pytest.raises(FileNotFoundError, match="label"):
            read_near15a(p)
