"""A body of the public API beyond one mesh: a finer clearance / audit mesh (as the pipeline's safe
formulation audits on eros022540.tab), a gravity grid for the linearization, the mesh checks read from the
schema's ``mesh`` section, and the study's Eros from the project config (that one needs the PDS files and
skips without them, as the other tests of NEAR data do)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import find_data

from hoplib import Body, ShapeError, design_hop
from hoplib.config import ConfigError, MeshSettings, schema_defaults
from hoplib.models.body import Shape, read_mesh
from hoplib.models.geometry import signed_clearance

REPO = Path(__file__).resolve().parents[1]
OBJ = REPO / "examples" / "bilobed.obj"
SMALL = {"scp": {"n_intervals": 40, "trust_rule": "scvx", "keep_active_points": True, "glide_radius_km": 0.2,
                 "trust_init_km": 1.0, "trust_max_km": 2.0},
         "warmstart": {"n_nodes": 40, "control_box_km": 3.0}}
A_TOP, B_TOP = (-0.95, 0.0, 1.0), (0.75, 0.0, 0.9)


@pytest.fixture(scope="module")
def body() -> Body:
    return Body.from_file(OBJ, density_kg_m3=2000.0, spin_period_h=4.0)


@pytest.fixture(scope="module")
def fine(body) -> Shape:
    """A finer mesh of (nearly) the same body: every face split in four, pushed out by 1 % along the radius
    (so that its surface is measurably another one, km)."""
    import trimesh

    v, f = trimesh.remesh.subdivide(body.shape.vertices, body.shape.faces)
    out = Shape(np.ascontiguousarray(v * 1.01), np.ascontiguousarray(f, dtype=np.int64), "fine", "fine.tab")
    out.validate()
    return out


def test_one_mesh_serves_everything_by_default(body):
    assert body.clearance is body.shape and body.audit is body.shape
    assert body.constraint_shape("safe") is body.shape and body.gravity_grid is None
    assert body.mesh == MeshSettings.from_config(schema_defaults("mesh"))


def test_finer_clearance_and_audit_meshes_are_used(body, fine, tmp_path):
    two = body.with_shapes(clearance=fine, audit=fine)
    assert two.shape is body.shape and two.clearance is fine and two.audit is fine
    assert two.constraint_shape("paper") is body.shape  # the published method: the gravity mesh
    s = two.site(7)  # a vertex of the gravity mesh, projected onto the clearance mesh
    assert abs(signed_clearance(fine, s.position[None])[0]) < 1e-9
    assert abs(signed_clearance(body.shape, s.position[None])[0]) > 1e-3
    assert two.with_shapes(audit=body.shape).clearance is fine  # one at a time
    hop = design_hop(two, A_TOP, B_TOP, tf_h=1.0, settings=SMALL, init="line")
    r = hop.solution.r
    np.testing.assert_allclose(r[0], two.site(A_TOP).position, atol=1e-6)  # the solve's sites: the fine ones
    np.testing.assert_allclose(hop.trajectory["clearance"], signed_clearance(fine, r), atol=1e-12)
    meta = hop.metadata()["body"]
    assert meta["clearance_source"] == meta["audit_source"] == "fine.tab" and meta["source"] == str(OBJ)
    assert hop.audit, "the hop is audited"


def test_a_mesh_of_another_body_is_refused(body):
    big = Shape(body.shape.vertices * 2.0, body.shape.faces, "big", "big.tab")
    with pytest.raises(ShapeError, match="another body") as exc:
        body.with_shapes(audit=big)
    assert "\n" not in str(exc.value)


def test_a_gravity_grid_is_built_saved_reloaded_and_flown(body, tmp_path):
    from hoplib.models.gravity.grid.store import GridMismatchError, save_grid

    with pytest.raises(ConfigError, match="gravity grid"):
        design_hop(body, A_TOP, B_TOP, tf_h=1.0, settings={**SMALL, "scp": {**SMALL["scp"],
                                                                           "gravity_source": "grid"}})
    g = body.with_gravity_grid({"spacing_km": 0.2, "half_extent_km": [4.0, 3.0, 3.0],
                                "outer_half_extent_km": None})
    P = np.array([[0.0, 0.0, 1.3], [-2.4, 0.3, 0.2]])  # km, off the surface
    exact, _ = body.gravity.field(P)
    grid, _ = g.gravity_grid.field(P)
    assert np.abs(grid - exact).max() < 1e-3 * np.abs(exact).max()
    path = save_grid(g.gravity_grid, tmp_path / "grid.parquet")
    again = body.with_gravity_grid(path)
    np.testing.assert_allclose(again.gravity_grid.field(P)[0], grid, rtol=1e-12)
    with pytest.raises(GridMismatchError):
        Body.from_file(OBJ, density_kg_m3=2500.0, spin_period_h=4.0).with_gravity_grid(path)
    settings = {**SMALL, "scp": {**SMALL["scp"], "gravity_source": "grid"}}
    on_grid = design_hop(again, A_TOP, B_TOP, tf_h=1.0, settings=settings, init="line")
    on_exact = design_hop(body, A_TOP, B_TOP, tf_h=1.0, settings=SMALL, init="line")
    assert on_grid.status == on_exact.status == "converged"
    assert on_grid.fuel_kg == pytest.approx(on_exact.fuel_kg, rel=1e-2)


def test_mesh_checks_come_from_the_schema_and_can_be_overridden(body, tmp_path):
    d = schema_defaults("mesh")
    assert d == {"metre_radius_km": 1000.0, "site_tolerance_edges": 1.0, "cli_surface_tol_km": 0.5,
                 "volume_rel_tol": 0.05}
    strict = Body.from_file(OBJ, density_kg_m3=2000.0, spin_period_h=4.0, mesh={"site_tolerance_edges": 0.25})
    assert strict.surface_tol_km == pytest.approx(0.25 * body.surface_tol_km)
    v7 = body.shape.vertices[7]
    off = tuple(v7 + 0.5 * body.surface_tol_km * body.shape.vertex_normals[7])  # km
    body.site(off)
    with pytest.raises(ValueError, match="outside the surface") as exc:
        strict.site(off)
    assert "\n" not in str(exc.value) and "0.25 x its mean edge length" in str(exc.value)
    metres = tmp_path / "metres.obj"  # the same body in metres: refused, unless told it is one
    metres.write_text("".join(f"v {x * 1e3} {y * 1e3} {z * 1e3}\n" for x, y, z in body.shape.vertices)
                      + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in body.shape.faces))
    with pytest.raises(ShapeError, match="scale=1e-3") as exc:
        read_mesh(metres)
    assert "\n" not in str(exc.value)
    assert read_mesh(metres, mesh=MeshSettings(1e4, 1.0, 0.5, 0.05)).volume > 1e9  # km^3: a 1500 km body
    with pytest.raises(ConfigError, match="mesh"):
        Body.from_file(OBJ, density_kg_m3=2000.0, spin_period_h=4.0, mesh={"no_such_key": 1})


def test_eros_from_the_config_is_the_pipelines_body(monkeypatch):
    """Body.from_config: gravity on eros001708.tab, clearance and audit on eros022540.tab (one mesh object),
    Table II's density, spin and ballistic baseline; a paper site (a vertex of the gravity mesh) is
    projected onto the fine mesh exactly as the pipeline does (hoplib.mission.setup.project_mission)."""
    from hoplib.config import load_config
    from hoplib.models.body import snap_site
    from hoplib.models.geometry import project_site

    data = find_data("eros022540.tab").parent
    find_data("eros001708.tab")
    monkeypatch.setenv("HOPLIB_DATA_DIR", str(data))
    cfg = load_config(REPO / "config" / "config.yaml")
    eros = Body.from_config(cfg)
    assert len(eros.shape.faces) == 1708 and len(eros.clearance.faces) == 22540
    assert eros.audit is eros.clearance and eros.name == "eros001708"
    assert eros.density_kg_m3 == 2670.0 and eros.omega_rad_s == pytest.approx(3.312e-4)
    assert eros.baseline == (4.463e-4, 8.43)
    radius = cfg["scp"]["site_normal_radius_km"]
    coarse = snap_site(eros.shape, "P1", cfg["sites_km"]["P1"])
    want = project_site(eros.clearance, coarse, radius)
    got = eros._sites({"vertex": coarse.vertex, "name": "P1"}, "", radius, "safe")
    np.testing.assert_array_equal(got[0].position, coarse.position)  # the warm start's site: the vertex
    np.testing.assert_array_equal(got[1].position, want.position)
    np.testing.assert_array_equal(got[1].normal, want.normal)
    assert got[1].name == "P1" and math.isclose(float(np.linalg.norm(want.normal)), 1.0)
