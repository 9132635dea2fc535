"""The portfolio's coarse screen (config portfolio.screen_intervals, hoplib.multistart.screen): the
interpolation of a coarse solution onto the fine grid, the screen's corridor decision on constructed
inputs, and the setting's validation."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from conftest import REPO

from hoplib.config import ConfigError, load_config
from hoplib.multistart.screen import SCREENED, refine_reference, screen_plan, screened_row
from hoplib.multistart.settings import PortfolioSettings


def _coarse(n: int = 10, tf_s: float = 3600.0) -> SimpleNamespace:
    """A smooth hop on n + 1 nodes: r a cubic in t (km), v its derivative (km/s), m decreasing (kg)."""
    t = np.linspace(0.0, tf_s, n + 1)
    s = t / tf_s
    r = np.stack([2.0 * s, 3.0 * s**2 - 2.0 * s**3, s * (1.0 - s)], axis=1)
    v = np.stack([2.0 + 0 * s, 6.0 * s - 6.0 * s**2, 1.0 - 2.0 * s], axis=1) / tf_s
    return SimpleNamespace(t=t, r=r, v=v, m=250.0 - 2.0 * s)


def test_refined_reference_reproduces_the_coarse_nodes_at_the_shared_times():
    c = _coarse(10)
    ref = refine_reference(c, 30, "bo+screen")
    assert ref.r.shape == ref.v.shape == (31, 3) and ref.z.shape == (31,) and ref.init == "bo+screen"
    assert np.array_equal(ref.r[::3], c.r) and np.array_equal(ref.v[::3], c.v)
    assert np.allclose(ref.z[::3], np.log(c.m), rtol=0, atol=1e-15)
    # a cubic path with its exact velocities is reproduced between the nodes too (Hermite interpolation)
    fine = _coarse(30)
    assert np.allclose(ref.r, fine.r, atol=1e-12) and np.allclose(ref.v, fine.v, atol=1e-15)
    # any other node count: the end points and a monotone log-mass
    odd = refine_reference(c, 17)
    assert np.array_equal(odd.r[[0, -1]], c.r[[0, -1]]) and np.all(np.diff(odd.z) < 0)


def _hop(mid, fuel, converged=True):
    """A 3-node path whose mid-arc point is ``mid`` (km), its coarse fuel (kg) and convergence."""
    mid = np.asarray(mid, float)
    return SimpleNamespace(r=np.array([[-10.0, 0, 0], mid, [10.0, 0, 0]]), fuel_kg=fuel,
                           status="converged" if converged else "stalled")


def test_screen_plan_finishes_the_cheapest_of_each_corridor_not_yet_finished():
    # corridors: {0, 1} near the primary's anchor (y = 0), {2, 3, 4} at y = 5, {5} at y = -5 (not converged)
    hops = [_hop((0, 0.2, 0), 1.0), _hop((0, 0.1, 0), 0.9), _hop((0, 5.0, 0), 1.3), _hop((0, 5.5, 0), 1.2),
            _hop((0, 5.9, 0), 1.1, converged=False), _hop((0, -5.0, 0), 0.5, converged=False)]
    lab, queues, held = screen_plan(hops, [("primary", np.array([0.0, 0.0, 0.0]))], 1.0)
    assert lab[0] == lab[1] and lab[2] == lab[3] == lab[4] and len(set(lab)) == 3
    assert held == {int(lab[0]): "primary"}
    # the primary's corridor: nothing to finish; y = 5: converged ones in increasing coarse fuel; y = -5:
    # no converged coarse candidate, nothing to finish
    assert queues == [[3, 2]]
    # no anchor: every corridor with a converged candidate is finished from its cheapest
    _, queues, held = screen_plan(hops, [], 1.0)
    assert held == {} and queues == [[1, 0], [3, 2]]
    # a coarse solve that passed the convergence tests but not the coarse audit still opens its corridor
    hops[5].status = "unsafe"
    _, queues, _ = screen_plan(hops, [("primary", np.zeros(3))], 1.0)
    assert queues == [[3, 2], [5]]
    assert screen_plan([], [], 1.0)[1] == []


def test_a_screened_row_is_no_number_downstream():
    row = {"fuel_kg": 1.2, "status": "converged", "converged": True, "found": True, "iterations": 7,
           "audit_cruise_km": 0.3, "replay_miss_km": 1e-4, "mid_x": 1.0}
    out = screened_row(row)
    assert out["status"] == SCREENED and not out["found"] and not out["converged"] and out["iterations"] == 0
    assert np.isnan(out["fuel_kg"]) and np.isnan(out["audit_cruise_km"]) and out["mid_x"] == 1.0


@pytest.mark.parametrize("bad", [0, 1, 2.5, "100", True])
def test_schema_and_settings_refuse_a_bad_screen(bad, config):
    with pytest.raises(ConfigError, match="screen_intervals"):
        load_config(overrides={"portfolio": {"screen_intervals": bad}})
    with pytest.raises(ConfigError, match="screen_intervals"):
        PortfolioSettings.from_config({**config["portfolio"], "screen_intervals": bad})


def test_settings_refuse_an_unknown_finish(config):
    with pytest.raises(ConfigError, match="screen_finish"):
        load_config(overrides={"portfolio": {"screen_finish": "interpolated"}})
    with pytest.raises(ConfigError, match="screen_finish"):
        PortfolioSettings.from_config({**config["portfolio"], "screen_finish": "warm"})


def test_the_screen_is_off_by_default(config):
    assert config["portfolio"]["screen_intervals"] is None
    st = PortfolioSettings.from_config(config["portfolio"])
    assert st.screen_intervals is None and st.screen_finish == "start"
    smoke = load_config(REPO / "config" / "smoke.yaml")
    assert smoke["portfolio"]["screen_intervals"] is None
    on = load_config(overrides={"portfolio": {"screen_intervals": 100}})
    assert on["portfolio"]["screen_intervals"] == 100
