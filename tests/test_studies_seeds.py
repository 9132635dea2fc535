"""Seed sensitivity: mid-arc point and basin clustering on synthetic trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from hoplib.mission.basins import cluster_basins, mid_arc
from hoplib.studies.seeds import seed_study


def _arc(z_mid: float, n: int = 101, jitter: float = 0.0, rng=None) -> np.ndarray:
    """A parabola in x-z from (-5, 0, 0) to (5, 0, 0) peaking at z_mid, optionally jittered."""
    x = np.linspace(-5.0, 5.0, n)
    r = np.stack([x, np.zeros(n), z_mid * (1 - (x / 5.0) ** 2)], axis=1)
    if jitter:
        r[1:-1] += rng.normal(0.0, jitter, (n - 2, 3))
    return r


def test_mid_arc_is_half_length_point_independent_of_timing():
    """Half-length point of a symmetric arc is its apex, whatever the node spacing along it."""
    r = _arc(3.0, 2001)
    np.testing.assert_allclose(mid_arc(r), [0.0, 0.0, 3.0], atol=1e-5)
    x = 5.0 * np.sign(np.linspace(-1, 1, 2001)) * np.linspace(-1, 1, 2001) ** 2  # uneven spacing
    r2 = np.stack([x, np.zeros_like(x), 3.0 * (1 - (x / 5.0) ** 2)], axis=1)
    np.testing.assert_allclose(mid_arc(r2), [0.0, 0.0, 3.0], atol=1e-4)


def test_two_corridors_are_found():
    """Over-the-top (z ~ +7.6 km) vs equatorial (z ~ 0) corridors with 100 m noise: two basins, labels
    in order of first appearance; a single-linkage chain of close points stays one basin."""
    rng = np.random.default_rng(1)
    zs = [7.6, 0.0, 0.1, 7.5, 0.05, -0.1, 0.0, 0.02, 0.1, 0.0]
    mids = np.array([mid_arc(_arc(z, jitter=0.01, rng=rng)) for z in zs])
    lab = cluster_basins(mids, 1.5)
    assert list(lab) == [0, 1, 1, 0, 1, 1, 1, 1, 1, 1]
    chain = np.array([[0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    assert len(set(cluster_basins(chain, 1.2))) == 1
    assert len(set(cluster_basins(chain, 0.9))) == 4
    with pytest.raises(ValueError):
        cluster_basins(mids[:, :2], 1.5)


def test_seed_study_flags_deterministic_and_multistart():
    """Mission A identical on every seed (deterministic, one basin); mission B with a costly basin on
    seeds 0 and 3: two basins, multi-start picks the cheap one; totals per seed add up."""
    rows = []
    for s in range(5):
        rows.append({"mission": "M01", "seed": s, "tf_h": 4.0, "fuel_kg": 1.434 + 0.001 * s,
                     "converged": True, "r": _arc(1.0)})
        over = s in (0, 3)
        rows.append({"mission": "M02", "seed": s, "tf_h": 1.5 if over else 2.0,
                     "fuel_kg": 2.08 if over else 1.30 + 0.001 * s, "converged": True,
                     "r": _arc(7.6 if over else 0.0)})
    per, tot, summ = seed_study(rows)
    a = per.set_index("mission")
    assert bool(a.loc["M01", "deterministic"]) and a.loc["M01", "n_basins"] == 1
    assert not bool(a.loc["M02", "deterministic"]) and a.loc["M02", "n_basins"] == 2
    assert a.loc["M02", "basin_seeds"] == "0,3|1,2,4"
    assert a.loc["M02", "best_seed"] == 1
    assert summ["deterministic_missions"] == 1
    assert summ["multistart_total_kg"] == pytest.approx(1.434 + 1.301)
    assert tot.set_index("seed").loc[0, "total_fuel_kg"] == pytest.approx(1.434 + 2.08)
