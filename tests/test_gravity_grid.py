"""Gravity grid: the reference is direct evaluation of the exact polyhedral gravity
(hoplib.models.gravity.polyhedron, itself
checked against polyhedral-gravity) at sampled points; continuity, save/load and mesh-identity checks."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from hoplib.models.body import Shape
from hoplib.models.gravity.grid.field import GravityGrid
from hoplib.models.gravity.grid.layout import OuterLevel
from hoplib.models.gravity.grid.store import GridMismatchError, load_grid, save_grid
from hoplib.models.gravity.polyhedron import PolyhedralGravity


def cube(half: float) -> Shape:
    v = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    s = Shape(v, np.array(f, dtype=np.int64), sha256="cube")
    s.validate()
    return s


def rel_err(grid, grav, P):
    ge, Je = grav.field(P)
    gg, Jg = grid.field(P)
    eg = np.linalg.norm(gg - ge, axis=1) / np.linalg.norm(ge, axis=1)
    eJ = np.linalg.norm(Jg - Je, axis=(1, 2)) / np.linalg.norm(Je, axis=(1, 2))
    return eg, eJ


def shell_points(half: float, lo: float, hi: float, n: int, seed: int) -> np.ndarray:
    """Points whose Chebyshev distance from a centred cube of half-size ``half`` is in [lo, hi], km."""
    rng = np.random.default_rng(seed)
    P = rng.uniform(-(half + hi), half + hi, size=(20 * n, 3))
    d = np.max(np.abs(P), axis=1) - half
    return P[(d >= lo) & (d <= hi)][:n]


@pytest.fixture(scope="module")
def cube_grav() -> PolyhedralGravity:
    return PolyhedralGravity(cube(1.0), 2670.0)


def test_error_scales_as_h4(cube_grav):
    """Reference: exact cube gravity.  Halving the spacing divides the g error by ~16 (cubic Hermite,
    4th order)
    and the J error by ~8 (its derivative).  Points 0.6-1.4 km from the cube (coarse level, spacing 2h)."""
    P = shell_points(1.0, 0.6, 1.4, 400, seed=1)
    e = []
    for h in (0.2, 0.1, 0.05):
        grid = GravityGrid.build(cube_grav, h, [2.5, 2.5, 2.5], coarse_factor=2, band_cells=0)
        eg, eJ = rel_err(grid, cube_grav, P)
        e.append((np.percentile(eg, 99), np.percentile(eJ, 99)))
    for (g1, j1), (g2, j2) in zip(e[:-1], e[1:], strict=True):
        assert g1 / g2 > 10.0, e
        assert j1 / j2 > 5.0, e
    assert e[-1][0] < 1e-5


def test_cube_surface_cells(cube_grav):
    """Reference: exact cube gravity down to 20 m above a face: the interior nodes hold the exterior field's
    continuation, so cells straddling the surface interpolate a smooth field."""
    grid = GravityGrid.build(cube_grav, 0.1, [2.5, 2.5, 2.5], coarse_factor=2, band_cells=1)
    rng = np.random.default_rng(2)
    P = rng.uniform(-0.7, 0.7, size=(300, 3))
    P[:, 2] = 1.0 + rng.uniform(0.02, 0.1, 300)  # above the +z face, away from its edges
    eg, _ = rel_err(grid, cube_grav, P)
    assert np.percentile(eg, 99) < 1e-4


@pytest.fixture(scope="module")
def eros_grid(shape):
    """Config spacing (0.1 km fine, 0.4 km coarse) with the fine level restricted to a 4 km box around the
    saddle site P1, and a box just holding the body, to stay quick."""
    grav = PolyhedralGravity(shape, 2670.0)
    c = np.array([-0.116, -3.076, 0.942])
    region = (c - 2.0, c + 2.0)
    grid = GravityGrid.build(
        grav, 0.1, [18.5, 9.5, 7.5], coarse_factor=4, band_cells=2, fine_region_km=region
    )
    return grav, grid, c


def test_eros_accuracy_targets(shape, eros_grid):
    """Reference: direct evaluation; targets p99 |dg|/|g| <= 1e-3 at 50 m - 1 km (fine level) and <= 1e-5
    beyond 1 km, with clearance from hoplib.models.geometry.signed_clearance."""
    from hoplib.models.geometry import signed_clearance

    grav, grid, c = eros_grid
    rng = np.random.default_rng(4)
    near = np.linalg.norm(shape.face_centroids - c, axis=1) < 1.2
    fidx = np.flatnonzero(near)[rng.integers(0, near.sum(), 3000)]
    w = rng.dirichlet(np.ones(3), len(fidx))
    base = np.einsum("ni,nij->nj", w, shape.face_vertices[fidx])
    P = base + np.exp(rng.uniform(np.log(0.05), np.log(1.0), len(fidx)))[:, None] * shape.face_normals[fidx]
    P = P[np.all(np.abs(P - c) < 1.1, axis=1)]
    alt = signed_clearance(shape, P)
    P = P[(alt >= 0.05) & (alt <= 1.0)]
    assert len(P) > 300
    eg, _ = rel_err(grid, grav, P)
    assert np.percentile(eg, 99) <= 1e-3, np.percentile(eg, 99)
    # beyond 1 km (coarse level)
    f = rng.integers(0, len(shape.faces), 3000)
    w = rng.dirichlet(np.ones(3), 3000)
    base = np.einsum("ni,nij->nj", w, shape.face_vertices[f])
    Q = base + np.exp(rng.uniform(np.log(1.0), np.log(6.0), 3000))[:, None] * shape.face_normals[f]
    Q = Q[np.all(np.abs(Q) < [18.4, 9.4, 7.4], axis=1)]
    alt = signed_clearance(shape, Q)
    Q = Q[alt >= 1.0]
    assert len(Q) > 300
    eg, _ = rel_err(grid, grav, Q)
    assert np.percentile(eg, 99) <= 1e-5, np.percentile(eg, 99)


def test_continuity_across_cells(eros_grid):
    """Reference: one-sided limits agree - g and J just either side of coarse and fine cell faces
    (including the
    fine/coarse blend zone) differ by rounding-level amounts only."""
    grav, grid, c = eros_grid
    rng = np.random.default_rng(5)
    for h in (grid.hc, grid.fine.h):
        P = c + rng.uniform(-3.0, 3.0, size=(1000, 3))
        ax = rng.integers(0, 3, len(P))
        k = np.round((P[np.arange(len(P)), ax] - grid.lo[ax]) / h)
        P[np.arange(len(P)), ax] = grid.lo[ax] + k * h
        eps = np.zeros_like(P)
        eps[np.arange(len(P)), ax] = 1e-9
        ga, Ja, fa = grid.field_info(P - eps)
        gb, Jb, fbb = grid.field_info(P + eps)
        ok = ~(fa | fbb)
        assert ok.sum() > 200
        dg = np.linalg.norm(ga - gb, axis=1)[ok] / np.linalg.norm(ga, axis=1)[ok]
        dJ = np.linalg.norm(Ja - Jb, axis=(1, 2))[ok] / np.linalg.norm(Ja, axis=(1, 2))[ok]
        assert dg.max() < 1e-9
        assert dJ.max() < 1e-5


def test_kernel_and_fallback(eros_grid):
    """Reference: exact gravity outside the grid box and deep inside the body (documented fall-back);
    the njit kernel equals field()."""
    grav, grid, _ = eros_grid
    P = np.array([[30.0, 0.0, 0.0], [0.0, 0.0, 40.0], [0.0, 0.0, 0.0], [0.0, 0.0, 7.0]])
    g, J, fb = grid.field_info(P)
    assert fb.tolist() == [True, True, True, False]
    ge, Je = grav.field(P[:3])
    assert np.all(np.linalg.norm(g[:3] - ge, axis=1) <= 1e-12 * np.linalg.norm(ge, axis=1))
    assert np.all(np.linalg.norm(J[:3] - Je, axis=(1, 2)) <= 1e-12 * np.linalg.norm(Je, axis=(1, 2)))
    go, Jo = np.empty(3), np.empty((3, 3))
    grid.kernel(*grid.kernel_args, *P[3], go, Jo)
    np.testing.assert_array_equal(go, g[3])
    np.testing.assert_array_equal(Jo, J[3])


def test_save_load_roundtrip_and_mismatch(tmp_path, shape, eros_grid):
    """Reference: the saved-and-reloaded grid reproduces the built one bit for bit; a different mesh sha256
    is refused with a clear error."""
    grav, grid, c = eros_grid
    path = save_grid(grid, tmp_path / "g.parquet")
    g2 = load_grid(path, grav)
    P = c + np.random.default_rng(6).uniform(-3, 3, size=(200, 3))
    a = grid.field(P)
    b = g2.field(P)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    g3 = load_grid(path)  # embedded mesh
    np.testing.assert_array_equal(g3.field(P)[0], a[0])
    assert g2.meta["mesh_sha256"] == shape.sha256 and g2.meta["units"]["g"] == "km/s^2"
    other = dataclasses.replace(shape, sha256="0" * 64)
    with pytest.raises(GridMismatchError, match="sha256"):
        load_grid(path, PolyhedralGravity(other, 2670.0))
    with pytest.raises(GridMismatchError, match="density"):
        load_grid(path, PolyhedralGravity(shape, 2000.0))


@pytest.fixture(scope="module")
def eros_outer(shape):
    """A quick three-level grid: fine 0.4 km (only in a small box at P1), coarse 0.8 km over a box just
    holding the body plus the blend, outer 1.6 km (the config's outer spacing) over [-34, 34]^3 km."""
    grav = PolyhedralGravity(shape, 2670.0)
    c = np.array([-0.116, -3.076, 0.942])
    grid = GravityGrid.build(
        grav,
        0.4,
        [20.0, 11.0, 9.0],
        coarse_factor=2,
        band_cells=1,
        fine_region_km=(c - 1.6, c + 1.6),
        outer=OuterLevel([34.0, 34.0, 34.0], factor=2, blend_km=None),
    )
    return grav, grid


def test_outer_level_serves_far_points(shape, eros_outer):
    """Reference: direct evaluation.  Points 30 km out (beyond the coarse box) are interpolated by the outer
    level, not the fall-back, with small g error; points beyond the outer box fall back to exact gravity."""
    from hoplib.models.geometry import signed_clearance

    grav, grid = eros_outer
    P = np.array([[30.0, 0.0, 0.0], [0.0, 30.0, 0.0], [0.0, 0.0, 30.0], [-21.0, 21.0, 3.0]])
    g, J, fb = grid.field_info(P)
    assert not fb.any()
    ge, Je = grav.field(P)
    assert np.all(np.linalg.norm(g - ge, axis=1) < 1e-5 * np.linalg.norm(ge, axis=1))
    assert np.all(np.linalg.norm(J - Je, axis=(1, 2)) < 1e-3 * np.linalg.norm(Je, axis=(1, 2)))
    rng = np.random.default_rng(7)
    Q = rng.uniform(-33.0, 33.0, size=(3000, 3))
    Q = Q[signed_clearance(shape, Q) >= 15.0]
    assert len(Q) > 1000
    gq, _, fq = grid.field_info(Q)
    assert not fq.any()
    geq = grav.field(Q)[0]
    eg = np.linalg.norm(gq - geq, axis=1) / np.linalg.norm(geq, axis=1)
    assert np.percentile(eg, 99) < 1e-5, np.percentile(eg, 99)
    far = np.array([[0.0, 0.0, 40.0], [-50.0, 3.0, 0.0]])
    gf, Jf, ff = grid.field_info(far)
    assert ff.all()
    gfe = grav.field(far)[0]
    assert np.all(np.linalg.norm(gf - gfe, axis=1) <= 1e-12 * np.linalg.norm(gfe, axis=1))


def test_outer_blend_continuity(eros_outer):
    """Reference: one-sided limits agree across the coarse box faces (blend weight 0), the inner edge of
    the blend zone (weight 1) and outer cell faces inside it; deeper than the blend the outer level is not
    used at all (bit-identical to the same levels without it)."""
    grav, grid = eros_outer
    lo = grid.lo
    hi = np.asarray(grid.meta["bounds_hi_km"])
    b = grid.blend_km
    rng = np.random.default_rng(8)
    n = 1500
    ax = rng.integers(0, 3, n)
    side = rng.integers(0, 2, n)
    kind = rng.integers(0, 3, n)
    P = rng.uniform(lo, hi, size=(n, 3))
    r = np.arange(n)
    face = np.where(side == 0, lo[ax], hi[ax])
    inward = np.where(side == 0, 1.0, -1.0)
    off = np.where(kind == 0, 0.0, np.where(kind == 1, b, rng.uniform(0.0, b, n)))
    x = face + inward * off
    ho = grid.outer.h
    olo = grid.outer_lo[ax]
    x = np.where(kind == 2, olo + np.round((x - olo) / ho) * ho, x)  # outer cell faces in the blend zone
    P[r, ax] = x
    eps = np.zeros_like(P)
    eps[r, ax] = 1e-9
    ga, Ja, fa = grid.field_info(P - eps)
    gb, Jb, fbb = grid.field_info(P + eps)
    assert not (fa | fbb).any()
    dg = np.linalg.norm(ga - gb, axis=1) / np.linalg.norm(ga, axis=1)
    dJ = np.linalg.norm(Ja - Jb, axis=(1, 2)) / np.linalg.norm(Ja, axis=(1, 2))
    assert dg.max() < 1e-9, dg.max()
    assert dJ.max() < 1e-5, dJ.max()
    # the blend is a real transition: on the box faces the coarse level alone differs from the outer one by
    # far more than the continuity tolerance above
    inner = GravityGrid(grav, grid.lo, grid.hc, grid.ncell, grid.m, grid.coarse, grid.fine, dict(grid.meta))
    on_face = kind == 0
    gi = inner.field(P[on_face] + inward[on_face, None] * 1e-7)[0]
    jump = np.linalg.norm(gi - ga[on_face], axis=1) / np.linalg.norm(ga[on_face], axis=1)
    assert jump.max() > 1e-7, jump.max()
    core = rng.uniform(lo + b + 1e-6, hi - b - 1e-6, size=(500, 3))
    np.testing.assert_array_equal(grid.field(core)[0], inner.field(core)[0])
    np.testing.assert_array_equal(grid.field(core)[1], inner.field(core)[1])


def test_outer_save_load_and_v1(tmp_path, eros_outer):
    """Reference: a saved three-level grid reloads bit for bit (format version 2); a file of format version
    1 (no outer level) still loads; bad outer settings are refused with errors naming the problem."""
    import pyarrow.parquet as pq

    grav, grid = eros_outer
    path = save_grid(grid, tmp_path / "g3.parquet")
    g2 = load_grid(path, grav)
    assert g2.meta["format"] == "hoplib.gravity_grid/2" and g2.n_outer_nodes == grid.n_outer_nodes > 0
    P = np.random.default_rng(9).uniform(-33.0, 33.0, size=(300, 3))
    np.testing.assert_array_equal(grid.field(P)[0], g2.field(P)[0])
    np.testing.assert_array_equal(grid.field(P)[1], g2.field(P)[1])
    # version-1 file: coarse + fine only
    inner = GravityGrid(grav, grid.lo, grid.hc, grid.ncell, grid.m, grid.coarse, grid.fine, dict(grid.meta))
    p1 = save_grid(inner, tmp_path / "g1.parquet")
    t = pq.read_table(p1)
    md = dict(t.schema.metadata)
    meta = json.loads(md[b"hoplib"])
    meta = {k: v for k, v in meta.items() if not k.startswith("outer")}
    meta["format"] = "hoplib.gravity_grid/1"
    md[b"hoplib"] = json.dumps(meta).encode()
    pq.write_table(t.replace_schema_metadata(md), p1)
    old = load_grid(p1, grav)
    assert old.outer is None
    np.testing.assert_array_equal(old.field(P)[0], inner.field(P)[0])
    with pytest.raises(ValueError, match="outer_blend_km"):
        GravityGrid.build(grav, 0.4, [18.5, 9.5, 7.5], coarse_factor=2,
                          outer=OuterLevel([30.0] * 3, 4, None))
    with pytest.raises(ValueError, match="at least the coarse box"):
        GravityGrid.build(grav, 0.4, [20.0, 11.0, 9.0], coarse_factor=2,
                          outer=OuterLevel([15.0] * 3, 4, None))
