"""Surface geometry: signed clearance, nearest facet, point-in-body.

References: trimesh (``trimesh.proximity.signed_distance`` / ``closest_point`` / ``Trimesh.contains``,
an independent implementation), the generalized winding number (solid-angle sum, Jacobson et al.
2013, evaluated here in plain numpy), and the analytic signed distance of an axis-aligned box.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from numba import njit

from hoplib.models.body import Shape, load_shape
from hoplib.models.geometry import SurfaceIndex, contains, nearest_facet, signed_clearance, surface_index


@pytest.fixture(scope="module")
def shape(core_shape):
    """The mesh under test: the paper's Eros model, or the committed stand-in without the PDS files."""
    return core_shape


def winding_number(shape: Shape, P: np.ndarray) -> np.ndarray:
    """Generalized winding number (Van Oosterom-Strackee solid angle / 4 pi), numpy reference."""
    fv = shape.vertices[shape.faces]
    out = np.empty(len(P))
    for n, p in enumerate(P):
        a, b, c = fv[:, 0] - p, fv[:, 1] - p, fv[:, 2] - p
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la
               + np.einsum("ij,ij->i", c, a) * lb)
        out[n] = 2.0 * np.arctan2(num, den).sum() / (4.0 * np.pi)
    return out


def brute_closest(shape: Shape, P: np.ndarray) -> np.ndarray:
    """(n, m) distance from every point to every facet, via trimesh.triangles.closest_point."""
    tri = shape.vertices[shape.faces]
    out = np.empty((len(P), len(tri)))
    for i, p in enumerate(P):
        q = trimesh.triangles.closest_point(tri, np.broadcast_to(p, (len(tri), 3)))
        out[i] = np.linalg.norm(q - p, axis=1)
    return out


def _test_points(shape: Shape, seed: int = 7) -> dict[str, np.ndarray]:
    """~2000 points: volume, within 1 m of faces, on/near edges, at/near vertices."""
    rng = np.random.default_rng(seed)
    v, f = shape.vertices, shape.faces
    lo, hi = v.min(0) - 3.0, v.max(0) + 3.0
    vol = rng.uniform(lo, hi, (600, 3))
    fi = rng.integers(0, len(f), 600)
    bary = rng.dirichlet([1.0, 1.0, 1.0], 600)
    on_face = np.einsum("ij,ijk->ik", bary, v[f[fi]])
    near_face = on_face + shape.face_normals[fi] * rng.uniform(-1e-3, 1e-3, (600, 1))
    e = shape.edges[rng.integers(0, len(shape.edges), 400)]
    t = rng.uniform(0.0, 1.0, (400, 1))
    on_edge = v[e[:, 0]] * (1 - t) + v[e[:, 1]] * t
    near_edge = on_edge + rng.normal(size=(400, 3)) * 3e-4
    vi = rng.integers(0, len(v), 300)
    near_vertex = v[vi] + rng.normal(size=(300, 3)) * 3e-4
    return {"volume": vol, "near_face": near_face, "on_edge": on_edge[:200], "near_edge": near_edge[200:],
            "near_vertex": near_vertex, "vertex": v[rng.choice(len(v), 100, replace=False)]}


@pytest.fixture(scope="module")
def pts(shape):
    return _test_points(shape)


@pytest.fixture(scope="module")
def brute(shape, pts):
    return brute_closest(shape, np.concatenate(list(pts.values())))


@pytest.fixture(scope="module")
def tmesh(shape):
    return trimesh.Trimesh(shape.vertices, shape.faces, process=False)


