"""The public API (hoplib.api): mesh readers and their checks, sites, one hop on a generated bilobed body read
from an OBJ file (1-based faces) and from a PDS file (0-based facets) of the same shape, the hop's file, its
control between nodes and its replay.  No PDS file of Eros is needed."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import hoplib
from hoplib import Body, ShapeError, design_hop
from hoplib.io import CONTROL_INTERPOLATION, read_trajectory
from hoplib.models.body import read_mesh
from hoplib.models.geometry import signed_clearance

REPO = Path(__file__).resolve().parents[1]
OBJ = REPO / "examples" / "bilobed.obj"
#: the settings of a hop on a 4 km body (as tests/test_scp_merit.py): N = 60, glide radius 0.2 km, trust 1-2
#: km, scvx rule with kept points; a BO warm start in a 3 km box
SMALL = {"scp": {"n_intervals": 60, "trust_rule": "scvx", "keep_active_points": True, "glide_radius_km": 0.2,
                 "trust_init_km": 1.0, "trust_max_km": 2.0},
         "warmstart": {"n_nodes": 60, "n_trials": 8, "n_startup_trials": 4, "control_box_km": 3.0,
                       "phi_buf_km": 0.1}}
A_TOP, B_TOP = (-0.95, 0.0, 1.0), (0.75, 0.0, 0.9)


def _bilobed():
    spec = importlib.util.spec_from_file_location("make_bilobed", REPO / "tests" / "data" / "make_bilobed.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _write_vf(path: Path, v: np.ndarray, f: np.ndarray, base: int) -> Path:
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in v] + [f"f {a + base} {b + base} {c + base}"
                                                                for a, b, c in f]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def pds0(tmp_path_factory) -> Path:
    """The same bilobed body as examples/bilobed.obj, as a PDS-style file with 0-based facets."""
    return _bilobed().ensure(tmp_path_factory.mktemp("pds") / "bilobed.tab")


def test_the_committed_obj_is_what_its_script_writes():
    spec = importlib.util.spec_from_file_location("make_obj", REPO / "examples" / "make_bilobed_obj.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert OBJ.read_text() == mod.text()


def test_readers_agree_on_the_same_shape(pds0, tmp_path):
    """PDS 0-based, PDS 1-based, OBJ (1-based), PLY, STL and OFF of one mesh give its vertices and faces."""
    import trimesh

    ref = read_mesh(pds0)
    one = read_mesh(_write_vf(tmp_path / "one.tab", ref.vertices, ref.faces, 1))
    obj = read_mesh(OBJ)
    for s in (one, obj):
        assert np.array_equal(s.faces, ref.faces)
        np.testing.assert_allclose(s.vertices, ref.vertices, atol=1e-8)
    mesh = trimesh.Trimesh(ref.vertices, ref.faces, process=False)
    for ext in ("ply", "stl", "off"):
        p = tmp_path / f"b.{ext}"
        mesh.export(p)
        s = read_mesh(p)
        assert len(s.faces) == len(ref.faces) and len(s.vertices) == len(ref.vertices), ext
        assert s.volume == pytest.approx(ref.volume, rel=1e-6), ext


def test_pds_facets_neither_zero_nor_one_based_are_refused(pds0, tmp_path):
    ref = read_mesh(pds0)
    with pytest.raises(ShapeError, match="neither 0.*nor 1"):
        read_mesh(_write_vf(tmp_path / "two.tab", ref.vertices, ref.faces, 2))


def _icq_sphere(q: int, radius: float) -> str:
    """An ICQ file of a sphere: six cube-face grids of (q+1)^2 points (some faces left-handed, as the
    format does not fix the winding), projected to the sphere."""
    s = np.linspace(-1.0, 1.0, q + 1)
    J, I = np.meshgrid(s, s, indexing="ij")
    one = np.ones_like(I)
    faces = [(I, J, one), (J, I, -one), (I, one, J), (one, J, I), (-one, I, J), (J, -one, I)]
    lines = [str(q)]
    for x, y, z in faces:
        p = np.stack([x, y, z], -1).reshape(-1, 3)
        p = radius * p / np.linalg.norm(p, axis=1)[:, None]
        lines += [f"{a:.10f} {b:.10f} {c:.10f}" for a, b, c in p]
    return "\n".join(lines) + "\n"


def test_icq_reads_a_closed_outward_mesh(tmp_path):
    p = tmp_path / "ball.icq"
    p.write_text(_icq_sphere(8, 2.0))
    s = read_mesh(p)
    assert len(s.vertices) == 6 * 8 * 8 + 2  # 6 q^2 + 2 distinct points of the cube grid
    assert len(s.faces) == 2 * 6 * 8 * 8
    assert 0.95 * 4 / 3 * math.pi * 8 < s.volume < 4 / 3 * math.pi * 8


def test_bad_meshes_get_one_line_errors(pds0, tmp_path):
    ref = read_mesh(pds0)
    cases = {
        "open.tab": (ref.vertices, ref.faces[:-1], "not closed"),
        "inverted.tab": (ref.vertices, ref.faces[:, ::-1], "inward"),
        "metres.tab": (ref.vertices * 1000.0, ref.faces, "metres; pass scale=1e-3"),
    }
    for name, (v, f, what) in cases.items():
        with pytest.raises(ShapeError, match=what) as exc:
            Body.from_file(_write_vf(tmp_path / name, v, f, 0), density_kg_m3=2000.0, spin_period_h=4.0)
        assert "\n" not in str(exc.value) and name in str(exc.value)
    body = Body.from_file(tmp_path / "metres.tab", density_kg_m3=2000.0, spin_period_h=4.0, scale=1e-3)
    np.testing.assert_allclose(body.shape.vertices, ref.vertices, atol=1e-9)
    with pytest.raises(ValueError, match="exactly one"):
        Body.from_file(OBJ, density_kg_m3=2000.0)
    (tmp_path / "b.xyz").write_text("1 2 3\n")
    with pytest.raises(ShapeError, match="unknown mesh format"):
        Body.from_file(tmp_path / "b.xyz", density_kg_m3=2000.0, omega_rad_s=1e-4)


@pytest.fixture(scope="module")
def body() -> Body:
    return Body.from_file(OBJ, density_kg_m3=2000.0, spin_period_h=4.0)


def test_body_constants(body):
    assert body.omega_rad_s == pytest.approx(2 * math.pi / (4 * 3600))
    assert body.mu_km3_s2 == pytest.approx(6.6743e-20 * 2000.0 * 1e9 * body.shape.volume)
    assert body.mean_radius_km == pytest.approx((3 * body.shape.volume / (4 * math.pi)) ** (1 / 3))


def test_sites_by_vertex_xyz_and_latlon_lie_on_the_surface(body):
    v7 = body.shape.vertices[7]
    for where in (7, tuple(v7), {"lat": math.degrees(math.asin(v7[2] / np.linalg.norm(v7))),
                                 "lon": math.degrees(math.atan2(v7[1], v7[0]))}):
        s = body.site(where)
        assert abs(signed_clearance(body.shape, s.position[None])[0]) < 1e-9
        assert np.linalg.norm(s.position - v7) < 1e-6
        assert s.normal @ (v7 / np.linalg.norm(v7)) > 0.5 and abs(np.linalg.norm(s.normal) - 1) < 1e-12
    near = v7 + 0.5 * body.surface_tol_km * body.shape.vertex_normals[7]  # off, within the tolerance
    off = body.site(tuple(near))
    assert abs(signed_clearance(body.shape, off.position[None])[0]) < 1e-9
    assert np.linalg.norm(off.position - v7) < body.surface_tol_km
    with pytest.raises(ValueError, match="km outside the surface") as exc:
        body.site((10.0, 0.0, 0.0))
    assert "\n" not in str(exc.value)
    with pytest.raises(ValueError, match="out of range"):
        body.site(len(body.shape.vertices))


@pytest.fixture(scope="module")
def hop(body):
    return design_hop(body, A_TOP, B_TOP, tf_h=1.0, settings=SMALL, seed=0, init="bo")


def test_a_hop_on_an_obj_body_converges_and_is_audited(hop):
    assert hoplib.design_hop is design_hop
    assert hop.status == "converged" and hop.converged
    assert hop.audit["audit_ok"] is True
    from hoplib.config import schema_defaults

    d_safe = schema_defaults("scp")["d_safe_km"]
    assert hop.settings["scp"]["d_safe_km"] == d_safe
    assert hop.min_clearance_km >= d_safe - hop.settings["scp"]["audit_margin_km"]
    assert 0 < hop.fuel_kg < hop.settings["spacecraft"]["m_wet_kg"] - hop.settings["spacecraft"]["m_dry_kg"]
    df = hop.trajectory
    assert len(df) == 61 and df["t"].iloc[-1] == pytest.approx(3600.0)
    assert 0 < hop.iterations <= hop.settings["scp"]["max_iterations"]
    fig = hop.show()  # no path: the viewer as a plotly figure
    assert {tr.type for tr in fig.data} >= {"mesh3d", "scatter3d"}


def test_the_file_names_its_control_and_reads_back(hop, tmp_path):
    p = hop.to_parquet(tmp_path / "hop.parquet")
    tr = read_trajectory(p)
    assert tr.meta["control_interpolation"] == CONTROL_INTERPOLATION == "acceleration_foh"
    assert tr.control_interpolation == "acceleration_foh"
    assert tr.fuel_kg == pytest.approx(hop.fuel_kg) and tr.meta["status"] == "converged"
    np.testing.assert_allclose(tr.u, hop.solution.u)


def test_control_at_holds_u_first_order(hop):
    sol = hop.solution
    np.testing.assert_allclose(hop.control_at(sol.t), sol.u, atol=0)
    mid = 0.5 * (sol.t[:-1] + sol.t[1:])
    np.testing.assert_allclose(hop.control_at(mid), 0.5 * (sol.u[:-1] + sol.u[1:]), rtol=1e-12, atol=1e-18)
    assert hop.control_at(float(mid[3])).shape == (3,)
    with pytest.raises(ValueError, match="must lie in"):
        hop.control_at(sol.t[-1] + 1.0)


def test_dense_replay_lands_and_holding_force_instead_flies_differently(hop):
    from hoplib.dynamics.propagation import Propagation, propagate

    df = hop.replay(substeps=4)
    sol = hop.solution
    assert len(df) == 60 * 4 + 1
    assert df.attrs["miss_km"] <= hop.settings["scp"]["replay_tol_km"]
    tol = hop.settings["scp"]["replay_tol_km"]
    np.testing.assert_allclose(df[["x", "y", "z"]].to_numpy()[::4], sol.r, atol=tol)
    # the other natural reading of the file, T held first-order, is another control
    prop = Propagation(hop.body.omega_rad_s, sol.v_ex_kms, substeps=4, control="thrust")
    R, _, _ = propagate(sol.r[0], sol.v[0], sol.m[0], sol.t, sol.T, hop.body.gravity, prop)
    assert np.linalg.norm(R[-1] - sol.r[-1]) != pytest.approx(df.attrs["miss_km"], rel=1e-3, abs=1e-9)


def test_obj_one_based_and_pds_zero_based_give_the_same_hop(body, pds0):
    other = Body.from_file(pds0, density_kg_m3=2000.0, spin_period_h=4.0)
    a = design_hop(body, A_TOP, B_TOP, tf_h=1.0, settings=SMALL, init="line")
    b = design_hop(other, A_TOP, B_TOP, tf_h=1.0, settings=SMALL, init="line")
    assert a.status == b.status and a.iterations == b.iterations
    assert a.fuel_kg == pytest.approx(b.fuel_kg, rel=1e-6)
    np.testing.assert_allclose(a.solution.r, b.solution.r, atol=1e-6)


def test_bad_settings_and_inputs_are_refused_before_any_solve(body):
    from hoplib.config import ConfigError

    with pytest.raises(ConfigError, match="n_intervals"):
        design_hop(body, A_TOP, B_TOP, tf_h=1.0, settings={"scp": {"n_intervals": 1}})
    with pytest.raises(ConfigError, match="unknown section"):
        design_hop(body, A_TOP, B_TOP, tf_h=1.0, settings={"scpp": {}})
    with pytest.raises(ValueError, match="tf_h"):
        design_hop(body, A_TOP, B_TOP, tf_h=-1.0)
    with pytest.raises(ValueError, match="outside the surface"):
        design_hop(body, A_TOP, (9.0, 0.0, 0.0), tf_h=1.0)
