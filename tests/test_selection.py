"""The selection policy (hoplib.mission.selection) and the shared small pieces: the cruise mask, the one-way
layering of the studies."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from hoplib.mission.selection import select_utopia, utopia_distances
from hoplib.models.geometry import cruise_mask

M_WET, M_DRY = 250.0, 220.0  # kg, paper Table I: w_m = 250 / 30


def test_utopia_distances_by_hand():
    """Reference: paper eq. utopia evaluated by hand for three candidates (t_f 1, 2, 3 h; m_f 248, 249,
    249.5 kg): tbar = 0, 0.5, 1; mbar = 0, 2/3, 1; d = sqrt(tbar^2 + w_m (1 - mbar)^2)."""
    w = M_WET / (M_WET - M_DRY)
    d = utopia_distances([1.0, 2.0, 3.0], [248.0, 249.0, 249.5], M_WET, M_DRY)
    np.testing.assert_allclose(d, [math.sqrt(w), math.sqrt(0.25 + w / 9), 1.0], rtol=1e-14)


def test_selection_among_converged_points_only():
    """The cheapest-but-unconverged point is never chosen while another converged; the distances are over
    the converged candidates (the unconverged one NaN), and the same as utopia_distances of those."""
    tf, mf = [1.0, 2.0, 3.0, 4.0], [248.0, 249.9, 249.0, 249.5]
    ok = [True, False, True, True]
    s = select_utopia(tf, mf, ok, M_WET, M_DRY)
    assert not s.none_converged and s.index == 3
    assert np.isnan(s.distances[1])
    expect = utopia_distances([1.0, 3.0, 4.0], [248.0, 249.0, 249.5], M_WET, M_DRY)
    np.testing.assert_array_equal(s.distances[[0, 2, 3]], expect)


def test_when_nothing_converged_all_points_compete_and_it_is_said():
    s = select_utopia([1.0, 2.0], [249.0, 249.5], [False, False], M_WET, M_DRY)
    assert s.none_converged and s.candidates.all() and s.index == 1
    with pytest.raises(ValueError, match="one flag per point"):
        select_utopia([1.0, 2.0], [249.0, 249.5], [True], M_WET, M_DRY)


def test_cruise_mask_by_hand():
    """Reference: distances along the x axis between sites at x = 0 and x = 10 km, glide radius 0.8 km:
    only points more than 0.8 km from both are cruise (0.8 itself is not)."""
    x = np.array([0.0, 0.5, 0.8, 0.81, 5.0, 9.3, 9.5, 10.0])
    r = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    got = cruise_mask(r, [0.0, 0.0, 0.0], [10.0, 0.0, 0.0], 0.8)
    assert got.tolist() == [False, False, False, True, True, False, False, False]


def test_studies_do_not_import_the_campaign():
    """The declared one-way layering: nothing under hoplib/studies imports hoplib.campaign."""
    import hoplib.studies

    root = Path(hoplib.studies.__file__).parent
    for f in sorted(root.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            assert not any(n == "hoplib.campaign" or n.startswith("hoplib.campaign.") for n in names), f.name