def test_signed_clearance_vs_trimesh(shape, pts, tmesh, brute):
    """Reference: trimesh.proximity.signed_distance (positive INSIDE, hence the minus sign) and
    the brute-force minimum of trimesh.triangles.closest_point over all facets; the sign is
    additionally arbitrated by the generalized winding number.

    trimesh's accelerated proximity query occasionally misses the nearest facet within ~1 m of
    edges (it returns a larger distance), so |phi| is compared exactly with the brute force and
    only bounded above by trimesh.proximity."""
    P = np.concatenate(list(pts.values()))
    d = signed_clearance(shape, P)
    ref = -trimesh.proximity.signed_distance(tmesh, P)
    assert len(P) >= 2000
    np.testing.assert_allclose(np.abs(d), brute.min(axis=1), rtol=0, atol=1e-12)
    assert np.all(np.abs(d) <= np.abs(ref) + 1e-12)
    agree = np.abs(np.abs(d) - np.abs(ref)) < 1e-12
    assert agree.mean() > 0.9
    # sign: against the winding number wherever the point is off the surface by > 1 mm * 1e-6
    off = np.abs(d) > 1e-9
    w = winding_number(shape, P[off])
    assert np.all((w > 0.5) == (d[off] < 0)), "sign disagrees with the winding number"
    # and against trimesh's sign where its ray test is reliable (> 1 mm from the surface)
    far = np.abs(d) > 1e-3
    assert np.all(np.sign(d[far]) == np.sign(ref[far]))


def test_sign_near_edges_and_vertices(shape, pts):
    """Reference: generalized winding number for points within 0.3 m of edges and vertices,
    where a face-normal sign rule fails and the pseudo-normal rule must not."""
    P = np.concatenate([pts["near_edge"], pts["near_vertex"]])
    d = signed_clearance(shape, P)
    w = winding_number(shape, P)
    assert np.all(np.abs(d) < 2e-3)
    assert np.sum(d < 0) > 20 and np.sum(d > 0) > 20  # both sides are exercised
    assert np.all((w > 0.5) == (d < 0))


def test_surface_points_have_zero_clearance(shape, pts):
    """Reference: exact geometry: mesh vertices, the five mission-site vertices (config sites_km
    snapped) and points on edges lie on the surface, phi = 0."""
    from hoplib.models.body import snap_site

    sites = {"P1": [-0.116, -3.076, 0.942], "P2": [-17.578, -1.471, -0.551], "P3": [15.032, -3.657, 0.466],
             "P4": [8.325, -2.547, 5.859], "P5": [-2.354, 8.431, -0.550]}
    S = np.array([snap_site(shape, k, x).position for k, x in sites.items()])
    assert np.all(np.abs(signed_clearance(shape, S)) < 1e-12)
    assert np.all(np.abs(signed_clearance(shape, pts["vertex"])) < 1e-12)
    assert np.all(np.abs(signed_clearance(shape, pts["on_edge"])) < 1e-12)


