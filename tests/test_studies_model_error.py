"""Model-error study: truth-model fields and closed-loop flights on them.

References: the exact polyhedral gravity (Werner & Scheeres 1996) of an independently built truth body
(shifted or other shape); the final-value theorem for the PD tracker (a constant acceleration error da
leaves a steady-state position error da / K_p); hand-written config errors.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_gravity_sh import icosphere

from hoplib.dynamics.tracker import Reference, TrackerSettings
from hoplib.models.body import Shape
from hoplib.models.gravity.polyhedron import PolyhedralGravity
from hoplib.studies import Trajectory
from hoplib.studies.model_error import config as me_config
from hoplib.studies.model_error import flight as me_flight
from hoplib.studies.model_error import summary as me_summary
from hoplib.studies.model_error import truth as me_truth

OMEGA = 3.312e-4
RHO = 2670.0


@pytest.fixture(scope="module")
def body() -> Shape:
    return icosphere(2, (5.0, 4.0, 3.0))


@pytest.fixture(scope="module")
def design(body) -> PolyhedralGravity:
    return PolyhedralGravity(body, RHO)


def _points(n: int = 20, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    return 7.0 * d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(1.0, 1.5, (n, 1))


def test_config_errors():
    assert [
        m.name
        for m in me_config.truth_models_from_config([{"name": "a"}, {"name": "b", "density_scale": 1.1}])
    ] == [
        "a",
        "b",
    ]
    bad = [
        ([{"name": "a"}, {"name": "a"}], "duplicate"),
        ([{"name": "nominal"}], "reserved"),
        ([{"name": "a", "density_scale": -1.0}], "density_scale"),
        ([{"name": "a", "density_scale": "sigma"}], "density_scale"),
        ([{"name": "a", "com_offset_km": [0.0, 1.0]}], "com_offset_km"),
        ([{"name": "a", "colour": 1}], "unknown key"),
        ([{"density_scale": 1.0}], "needs a name"),
    ]
    for entries, msg in bad:
        with pytest.raises(ValueError, match=msg):
            me_config.truth_models_from_config(entries)


def test_density_scale_and_com_offset_match_independent_bodies(body, design):
    """s and d: the truth field equals the exact gravity of the body at density s rho, translated by d, plus
    the centrifugal change -w^2 (d_x, d_y, 0) of the rotation axis moving with the centre of mass."""
    d = np.array([0.04, -0.03, 0.05])
    model = me_config.TruthModel("t", None, 1.03, tuple(d))
    truth = me_truth.build_truth(model, body, design, RHO)
    tg = me_truth.truth_gravity(truth, design, OMEGA)
    moved = PolyhedralGravity(Shape(body.vertices + d, body.faces), RHO * 1.03)
    P = _points()
    g, J = tg.field(P)
    want = moved.acceleration(P) - OMEGA**2 * np.array([d[0], d[1], 0.0])
    np.testing.assert_allclose(g, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
    np.testing.assert_allclose(J, moved.gradient(P), rtol=1e-9, atol=1e-9 * np.abs(J).max())


def test_exact_shape_difference_is_the_other_body(body, design):
    """Design field + (exact truth shape - exact design shape) = the truth shape's exact gravity."""
    other = icosphere(3, (5.1, 3.9, 3.05))
    model = me_config.TruthModel("t", "other.tab")
    truth = me_truth.build_truth(model, body, design, RHO, truth_shape=other)
    P = _points()
    g = me_truth.truth_gravity(truth, design, OMEGA, exact=True).acceleration(P)
    want = PolyhedralGravity(other, RHO).acceleration(P)
    np.testing.assert_allclose(g, want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
    with pytest.raises(ValueError, match="tube"):
        me_truth.truth_gravity(truth, design, OMEGA)


def test_exact_truth_gravity_is_the_truth_body_and_flies_in_its_compiled_propagator(body, design):
    """The open-loop field: s times the truth shape's exact gravity translated by d, minus the centrifugal
    change; propagated by the cached compiled loop, the same path as the point-by-point RK4."""
    from hoplib.dynamics.propagation import Propagation, propagate

    other = icosphere(3, (5.1, 3.9, 3.05))
    d = np.array([0.04, -0.03, 0.05])
    truth = me_truth.build_truth(me_config.TruthModel("t", "other.tab", 0.97, tuple(d)), body, design, RHO,
                                 truth_shape=other)
    tg = me_truth.exact_truth_gravity(truth, OMEGA)
    P = _points()
    moved = PolyhedralGravity(Shape(other.vertices + d, other.faces), RHO * 0.97)
    want = moved.acceleration(P) - OMEGA**2 * np.array([d[0], d[1], 0.0])
    np.testing.assert_allclose(tg.acceleration(P), want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
    nominal = me_truth.build_truth(me_config.TruthModel("nominal"), body, design, RHO)
    np.testing.assert_allclose(me_truth.exact_truth_gravity(nominal, OMEGA).acceleration(P),
                               design.acceleration(P), rtol=1e-12, atol=1e-12 * np.abs(want).max())
    t = np.linspace(0.0, 600.0, 7)
    u = np.zeros((7, 3))
    prop = Propagation(OMEGA, 3.0, substeps=3)
    R1, V1, _ = propagate(np.array([6.5, 0.0, 1.0]), np.zeros(3), 250.0, t, u, tg, prop)
    R2, V2, _ = propagate(np.array([[6.5, 0.0, 1.0]] * 5), np.zeros((5, 3)), 250.0, t, u, tg, prop)
    np.testing.assert_allclose(R1, R2[:, 0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(V1, V2[:, 0], rtol=1e-12, atol=1e-15)


def _line_reference(n: int = 40, tf: float = 2000.0) -> Reference:
    r = np.stack([np.linspace(-6.0, 6.0, n + 1), np.full(n + 1, 0.5), np.full(n + 1, 4.0)], axis=1)
    v = np.tile([12.0 / tf, 0.0, 0.0], (n + 1, 1))
    return Reference(0.0, tf / n, r, v, np.zeros((n + 1, 3)), np.full(n + 1, np.log(250.0)))


def test_tube_matches_exact_difference_near_the_reference(body, design):
    """On the reference samples the tube is the exact difference; 20 m off the path its error is a small
    fraction of the difference itself (first-order Taylor term)."""
    other = icosphere(3, (5.1, 3.9, 3.05))
    truth = me_truth.build_truth(me_config.TruthModel("t", "o"), body, design, RHO, truth_shape=other)
    ref = _line_reference()
    tube = me_truth.reference_tube(truth, ref, 2)
    tg = me_truth.truth_gravity(truth, design, OMEGA, tube)
    ex = me_truth.truth_gravity(truth, design, OMEGA, exact=True)
    P = tube[0][5:-5:7]
    dg = ex.acceleration(P) - design.acceleration(P)
    np.testing.assert_allclose(tg.acceleration(P), ex.acceleration(P), rtol=0, atol=1e-10 * np.abs(dg).max())
    rng = np.random.default_rng(0)
    off = P + rng.normal(size=P.shape) * 0.02 / np.sqrt(3)
    dg_off = ex.acceleration(off) - design.acceleration(off)
    err = np.linalg.norm(tg.acceleration(off) - ex.acceleration(off), axis=1)
    assert np.max(err) < 0.02 * np.max(np.linalg.norm(dg_off, axis=1))


def _hover(body, design, n: int = 40, tf: float = 3000.0) -> Trajectory:
    """A hover 3 km above the body's top, the design model's gravity and centrifugal term cancelled by u."""
    p = np.array([0.3, 0.2, 6.0])
    g = design.acceleration(p)[0]
    u = -(g + OMEGA**2 * np.array([p[0], p[1], 0.0]))
    t = np.linspace(0.0, tf, n + 1)
    return Trajectory(
        t=t,
        r=np.tile(p, (n + 1, 1)),
        v=np.zeros((n + 1, 3)),
        m=np.full(n + 1, 250.0),
        T=np.tile(u * 250.0, (n + 1, 1)),
        u=np.tile(u, (n + 1, 1)),
        sigma=np.full(n + 1, np.nan),
        clearance=np.full(n + 1, 3.0),
        cruise=np.ones(n + 1, bool),
        meta={"mission": "M01", "seed": 0},
    )


def test_closed_loop_density_error_gives_pd_steady_state_offset(body, design):
    """Density +5% under a PD tracker (no dispersion, no noise): miss -> |da| / K_p with da = 0.05 g
    (final-value theorem; gravity-gradient and centrifugal stiffness ~1e-7 s^-2 << K_p shift it < 0.1%)."""
    from hoplib.models.geometry import surface_index

    tr = _hover(body, design)
    tracker = TrackerSettings(
        runs=2,
        kp_s2=1e-3,
        kv_s=5e-2,
        sigma_r0_km=0.0,
        sigma_actuation=0.0,
        substeps=5,
        exact_gravity_runs=0,
        audit_threshold_km=0.15,
    )
    st = me_config.ModelErrorSettings(
        runs=2, seeds=(0,), open_loop_substeps=2, tube_points_per_interval=2, exact_check_runs=0,
        clearance_shape="unused.tab",
    )
    ctx = me_flight.FlightContext(design, surface_index(body), OMEGA, 0.01, 2.157, tracker, 0.8)
    rows = {}
    for name, s in (("nominal", 1.0), ("plus5", 1.05)):
        truth = me_truth.build_truth(me_config.TruthModel(name, None, s), body, design, RHO)
        rows[name] = me_flight.fly_trajectory(tr, truth, ctx, st)
    da = 0.05 * np.linalg.norm(design.acceleration(tr.r[0])[0])
    assert rows["nominal"]["miss_max_m"] < 1e-6
    assert rows["plus5"]["miss_max_m"] == pytest.approx(da / 1e-3 * 1e3, rel=2e-3)
    # open loop drifts without feedback: much farther than the tracked offset
    assert rows["plus5"]["open_drift_m"] > 10 * rows["plus5"]["miss_max_m"]
    assert rows["nominal"]["open_drift_m"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("configfile", ["config/config.yaml", "config/smoke.yaml"])
def test_dag_has_one_job_per_truth_model(configfile):
    """Dry run: one model_error_model job per montecarlo.truth_models entry plus the design model, one
    aggregation and one gravity table."""
    import yaml
    from test_workflow import REPO, _job_counts

    cfg = yaml.safe_load((REPO / configfile).read_text())
    c = _job_counts("--configfile", configfile)
    assert c["model_error_model"] == len(cfg["montecarlo"]["truth_models"]) + 1, c
    assert c["model_error"] == 1 and c["gravity_sh_table"] == 1, c


def test_workflow_file_helpers():
    files = {
        "eros022540.tab": {},
        "eros022540.lbl": {},
        "x.tab": {},
        "n15acoeff.tab": {},
        "n15acoeff.lbl": {},
    }
    assert me_config.label_files("eros022540.tab", files) == ["resources/eros022540.lbl"]
    assert me_config.label_files("x.tab", files) == []
    got = me_config.truth_model_files({"name": "a", "shape": "x.tab", "com_offset_km": "near15a"}, files)
    assert got == {
        "truth_shape": "resources/x.tab",
        "truth_shape_lbl": [],
        "near15a": "resources/n15acoeff.tab",
        "near15a_lbl": "resources/n15acoeff.lbl",
    }
    assert me_config.truth_model_files(None, files) == {}
    cfg = {
        "data": {"files": files},
        "montecarlo": {"truth_models": [{"name": "a", "shape": "y.tab"}]},
        "model_error": {"clearance_shape": "x.tab", "gravity_table": {"shapes": ["x.tab"]}},
    }
    with pytest.raises(ValueError, match="truth_models a: shape y.tab is not in data.files"):
        me_config.check_data_files(cfg)


def test_summary_pairs_runs_with_the_design_model():
    """Hand-built tables: 99.7th percentile and max over all runs (numpy), the paired miss change against the
    design model run by run, the clearance minimum with its lower-bound flag, the nominal MC row last."""
    import pandas as pd

    runs, per = [], []
    for model, shift in (("nominal", 0.0), ("t", 0.5)):
        for mission in ("M01", "M02"):
            for i in range(10):
                runs.append(
                    {
                        "model": model,
                        "mission": mission,
                        "seed": 0,
                        "run": i,
                        "miss_m": i + shift,
                        "vterm_mms": 2.0 * i,
                        "min_clearance_m": 100.0 + i - shift,
                        "sat_frac": 0.0,
                    }
                )
            per.append(
                {
                    "model": model,
                    "mission": mission,
                    "seed": 0,
                    "density_scale": 1.0 + shift,
                    "com_offset_m": 0.0,
                    "min_clearance_m": 100.0 - shift,
                    "min_clearance_is_lower_bound": model == "t",
                    "open_drift_m": 10.0 * shift,
                    "open_miss_m": 1.0,
                    "open_min_clearance_m": 50.0,
                    "exact_check_dmiss_max_m": np.nan,
                }
            )
    runs, per = pd.DataFrame(runs), pd.DataFrame(per)
    s = me_summary.summarize_models(per, runs, {"runs_total": 7, "miss_p997_m": 1.0})
    assert list(s["model"][:2]) == ["nominal", "t"] and s["model"].iloc[-1].startswith("nominal Monte Carlo")
    t = s.iloc[1]
    miss = runs[runs["model"] == "t"]["miss_m"]
    assert t["miss_p997_m"] == pytest.approx(np.percentile(miss, 99.7)) and t["miss_max_m"] == 9.5
    assert t["dmiss_vs_nominal_max_m"] == pytest.approx(0.5) and s.iloc[0]["dmiss_vs_nominal_max_m"] == 0.0
    assert t["min_clearance_m"] == 99.5 and bool(t["min_clearance_is_lower_bound"])
    assert t["open_drift_max_m"] == 5.0 and s.iloc[-1]["runs"] == 7
