"""Corridor sweeps (hoplib.multistart): the multi-start front per mission and its utopia point,
checked by hand against the paper's rule (eq. utopia, hoplib.mission.selection.utopia_distances); the
settings."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hoplib.mission.selection import utopia_distances
from hoplib.multistart.corridors import corridors
from hoplib.multistart.front import at_selected_times, best_of_portfolio, envelope, utopia_best
from hoplib.multistart.settings import CorridorSweepSettings

M_WET, M_DRY = 250.0, 220.0


def _pt(mission, tf_h, fuel, corridor, seed=0, candidate="corridor_sweep", found=True, mid=(0.0, 0.0, 0.0)):
    return {"mission": mission, "seed": seed, "candidate": candidate, "tf_h": tf_h, "fuel_kg": fuel,
            "status": "converged", "converged": found, "iterations": 5, "audit_cruise_km": 0.06,
            "replay_miss_km": 0.001, "found": found, "mid_x": mid[0], "mid_y": mid[1], "mid_z": mid[2],
            "p1_x": np.nan, "p1_y": np.nan, "p1_z": np.nan, "wall_s": 1.0, "formulation": "safe",
            "shared_from_seed": -1, "corridor": corridor}


def test_envelope_is_the_cheapest_found_hop_per_tf_and_its_utopia_point():
    """M02-like: corridor 0 is the catalog's (2.14 kg at 1.5 h, dearer later); corridor 1 is dear at 1.5 h
    and cheap from 1.75 h on.  The front takes corridor 1 wherever it is cheaper, a cheaper hop that failed
    its audit is ignored, and the selected point is the argmin of the paper's utopia distance over the
    front."""
    pool = pd.DataFrame([
        _pt("M02", 1.5, 2.14, 0, candidate="primary"), _pt("M02", 2.0, 2.20, 0), _pt("M02", 3.0, 2.30, 0),
        _pt("M02", 1.5, 1.59, 1, candidate="reverse"), _pt("M02", 2.0, 1.28, 1), _pt("M02", 3.0, 1.31, 1),
        _pt("M02", 3.0, 0.90, 2, found=False),
    ])
    env = envelope(pool, M_WET, M_DRY)
    assert list(env["tf_h"]) == [1.5, 2.0, 3.0]
    assert list(env["fuel_kg"]) == [1.59, 1.28, 1.31] and list(env["corridor"]) == [1, 1, 1]
    d = utopia_distances([1.5, 2.0, 3.0], M_WET - np.array([1.59, 1.28, 1.31]), M_WET, M_DRY)
    np.testing.assert_allclose(env["utopia_d"], d)
    assert env["selected"].sum() == 1
    assert env.loc[env["selected"], "tf_h"].item() == [1.5, 2.0, 3.0][int(np.argmin(d))]
    assert env.loc[env["selected"], "tf_h"].item() == 2.0  # 1.28 kg at 2.0 h: cheaper and close in time


def test_envelope_keeps_the_selected_hop_on_a_tie_as_the_catalog_does():
    """A candidate 1e-5 kg cheaper than the selected hop at the same t_f is solver noise (TIE_KG): the
    front keeps the primary there, as best_of_portfolio does; 1 g cheaper wins."""
    pool = pd.DataFrame([_pt("M01", 4.0, 1.45313, 0, candidate="primary"),
                         _pt("M01", 4.0, 1.45312, 0, candidate="sobol_1"), _pt("M01", 2.0, 1.84, 0)])
    assert envelope(pool, M_WET, M_DRY).set_index("tf_h").loc[4.0, "candidate"] == "primary"
    pool.loc[1, "fuel_kg"] = 1.45213
    assert envelope(pool, M_WET, M_DRY).set_index("tf_h").loc[4.0, "candidate"] == "sobol_1"


def test_utopia_best_takes_the_selected_point_beside_the_catalog():
    rows = [_pt("M01", 1.5, 1.20, 0, candidate="primary", mid=(0, 0, 0)),
            _pt("M01", 1.5, 1.00, 1, candidate="line", mid=(10, 0, 0))]
    df = pd.DataFrame(rows).drop(columns="corridor")
    corr, lab = corridors(df, 1.5)
    best = best_of_portfolio(lab, corr)
    pool = pd.concat([lab, pd.DataFrame([_pt("M01", 2.0, 0.80, 1), _pt("M01", 3.0, 0.79, 1)])],
                     ignore_index=True)
    env = envelope(pool, M_WET, M_DRY)
    ub = utopia_best(env, best).set_index("mission")
    sel = env[env["selected"]].iloc[0]
    assert ub.loc["M01", "fuel_kg"] == sel["fuel_kg"] and ub.loc["M01", "tf_h"] == sel["tf_h"]
    assert ub.loc["M01", "catalog_fuel_kg"] == pytest.approx(1.20)
    assert ub.loc["M01", "saving_kg"] == pytest.approx(1.20 - sel["fuel_kg"])
    assert list(ub.reset_index().columns) == list(best.columns)
    with pytest.raises(ValueError, match="no found hop at any t_f"):
        utopia_best(env[env["mission"] != "M01"], best)


def test_selected_tf_rule_counts_every_hop_at_a_selected_flight_time():
    """selected_tf: a corridor-sweep row (here a paper start) at a t_f that a seed selected is one more hop
    at the catalog's flight time and wins when cheaper; a cheaper row at a t_f no seed selected, or one that
    failed its audit, does not enter the rule."""
    runs = pd.DataFrame([_pt("M01", 4.0, 1.45, 0, candidate="primary", seed=0),
                         _pt("M01", 3.5, 1.50, 0, candidate="primary", seed=1),
                         _pt("M01", 4.0, 1.47, 0, candidate="line", seed=0)])
    sw = pd.DataFrame([_pt("M01", 3.5, 1.40, -1, candidate="paper_start"),
                       _pt("M01", 4.0, 1.42, -1, candidate="front_repair", found=False),
                       _pt("M01", 4.5, 1.10, -1, candidate="corridor_sweep")])
    sel = at_selected_times(runs, sw)
    assert list(sel["tf_h"]) == [3.5, 4.0]
    corr, lab = corridors(runs.drop(columns="corridor"), 1.5)
    best = best_of_portfolio(pd.concat([lab, sel], ignore_index=True), corr).iloc[0]
    assert (best["fuel_kg"], best["tf_h"], best["candidate"]) == (1.40, 3.5, "paper_start")
    assert best_of_portfolio(lab, corr).iloc[0]["fuel_kg"] == 1.45


def test_corridor_sweep_settings_name_the_problem():
    from hoplib.config import schema_defaults

    full = schema_defaults("corridor_sweep")
    on = {**full, "enabled": True, "selection": "utopia"}
    assert CorridorSweepSettings.from_config(on).selection == "utopia"
    with pytest.raises(ValueError, match="missing key"):
        CorridorSweepSettings.from_config({"enabled": True})
    with pytest.raises(ValueError, match="selection must be one of"):
        CorridorSweepSettings.from_config({**full, "enabled": True, "selection": "cheapest"})
    with pytest.raises(ValueError, match="needs corridor_sweep.enabled"):
        CorridorSweepSettings.from_config({**full, "enabled": False, "selection": "utopia"})
    assert not CorridorSweepSettings.from_config(on).paper_starts
    assert CorridorSweepSettings.from_config({**full, "enabled": True, "selection": "utopia",
                                              "paper_starts": True}).paper_starts
    with pytest.raises(ValueError, match="paper_starts needs corridor_sweep.enabled"):
        CorridorSweepSettings.from_config({**full, "enabled": False, "selection": "selected_tf",
                                           "paper_starts": True})
    with pytest.raises(ValueError, match="unknown key"):
        CorridorSweepSettings.from_config({**on, "paper_start": True})
    with pytest.raises(ValueError, match="repair_rounds must be an integer"):
        CorridorSweepSettings.from_config({**full, "repair_rounds": -1})