def test_nearest_facet_vs_trimesh(shape, pts, brute):
    """Reference: brute force over all facets with trimesh.triangles.closest_point: the returned
    facet must hold a closest point, and where the nearest facet is unique (runner-up farther by
    > 1e-9 km) it must be that facet."""
    P = np.concatenate(list(pts.values()))
    idx, nrm, cen, dist = nearest_facet(shape, P)
    assert idx.dtype == np.int64 and nrm.shape == (len(P), 3) and cen.shape == (len(P), 3)
    dref = brute.min(axis=1)
    np.testing.assert_allclose(dist, dref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(brute[np.arange(len(P)), idx], dref, rtol=0, atol=1e-12)
    srt = np.sort(brute, axis=1)
    unique = srt[:, 1] - srt[:, 0] > 1e-9
    assert unique.sum() > 800
    assert np.array_equal(idx[unique], np.argmin(brute, axis=1)[unique])
    np.testing.assert_array_equal(nrm, shape.face_normals[idx])
    np.testing.assert_array_equal(cen, shape.face_centroids[idx])


def test_nearest_facet_ties_lowest_index(shape):
    """Reference: combinatorics of the mesh: at a vertex every incident face is at distance 0,
    so the tie must go to the lowest incident face index."""
    vi = np.arange(0, len(shape.vertices), 7)
    idx, _, _, dist = nearest_facet(shape, shape.vertices[vi])
    lowest = np.full(len(shape.vertices), len(shape.faces))
    for k in range(3):
        np.minimum.at(lowest, shape.faces[:, k], np.arange(len(shape.faces)))
    assert np.all(dist == 0.0)
    np.testing.assert_array_equal(idx, lowest[vi])


def test_contains_vs_trimesh(shape, pts, tmesh):
    """Reference: trimesh.Trimesh.contains (ray test) for points > 1 mm from the surface and the
    generalized winding number for all off-surface points."""
    P = np.concatenate([pts["volume"], pts["near_face"]])
    c = contains(shape, P)
    d = signed_clearance(shape, P)
    assert c.dtype == bool and 100 < c.sum() < len(P) - 100
    far = np.abs(d) > 1e-3
    assert np.array_equal(c[far], tmesh.contains(P[far]))
    off = np.abs(d) > 1e-9
    assert np.array_equal(c[off], winding_number(shape, P[off]) > 0.5)


def _box_shape(h: np.ndarray) -> Shape:
    m = trimesh.creation.box(extents=2 * h)
    return Shape(np.asarray(m.vertices, float), np.asarray(m.faces, np.int64))


def test_box_analytic():
    """Reference: analytic signed distance of an axis-aligned box with half-sizes h:
    q = |p| - h, phi = |max(q, 0)| + min(max_i q_i, 0); nearest face normal along the dominant axis."""
    h = np.array([1.0, 0.6, 0.35])
    box = _box_shape(h)
    box.validate()
    rng = np.random.default_rng(3)
    P = rng.uniform(-2.5, 2.5, (3000, 3)) * h
    P[:300] = np.sign(P[:300]) * h + rng.normal(size=(300, 3)) * 1e-4  # around the 8 corners
    q = np.abs(P) - h
    ref = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    d = signed_clearance(box, P)
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(contains(box, P), ref < 0)
    # inside, off the medial planes: nearest facet normal is the signed axis of the largest q
    idx, nrm, _, dist = nearest_facet(box, P[300:])
    qq = q[300:]
    srt = np.sort(qq, axis=1)
    clear = (ref[300:] < 0) & (srt[:, 2] - srt[:, 1] > 1e-6)
    ax = np.argmax(qq, axis=1)
    expect = np.zeros_like(nrm)
    expect[np.arange(len(ax)), ax] = np.sign(P[300:][np.arange(len(ax)), ax])
    np.testing.assert_allclose(nrm[clear], expect[clear], atol=1e-12)
    np.testing.assert_allclose(dist, np.abs(ref[300:]), atol=1e-12)


def test_bounded_kernel_and_njit_interface(shape, pts):
    """Reference: the exact batch result.  The bounded query must be exact below the cutoff and a
    same-sign certified lower bound above it; the njit kernels called from user njit code must
    reproduce the batch functions."""
    si = surface_index(shape)
    P = np.concatenate(list(pts.values()))
    d = si.signed_clearance(P)
    cut = 0.15
    b = si.bounded_clearance(P, cut)
    near = np.abs(d) < cut
    np.testing.assert_array_equal(b[near], d[near])
    assert np.all(np.sign(b[~near]) == np.sign(d[~near]))
    assert np.all(np.abs(b[~near]) >= cut) and np.all(np.abs(b[~near]) <= np.abs(d[~near]) + 1e-12)
    assert (~near).sum() > 300

    kern, fk, args = si.kernel, si.facet_kernel, si.kernel_args

    @njit
    def loop(P, *a):
        out = np.empty(P.shape[0])
        idx = np.empty(P.shape[0], np.int64)
        for i in range(P.shape[0]):
            out[i] = kern(*a, P[i, 0], P[i, 1], P[i, 2])
            idx[i] = fk(*a, P[i, 0], P[i, 1], P[i, 2])[0]
        return out, idx

    out, idx = loop(P, *args)
    np.testing.assert_array_equal(out, d)
    np.testing.assert_array_equal(idx, nearest_facet(shape, P)[0])


def test_cache_and_errors(shape):
    """Reference: object identity of the cached index; clear errors on bad input."""
    assert surface_index(shape) is surface_index(shape)
    again = load_shape(shape.source)
    assert surface_index(again) is surface_index(shape)
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        signed_clearance(shape, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="NaN"):
        signed_clearance(shape, np.array([[np.nan, 0.0, 0.0]]))
    with pytest.raises(TypeError, match="Shape"):
        SurfaceIndex(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="cutoff"):
        surface_index(shape).bounded_clearance(np.zeros((1, 3)), -1.0)
    assert signed_clearance(shape, np.zeros(3)).shape == (1,)
    assert contains(shape, shape.centroid)[0]


def test_index_kept_on_disk_is_the_built_one(shape, tmp_path, monkeypatch):
    """Reference: the index arrays of a large mesh read back from the disk cache equal the built ones bit for
    bit (and a second index of the same mesh reads the file instead of building)."""
    from hoplib.models import geometry, index_cache

    monkeypatch.setattr(index_cache, "CACHE_DIR", tmp_path)
    monkeypatch.setattr(geometry, "_CACHE_MIN_FACES", 1)
    built = SurfaceIndex(shape, grid_cells=16)
    assert len(list(tmp_path.glob("surface_index-*.npz"))) == 1
    monkeypatch.setattr(geometry, "_build_index", None)  # a rebuild would fail
    read = SurfaceIndex(shape, grid_cells=16)
    assert len(built.kernel_args) == len(read.kernel_args)
    for a, b in zip(built.kernel_args, read.kernel_args, strict=True):
        assert type(a) is type(b)
        assert np.asarray(a).dtype == np.asarray(b).dtype and np.array_equal(a, b)


def test_surface_index_cache_keeps_one_file_per_mesh_and_grid(tmp_path, monkeypatch):
    """A changed building code (another key for the same mesh and grid) replaces the stored index
    instead of adding one more file; another grid of the same mesh is kept beside it."""
    from hoplib.models import geometry, index_cache

    shape = _tetra()
    monkeypatch.setattr(index_cache, "CACHE_DIR", tmp_path)
    monkeypatch.setattr(geometry, "_CACHE_MIN_FACES", 1)
    SurfaceIndex(shape, grid_cells=16)
    SurfaceIndex(shape, grid_cells=8)
    first = sorted(p.name for p in tmp_path.glob("surface_index-*.npz"))
    assert len(first) == 2
    monkeypatch.setattr(geometry, "_source_text", lambda: "another version of the building code")
    SurfaceIndex(shape, grid_cells=16)
    after = sorted(p.name for p in tmp_path.glob("surface_index-*.npz"))
    assert len(after) == 2 and len(set(after) - set(first)) == 1
    mesh16 = index_cache.index_key(geometry._content_key(shape), 16, "x").split("-")[0]
    assert len([n for n in after if n.startswith(f"surface_index-{mesh16}-")]) == 1


def _tetra() -> Shape:
    v = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]]) * 0.7
    f = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], np.int64)
    return Shape(v, f)


