"""hoplib.report.viewer and `hoplib show` on synthetic arcs over the Eros mesh (tests/viewer_fixtures.py).
References: the input arrays themselves (hover data must be t - t0 in h, clearance in m, mass in kg), the
mesh's own vertex and face counts, and the analytic length of a full-thrust vector (1.5 km by design)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import find_data
from viewer_fixtures import SITES, arc_trajectory, catalog, write_trajectory_file

from hoplib.report.viewer import show_hop, viewer_figure, write_viewer


def _decode(a):
    """plotly stores numpy arrays as typed-array dicts in JSON; the Python objects hold numpy arrays."""
    return np.asarray(a, float)


def test_figure_traces_visibility_and_hover(shape):
    trs = catalog(shape)
    fig, spec = viewer_figure(shape, trs, SITES, initial_seed=0)
    mesh = fig.data[0]
    assert mesh.type == "mesh3d" and len(mesh.x) == len(shape.vertices) and len(mesh.i) == len(shape.faces)
    lines = [d for d in fig.data if d.meta and d.meta["kind"] == "traj"]
    thrust = [d for d in fig.data if d.meta and d.meta["kind"] == "thrust"]
    assert len(lines) == len(thrust) == len(trs)
    assert spec == {"missions": ["M01", "M03", "M06"], "seeds": [0, 1], "seed": 0}
    assert sorted(d.meta["mission"] for d in lines if d.visible) == ["M01", "M03", "M06"]  # seed 0 only
    assert not any(d.visible for d in thrust)  # thrust vectors on demand
    m03 = next(d for d in lines if d.meta == {"kind": "traj", "mission": "M03", "seed": 1})
    ref = next(t for t in trs if t.mission_id == "M03" and t.seed == 1)
    cd = _decode(m03.customdata)
    np.testing.assert_allclose(cd[:, 0], (ref.t - ref.t[0]) / 3600, rtol=1e-6)
    np.testing.assert_allclose(cd[:, 1], ref.clearance * 1e3, rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(cd[:, 2], ref.m, rtol=1e-6)
    np.testing.assert_allclose(_decode(m03.line.color), ref.clearance * 1e3, rtol=1e-5, atol=1e-3)
    assert "clearance" in m03.hovertemplate and "mass" in m03.hovertemplate


def test_thrust_vectors_scaled_to_the_largest_thrust(shape):
    """Every trajectory burns 10 N along +z: each drawn vector is 1.5 km long and vertical."""
    tr = arc_trajectory(shape, "P1", "P4", "M03", 0)
    fig, _ = viewer_figure(shape, [tr])
    th = next(d for d in fig.data if d.meta and d.meta["kind"] == "thrust")
    p = np.column_stack([_decode(th.x), _decode(th.y), _decode(th.z)])
    seg = p[1::3] - p[0::3]
    burning = np.linalg.norm(seg, axis=1) > 0
    assert burning.any()
    np.testing.assert_allclose(seg[burning], np.tile([0, 0, 1.5], (burning.sum(), 1)), atol=1e-9)
    assert np.isnan(p[2::3]).all()  # separators between vectors


def test_fuel_colouring_is_fuel_used(shape):
    tr = arc_trajectory(shape, "P1", "P4", "M03", 0, fuel_kg=2.0)
    fig, _ = viewer_figure(shape, [tr], color_by="fuel")
    line = next(d for d in fig.data if d.meta and d.meta["kind"] == "traj")
    np.testing.assert_allclose(_decode(line.line.color), 250.0 - tr.m, atol=1e-5)
    assert fig.layout.coloraxis.cmax == pytest.approx(2.0, rel=1e-6)


def test_bad_input_errors(shape):
    tr = arc_trajectory(shape, "P1", "P4", "M03", 0)
    with pytest.raises(ValueError, match="color_by must be one of"):
        viewer_figure(shape, [tr], color_by="speed")
    with pytest.raises(ValueError, match="no trajectories"):
        viewer_figure(shape, [])


def test_html_is_self_contained(shape, tmp_path):
    out = write_viewer(tmp_path / "v.html", shape, catalog(shape), SITES)
    html = out.read_text()
    assert "plotly.js v" in html or "plotly.js" in html  # the library is inlined ...
    assert len(html) > 3_000_000
    assert not re.search(r"<script[^>]+src=", html)  # ... and nothing is loaded from elsewhere
    assert not re.search(r"<link[^>]+href=[\"']https?:", html)
    assert "hoplib-mission" in html and "hoplib-thrust" in html
    assert [p.name for p in tmp_path.iterdir()] == ["v.html"]  # no temporary left behind


def test_show_hop_html_png_and_bad_suffix(shape, tmp_path):
    f = tmp_path / "hop.parquet"
    write_trajectory_file(f, arc_trajectory(shape, "P1", "P4", "M03", 0))
    png = show_hop(f, tmp_path / "hop.png", shape, SITES)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = show_hop(f, tmp_path / "hop.html", shape, SITES)
    assert "M03 seed 0" in html.read_text()
    with pytest.raises(ValueError, match="must end in .html or .png"):
        show_hop(f, tmp_path / "hop.pdf", shape)
    assert not (tmp_path / "hop.pdf").exists()


def test_cli_show(shape, tmp_path, capsys):
    from hoplib.cli import main

    f = tmp_path / "hop.parquet"
    write_trajectory_file(f, arc_trajectory(shape, "P1", "P4", "M03", 0))
    # the shape file the fixture read, named on the command line: the CLI itself does not look beside the
    # repository, so without --shape it would need HOPLIB_DATA_DIR (or the archive)
    plates = ["--shape", str(find_data("eros001708.tab"))]
    assert main(["show", str(f), *plates]) == 0  # default output: FILE with .html
    assert (tmp_path / "hop.html").is_file()
    assert main(["show", str(f), "-o", str(tmp_path / "v.png"), *plates]) == 0
    assert (tmp_path / "v.png").read_bytes()[:4] == b"\x89PNG"
    for argv, msg in (([str(f), "-o", str(tmp_path / "v.svg")], "must end in .html or .png"),
                      ([str(tmp_path / "none.parquet")], "does not exist"),
                      ([str(tmp_path / "v.png"), "-o", str(tmp_path / "w.html")], "not a trajectory"),
                      ([str(f), "--shape", str(tmp_path / "none.tab")], "--shape")):
        with pytest.raises(SystemExit) as exc:
            main(["show", *argv, *([] if "--shape" in argv else plates)])
        assert exc.value.code == 2
        assert msg in capsys.readouterr().err
    assert not (tmp_path / "v.svg").exists() and not (tmp_path / "w.html").exists()
