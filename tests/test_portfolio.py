"""Multi-start portfolio (hoplib.multistart): distinct BO minima, the found test, corridor
bookkeeping across seeds and candidates, and the best-of-portfolio catalog, on constructed inputs whose
answers are known by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hoplib.mission.floors import found
from hoplib.multistart.corridors import corridors
from hoplib.multistart.front import best_of_portfolio
from hoplib.multistart.rows import RUN_UNITS, candidate_row
from hoplib.multistart.settings import PortfolioSettings
from hoplib.multistart.starts import distinct_minima


def test_distinct_minima_skip_the_best_and_its_neighbours():
    # J increasing down the rows: the best (0,0,0); (1,0,0) is within 3 km of it; (5,0,0) is taken; (6,0,0)
    # is within 3 km of (5,0,0); (0,8,0) is taken and the count (2) stops the scan before (0,0,9)
    trials = np.array([[0, 0, 0, 1.0], [1, 0, 0, 2.0], [5, 0, 0, 3.0], [6, 0, 0, 4.0], [0, 8, 0, 5.0],
                       [0, 0, 9, 6.0]], float)
    rng = np.random.default_rng(3)
    shuffled = trials[rng.permutation(len(trials))]  # the evaluation order does not matter
    got = distinct_minima(shuffled, 2, 3.0)
    assert np.array_equal(got, np.array([[5, 0, 0], [0, 8, 0]], float))
    assert distinct_minima(shuffled, 0, 3.0).shape == (0, 3)
    assert distinct_minima(shuffled, 9, 100.0).shape == (0, 3)  # nothing far enough from the best
    with pytest.raises(ValueError, match="min_separation_km"):
        distinct_minima(trials, 1, 0.0)


def _row(mission, seed, candidate, fuel, mid, found=True, clr=0.06):
    r = {k: math.nan for k in RUN_UNITS}
    r.update(mission=mission, seed=seed, candidate=candidate, tf_h=2.0, fuel_kg=fuel, status="converged",
             converged=found, iterations=9, audit_cruise_km=clr, replay_miss_km=0.001, found=found,
             mid_x=mid[0], mid_y=mid[1], mid_z=mid[2], wall_s=1.0, formulation="safe")
    return r


def test_corridors_and_best_of_portfolio_by_hand():
    rows = [
        # M01: two corridors 10 km apart; the cheapest hop (0.9 kg, seed 1 line) lies in corridor 1
        _row("M01", 0, "primary", 1.2, (0, 0, 0)), _row("M01", 0, "line", 1.0, (0.5, 0, 0)),
        _row("M01", 1, "primary", 1.3, (0, 0.4, 0)), _row("M01", 1, "line", 0.9, (10, 0, 0)),
        # a cheaper hop that did not pass its audit is not found and cannot be chosen
        _row("M01", 1, "gp_minimum_1", 0.5, (20, 0, 0), found=False),
        # M02: nothing found: the cheapest primary stands, not converged
        _row("M02", 0, "primary", 2.0, (0, 0, 0), found=False),
        _row("M02", 1, "primary", 2.2, (0, 0, 0), found=False),
    ]
    df = pd.DataFrame(rows)
    corr, lab = corridors(df, 1.5)
    m1 = corr[corr["mission"] == "M01"].set_index("corridor")
    assert list(m1.index) == [0, 1]
    assert m1.loc[0, "found"] == 3 and m1.loc[0, "fuel_kg"] == pytest.approx(1.0)
    assert m1.loc[0, "seeds"] == "0,1" and m1.loc[1, "candidates"] == "line"
    assert m1.loc[1, "fuel_kg"] == pytest.approx(0.9)
    assert (lab.loc[~lab["found"], "corridor"] == -1).all()
    best = best_of_portfolio(lab, corr).set_index("mission")
    assert best.loc["M01", "fuel_kg"] == pytest.approx(0.9) and best.loc["M01", "corridor"] == 1
    assert best.loc["M01", "seed"] == 1 and best.loc["M01", "candidate"] == "line"
    assert best.loc["M01", "catalog_fuel_kg"] == pytest.approx(1.25)  # mean of the primaries
    assert best.loc["M01", "saving_kg"] == pytest.approx(0.35) and best.loc["M01", "n_corridors"] == 2
    assert not best.loc["M02", "converged"] and best.loc["M02", "fuel_kg"] == pytest.approx(2.0)
    assert best.loc["M02", "n_corridors"] == 0


def test_found_is_the_audits_verdict_on_a_converged_solve():
    r = np.linspace([0, 0, 0], [4, 0, 0], 5)
    base = {"converged": True, "tf_s": 7200.0, "fuel_kg": 1.0, "status": "converged", "iterations": 5,
            "audit_min_flown_cruise_km": 0.0495, "replay_miss_km": 0.002, "audit_ok": True, "r": r,
            "formulation": "safe"}
    ok = candidate_row(base, "M01", 0, "primary", None, 0.0)
    assert ok["found"] and ok["tf_h"] == pytest.approx(2.0) and ok["mid_x"] == pytest.approx(2.0)
    # a glide or velocity failure the clearance and position figures do not show
    assert not candidate_row({**base, "audit_ok": False}, "M01", 0, "x", None, 0.0)["found"]
    assert not candidate_row({**base, "converged": False}, "M01", 0, "x", None, 0.0)["found"]
    no_audit = {k: v for k, v in base.items() if k != "audit_ok"}
    assert not candidate_row(no_audit, "M01", 0, "x", None, 0.0)["found"]
    assert found(True, {"audit_ok": True}) and not found(True, None) and not found(False, {"audit_ok": True})


def test_portfolio_settings_name_the_bad_key_or_candidate(config):
    st = PortfolioSettings.from_config(config["portfolio"])
    assert st.candidates and st.corridor_km > 0
    with pytest.raises(ValueError, match="unknown"):
        PortfolioSettings.from_config({**config["portfolio"], "candidates": ["line", "annealing"]})
    with pytest.raises(ValueError, match="unknown key"):
        PortfolioSettings.from_config({**config["portfolio"], "extra": 1})


def test_a_candidate_must_beat_the_primary_by_more_than_solver_noise():
    from hoplib.multistart.rows import TIE_KG

    rows = [_row("M03", 0, "primary", 1.0, (0, 0, 0)), _row("M03", 0, "line", 1.0 - 0.5 * TIE_KG, (0, 0, 0)),
            _row("M04", 0, "primary", 1.0, (0, 0, 0)), _row("M04", 0, "line", 1.0 - 2.0 * TIE_KG, (0, 0, 0))]
    corr, lab = corridors(pd.DataFrame(rows), 1.5)
    best = best_of_portfolio(lab, corr).set_index("mission")
    assert best.loc["M03", "candidate"] == "primary" and best.loc["M04", "candidate"] == "line"


def test_reverse_mission_is_the_same_sites_the_other_way(config):
    from hoplib.multistart.starts import reverse_mission

    missions = config["missions"]
    assert missions["M01"] == ["P1", "P2"] and reverse_mission(missions, "M01") == "M20"
    assert reverse_mission(missions, "M20") == "M01" and reverse_mission(missions, "M04") == "M14"
    # every one of the paper's 20 missions has its reverse (10 pairs of sites both ways)
    assert all(reverse_mission(missions, m) is not None for m in missions)
    assert reverse_mission({"M01": ["P1", "P2"], "M03": ["P1", "P4"]}, "M01") is None


def test_reverse_start_flies_the_path_backwards_between_this_missions_sites():
    from types import SimpleNamespace

    from hoplib.multistart.starts import reverse_start

    a, b = np.array([1.0, 0, 0]), np.array([0, 3.0, 0])
    path = np.array([b, [1.0, 2.0, 5.0], [0.5, 0.5, 2.0], a])  # the reverse mission: b -> a
    st = reverse_start(SimpleNamespace(r=path), a, b, 2.0)
    assert st.init == "reverse" and st.tf_s == pytest.approx(7200.0) and st.p1_km is None
    r, v = st.reference(4)
    assert v is None and np.array_equal(r, path[::-1])
    # resampled uniformly in the node index: 7 nodes put the old nodes at 0, 2, 4, 6
    r7, _ = st.reference(7)
    assert np.allclose(r7[::2], path[::-1]) and np.allclose(r7[1], 0.5 * (path[3] + path[2]))
    # equal paths share one solve, another path does not
    assert st.start_key() == reverse_start(SimpleNamespace(r=path.copy()), a, b, 2.0).start_key()
    other = path.copy()
    other[1, 2] += 1e-9
    assert st.start_key() != reverse_start(SimpleNamespace(r=other), a, b, 2.0).start_key()
    with pytest.raises(ValueError, match="origin"):  # the forward hop itself is not a reverse hop
        reverse_start(SimpleNamespace(r=path[::-1]), a, b, 2.0)


def test_sobol_points_are_the_designs_best_and_distinct_minima():
    from scipy.stats import qmc

    from hoplib.multistart.starts import sobol_points

    c = np.array([3.0, -2.0, 7.0])
    calls = []

    def cost(p):
        calls.append(p)
        return float(np.sum((np.asarray(p) - c) ** 2))

    got = sobol_points(cost, 15.0, 4, 64, 3, 3.0)
    assert len(calls) == 64 and got.shape == (3, 3)
    design = qmc.scale(qmc.Sobol(3, scramble=True, seed=4).random(64), [-15.0] * 3, [15.0] * 3)
    d = np.linalg.norm(design - c, axis=1)
    assert np.array_equal(got[0], design[np.argmin(d)])  # the best design point first
    assert np.all(np.abs(got) <= 15.0)
    assert min(np.linalg.norm(got[i] - got[j]) for i in range(3) for j in range(i)) >= 3.0
    # the next ones: the cheapest design points at least 3 km from those already taken
    far = [p for p in design[np.argsort(d)] if np.linalg.norm(p - got[0]) >= 3.0]
    assert np.array_equal(got[1], far[0])
    assert np.array_equal(sobol_points(cost, 15.0, 4, 64, 3, 3.0), got)  # the same seed, the same points
    assert not np.array_equal(sobol_points(cost, 15.0, 5, 64, 3, 3.0)[0], got[0])  # another seed, another
    assert sobol_points(cost, 15.0, 4, 64, 0, 3.0).shape == (0, 3)


def test_portfolio_settings_check_the_sobol_design(config):
    with pytest.raises(ValueError, match="power of 2"):
        PortfolioSettings.from_config({**config["portfolio"], "sobol_points": 100})
    with pytest.raises(ValueError, match="sobol_minima"):
        PortfolioSettings.from_config({**config["portfolio"], "sobol_points": 8, "sobol_minima": 9})