def test_tetrahedron_sharp_edges():
    """Reference: analytic convex-polytope geometry.  Inside iff every face-plane function
    n_i . p - h_i < 0; inside distance = -max_i(n_i . p - h_i); outside distance = brute-force
    trimesh.triangles.closest_point.  The tetrahedron's 109.5 deg normal turn at each edge makes
    a face-normal sign rule fail in the edge and vertex regions; the pseudo-normal rule must not."""
    tet = _tetra()
    tet.validate()
    rng = np.random.default_rng(11)
    v = tet.vertices
    e = tet.edges[rng.integers(0, 6, 1500)]
    t = rng.uniform(0, 1, (1500, 1))
    P = np.concatenate([
        v[e[:, 0]] * (1 - t) + v[e[:, 1]] * t + rng.normal(size=(1500, 3)) * 0.05,
        v[rng.integers(0, 4, 500)] + rng.normal(size=(500, 3)) * 0.05,
        rng.uniform(-1.5, 1.5, (500, 3)),
    ])
    n = tet.face_normals
    h = np.einsum("ij,ij->i", n, v[tet.faces[:, 0]])
    plane = P @ n.T - h
    inside = np.all(plane < 0, axis=1)
    d = signed_clearance(tet, P)
    assert 200 < inside.sum() < len(P) - 200
    np.testing.assert_array_equal(d < 0, inside)
    np.testing.assert_allclose(d[inside], plane[inside].max(axis=1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(d[~inside], brute_closest(tet, P[~inside]).min(axis=1), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(contains(tet, P), inside)
