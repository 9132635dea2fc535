"""Body model: shape loading and validation, sites, mission catalog (paper Tables II-IV)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hoplib.models.body import ShapeError, load_shape, mission_catalog, snap_site

# Paper Table III columns d (km) and Delta-V_bal (m/s), in mission order M01..M20.
TABLE3_D = [17.6, 15.2, 9.8, 11.8, 32.7, 26.7, 18.2, 8.7, 21.2, 16.6,
            16.6, 21.2, 18.2, 11.8, 8.7, 26.7, 9.8, 32.7, 15.2, 17.6]
TABLE3_DVBAL = [21.0, 19.5, 15.7, 17.2, 28.7, 25.9, 21.4, 14.8, 23.1, 20.4,
                20.4, 23.1, 21.4, 17.2, 14.8, 25.9, 15.7, 28.7, 19.5, 21.0]
TABLE3_PAIRS = ["P1P2", "P1P3", "P1P4", "P1P5", "P2P3", "P2P4", "P2P5", "P3P4", "P3P5", "P4P5",
                "P5P4", "P5P3", "P5P2", "P5P1", "P4P3", "P4P2", "P4P1", "P3P2", "P3P1", "P2P1"]


def test_eros_1708_counts_and_topology(shape):
    """PDS label: 856 vertices, 1708 plates; closed genus-0 surface (Euler V - E + F = 2)."""
    assert shape.vertices.shape == (856, 3)
    assert shape.faces.shape == (1708, 3)
    assert len(shape.edges) == 856 + 1708 - 2
    assert shape.sha256 == "35ca1477407ac6d5a5d11194f4f18c2f4b2b8205167937560dc708a287f7abd5"


def test_eros_volume_mass_and_extent(shape, config):
    """Volume against an independent divergence-theorem sum (trimesh); mu_poly close to the paper's
    NEAR radio-science mu (Table II: 4.463e-4 km^3/s^2) within the 1708-plate model's coarseness (1 %)."""
    import trimesh

    tm = trimesh.Trimesh(shape.vertices, shape.faces, process=False)
    assert shape.volume == pytest.approx(tm.volume, rel=1e-12)
    np.testing.assert_allclose(shape.centroid, tm.center_mass, atol=1e-9)
    mu = shape.mu(config["body"]["density_kg_m3"])
    assert mu == pytest.approx(config["body"]["mu_km3_s2"], rel=0.01)
    # centre of figure within ~50 m of the origin (the frame is centred on the centre of mass to ~10 m)
    assert np.linalg.norm(shape.centroid) < 0.06
    # Table II: 34.4 x 11.2 x 11.2 km is the published size of Eros; the coarse model spans 32.6 km in x
    assert 30.0 < shape.extent[0] < 35.0


def test_sites_snap_to_vertices(shape, config):
    """Table IV sites are mesh vertices to the printed 1 m precision; normals point outward."""
    for name, xyz in config["sites_km"].items():
        s = snap_site(shape, name, xyz)
        assert s.snap_km < 1e-3, name
        assert np.linalg.norm(s.normal) == pytest.approx(1.0)
        assert s.normal @ s.position > 0  # outward on a star-shaped-ish body at these sites
        # tangent basis orthonormal and orthogonal to the normal, right-handed
        b = s.basis
        np.testing.assert_allclose(b @ b.T, np.eye(2), atol=1e-12)
        np.testing.assert_allclose(b @ s.normal, 0.0, atol=1e-12)
        np.testing.assert_allclose(np.cross(b[0], b[1]), s.normal, atol=1e-12)


def test_mission_catalog_reproduces_table3(shape, config):
    """Table III columns d and Delta-V_bal = 2 sqrt(g_s d), g_s = mu / rbar^2, to the printed digits."""
    cat = mission_catalog(shape, config["sites_km"], config["missions"], config["body"]["mu_km3_s2"],
                          config["body"]["mean_radius_km"])
    assert list(cat) == [f"M{i:02d}" for i in range(1, 21)]
    for i, m in enumerate(cat.values()):
        assert m.origin.name + m.target.name == TABLE3_PAIRS[i]
        assert round(m.chord_km, 1) == pytest.approx(TABLE3_D[i]), m.id
        assert round(m.dv_bal_kms * 1000.0, 1) == pytest.approx(TABLE3_DVBAL[i]), m.id


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_truncated_tab_is_refused_naming_the_label(tmp_path, data_dir):
    """A .tab cut short is caught by the row counts of the .lbl beside it."""
    lines = (data_dir / "eros001708.tab").read_text().splitlines()
    _write(tmp_path, "eros001708.tab", "\n".join(lines[:-10]) + "\n")
    (tmp_path / "eros001708.lbl").write_bytes((data_dir / "eros001708.lbl").read_bytes())
    with pytest.raises(ShapeError, match="label"):
        load_shape(tmp_path / "eros001708.tab")


def test_corrupt_line_is_refused_naming_the_line(tmp_path, core_shape):
    lines = Path(core_shape.source).read_text().splitlines()
    lines[10] = "v    5.79162E+00  garbage  -4.86482E+00"
    p = _write(tmp_path, "bad.tab", "\n".join(lines) + "\n")
    with pytest.raises(ShapeError, match=r"bad\.tab:11:"):
        load_shape(p)


def test_open_and_inverted_meshes_are_refused(tmp_path):
    """A tetrahedron is fine; removing a face opens it; flipping all faces gives negative volume."""
    v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    good = "f 0 2 1\nf 0 1 3\nf 0 3 2\nf 1 2 3\n"
    t = load_shape(_write(tmp_path, "tet.tab", v + good))
    assert t.volume == pytest.approx(1 / 6)
    with pytest.raises(ShapeError, match="not closed|Euler"):
        load_shape(_write(tmp_path, "open.tab", v + "f 0 2 1\nf 0 1 3\nf 0 3 2\n"))
    flipped = "f 0 1 2\nf 0 3 1\nf 0 2 3\nf 1 3 2\n"
    with pytest.raises(ShapeError, match="inward"):
        load_shape(_write(tmp_path, "inv.tab", v + flipped))
    mixed = "f 0 1 2\nf 0 1 3\nf 0 3 2\nf 1 2 3\n"
    with pytest.raises(ShapeError, match="directed edge"):
        load_shape(_write(tmp_path, "mix.tab", v + mixed))


def test_obj_reader_matches_tab(tmp_path, core_shape):
    """Wavefront .obj (1-based) of the same mesh gives the same shape."""
    shape = core_shape
    lines = [f"v {x:.5e} {y:.5e} {z:.5e}" for x, y, z in shape.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in shape.faces]
    s2 = load_shape(_write(tmp_path, "eros.obj", "\n".join(lines) + "\n"))
    np.testing.assert_allclose(s2.vertices, shape.vertices, rtol=1e-5)
    np.testing.assert_array_equal(s2.faces, shape.faces)


def test_missing_file_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="shape file not found"):
        load_shape(tmp_path / "nope.tab")
