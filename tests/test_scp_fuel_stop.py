"""The contraction rule's fuel-stationarity test and descent exception (hoplib.scp.trust.fuel_stationary,
makes_progress): constructed records, the settings that switch them, and hops on the bilobed body
(tests/data/make_bilobed.py; not Eros), none of which needs the PDS files."""

from __future__ import annotations

import dataclasses
import math

import pytest
from test_scp_merit import PAIRS, _hop, p_fuel_bound

from hoplib.config import SCPSettings
from hoplib.scp import solve_hop
from hoplib.scp.settings import Formulation
from hoplib.scp.trust import fuel_stationary, makes_progress

TOL_FUEL_KG = 1.0e-4
PROGRESS_KG = 1.0e-3


@pytest.fixture(scope="module")
def formulation(config):
    """The safe formulation, contraction rule, with both settings on."""
    st = SCPSettings.from_config({**config["scp"], "tol_fuel_kg": TOL_FUEL_KG,
                                  "contraction_progress_kg": PROGRESS_KG})
    return Formulation.from_settings(st)


def _rec(**kw) -> dict:
    """An iterate's record: 1.6 kg, 12 glide nodes, a 20 m largest move in a 15 km radius, feasible."""
    rec = {"fuel_kg": 1.6, "n_glide": 12, "dr_max_km": 0.02, "trust_km": 15.0, "max_nu": 1e-12,
           "max_s": 0.0, "solver_status": "optimal", "polish": False}
    rec.update(kw)
    return rec


def test_fuel_stationary_needs_every_condition(formulation):
    """Reference: stationary when the fuel moved by at most tol_fuel_kg with the same glide set, a move
    within tol_fuel_move_km, virtual control and slack within tolerance and
    an optimal solve; each condition broken alone fails the test."""
    f = formulation
    prev = _rec()
    assert fuel_stationary(_rec(fuel_kg=1.6 + 0.9 * TOL_FUEL_KG), prev, f)
    assert fuel_stationary(_rec(fuel_kg=1.6 - 0.9 * TOL_FUEL_KG), prev, f)
    broken = {"fuel_kg": 1.6 + 1.1 * TOL_FUEL_KG, "n_glide": 13,
              "dr_max_km": 1.1 * f.tol_fuel_move_km, "max_nu": 2.0 * f.tol[1], "max_s": 2.0 * f.tol[2],
              "solver_status": "optimal_inaccurate", "polish": True}
    for key, value in broken.items():
        assert not fuel_stationary(_rec(**{key: value}), prev, f), key
    assert not fuel_stationary(_rec(), None, f)  # the first iterate has nothing to compare with
    assert not fuel_stationary(_rec(), _rec(fuel_kg=math.nan), f)


def test_fuel_stationary_and_progress_are_off_by_default_and_in_the_paper_formulation(config, formulation):
    """Reference: the shipped config keeps both off (null), and the paper formulation ignores them."""
    assert config["scp"]["tol_fuel_kg"] is None and config["scp"]["contraction_progress_kg"] is None
    off = Formulation.from_settings(SCPSettings.from_config(config["scp"]))
    assert not fuel_stationary(_rec(), _rec(), off)
    assert not makes_progress(_rec(fuel_kg=1.0), 1.6, off)
    paper = Formulation.from_settings(SCPSettings.from_config(
        {**config["scp"], "formulation": "paper", "tol_fuel_kg": 1.0, "contraction_progress_kg": 1e-3}))
    assert paper.tol_fuel_kg == 0.0 and paper.contraction_progress_kg == 0.0
    assert dataclasses.replace(paper, tol_fuel_kg=formulation.tol_fuel_kg).tol_fuel_kg == TOL_FUEL_KG


def test_makes_progress_is_a_new_lowest_fuel_by_more_than_the_threshold(formulation):
    """Reference: an iterate below the lowest earlier fuel by more than contraction_progress_kg, within
    the virtual-control and slack tolerances, descends; a smaller drop, a rise, an infeasible or polish
    iterate, or no earlier fuel does not."""
    f = formulation
    assert makes_progress(_rec(fuel_kg=1.6 - 1.5 * PROGRESS_KG), 1.6, f)
    assert not makes_progress(_rec(fuel_kg=1.6 - 0.5 * PROGRESS_KG), 1.6, f)
    assert not makes_progress(_rec(fuel_kg=1.7), 1.6, f)
    assert not makes_progress(_rec(fuel_kg=1.5, max_nu=2.0 * f.tol[1]), 1.6, f)
    assert not makes_progress(_rec(fuel_kg=1.5, polish=True), 1.6, f)
    assert not makes_progress(_rec(fuel_kg=1.5), math.inf, f)


# ------------------------------------------------------------- the cap's release, on the bilobed body
@pytest.fixture(scope="module")
def release_settings(config):
    """The bilobed body's contraction-rule settings at glide radius 0.3 km (tests/test_scp_merit.py's
    sizes), by-position glide sets, the cap released whole by an infeasible capped subproblem."""
    return SCPSettings.from_config({**config["scp"], "n_intervals": 60, "glide_radius_km": 0.3,
                                    "trust_init_km": 1.0, "trust_max_km": 2.0, "contraction_release": "full"})


@pytest.fixture(scope="module")
def released(bilobed_body, config, release_settings):
    return {pair: solve_hop(*_hop(bilobed_body, config, *pair), bilobed_body["models"], release_settings)
            for pair in PAIRS}


@pytest.mark.parametrize("pair", [p for p in PAIRS if p != ("A_end", "B_end")], ids="-".join)
def test_released_cap_lets_three_bilobed_hops_converge_at_glide_radius_0_3_km(released, release_settings,
                                                                               pair):
    """Reference: with the cap released one step per infeasible subproblem, A_end -> B_end and
    A_top -> A_end run out of iterations alternating infeasible capped subproblems with solved ones
    (tests/test_scp_merit_glide.py); released whole, the next subproblem has the defect-driven radius and
    A_top -> A_end converges too: three of the four pairs, safe and flyable under the audit gate."""
    f = Formulation.from_settings(release_settings)
    sol = released[pair]
    assert sol.status == "converged" and sol.converged, (pair, sol.status)
    last = [r for r in sol.log if not r["polish"]][-1]
    assert last["audit_ok"] and last["dr_max_km"] < f.tol[0]
    floor = f.d_safe_km - f.audit_margin_km
    assert sol.audit["audit_min_flown_cruise_km"] >= floor and sol.replay_miss_km <= f.replay_tol_km
    assert 0.0 < sol.fuel_kg < p_fuel_bound(sol)


def test_released_cap_follows_an_infeasible_subproblem_with_an_uncapped_one(released):
    """Reference: every infeasible subproblem under an engaged cap is followed by one at the
    defect-driven radius (no cap: at least trust_min_km 0.5 km here, far above the cap's metres)."""
    seen = 0
    for sol in released.values():
        log = [r for r in sol.log if not r["polish"]]
        for a, b in zip(log[:-1], log[1:], strict=True):
            if a["solver_status"].startswith("infeasible") and a["trust_km"] < 0.5:
                seen += 1
                assert b["trust_km"] >= 0.5, (a["iteration"], b["trust_km"])
    assert seen > 0
