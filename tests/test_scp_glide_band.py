"""The "band" glide membership (hoplib.scp.loop.band_masks): a hysteresis band beyond the glide radius
within which a node already in the glide set keeps its cone, so that a node on the radius's edge does
not flip in and out of the set from one iterate to the next."""

from __future__ import annotations

import types

import numpy as np

from hoplib.config import SCPSettings
from hoplib.scp.loop import band_masks
from hoplib.scp.settings import Formulation

RADIUS_KM, BAND_KM = 0.8, 0.05


def _setup():
    """A stand-in hop (origin at 0, target 10 km along x, normals +z) and four nodes above the origin at
    0 km, the radius + band/2, the radius + 2 band and at the target; the formulation's two lengths."""
    p = types.SimpleNamespace(r0=np.zeros(3), rf=np.array([10.0, 0.0, 0.0]))
    f = types.SimpleNamespace(glide_radius_km=RADIUS_KM, glide_band_km=BAND_KM)
    rbar = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, RADIUS_KM + 0.5 * BAND_KM],
                     [0.0, 0.0, RADIUS_KM + 2.0 * BAND_KM], [10.0, 0.0, 0.0]])
    return p, f, rbar


def test_band_keeps_a_held_node_within_the_band_and_admits_new_nodes_only_within_the_radius():
    """Reference: a node at radius + band/2 that was in the set stays, one beyond radius + band leaves,
    a node at radius + band/2 that was not in the set does not enter; the first set is by position."""
    p, f, rbar = _setup()
    first = band_masks(rbar, p, f, None)
    assert first[0].tolist() == [True, False, False, False] and first[1].tolist() == [False] * 3 + [True]
    prev = (np.array([True, True, True, False]), np.array([False, False, False, True]))
    g0, gf = band_masks(rbar, p, f, prev)
    assert g0.tolist() == [True, True, False, False]  # node 1 stays (in the band), node 2 leaves
    assert gf.tolist() == [False, False, False, True]
    fresh = (np.array([True, False, False, False]), prev[1])
    assert band_masks(rbar, p, f, fresh)[0].tolist() == [True, False, False, False]  # node 1 does not enter
    inside = rbar.copy()
    inside[1, 2] = RADIUS_KM - 0.01  # within the radius: enters whatever the previous set
    assert band_masks(inside, p, f, fresh)[0][1]


def test_band_at_zero_width_is_by_position():
    """Reference: with a zero band the set is the by-position one whatever the previous set."""
    p, f, rbar = _setup()
    f0 = types.SimpleNamespace(glide_radius_km=RADIUS_KM, glide_band_km=0.0)
    prev = (np.ones(4, bool), np.ones(4, bool))
    by_position = band_masks(rbar, p, f0, None)
    assert all(np.array_equal(a, b) for a, b in zip(band_masks(rbar, p, f0, prev), by_position, strict=True))


def test_band_membership_and_width_reach_the_formulation(config):
    """Reference: scp.glide_membership band and scp.glide_band_km are read from the config; the shipped
    default stays by position."""
    assert config["scp"]["glide_membership"] == "position"
    st = SCPSettings.from_config({**config["scp"], "glide_membership": "band", "glide_band_km": 0.02})
    f = Formulation.from_settings(st)
    assert f.glide_membership == "band" and f.glide_band_km == 0.02


def test_band_start_gates_the_hold_under_the_contraction_rule(config):
    """Reference: before iteration glide_band_start the set is by position (the previous one is not
    held), from it on the previous set's nodes within the band stay."""
    from hoplib.scp.loop import HopSolver

    p, f, rbar = _setup()
    f = types.SimpleNamespace(glide_membership="band", glide_radius_km=RADIUS_KM, glide_band_km=BAND_KM,
                              glide_band_start=3)
    solver = types.SimpleNamespace(f=f, problem=p)
    prev = (np.array([True, True, False, False]), np.array([False, False, False, True]))
    for iteration, held in ((2, False), (3, True)):
        state = types.SimpleNamespace(ref={"rbar": rbar}, glide_held=prev, iteration=iteration)
        assert bool(HopSolver._held(solver, state, 0.1)[0][1]) is held
