"""Target perturbation: displaced targets lie in the tangent plane, 15 m from the nominal target."""

from __future__ import annotations

import numpy as np
import pytest

from hoplib.models.body import snap_site
from hoplib.studies.perturbation import perturbation_angles, tangent_offsets


@pytest.fixture(scope="module")
def shape(core_shape):
    """The mesh under test: the paper's Eros model, or the committed stand-in without the PDS files."""
    return core_shape


def test_offsets_in_tangent_plane_with_norm(shape):
    """For every site of the paper: offsets orthogonal to the site normal, norm 15 m, directions
    spread over the circle; reproducible from (mission, seed)."""
    sites = {"P1": [-0.116, -3.076, 0.942], "P2": [-17.578, -1.471, -0.551], "P3": [15.032, -3.657, 0.466],
             "P4": [8.325, -2.547, 5.859], "P5": [-2.354, 8.431, -0.550]}
    for name, xyz in sites.items():
        site = snap_site(shape, name, np.array(xyz))
        th = perturbation_angles("M06", 8, 200)
        d = tangent_offsets(site.basis, th, 0.015)
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 0.015, rtol=1e-12)
        np.testing.assert_allclose(d @ site.normal, 0.0, atol=1e-15)
        ang = np.arctan2(d @ site.basis[1], d @ site.basis[0]) % (2 * np.pi)
        np.testing.assert_allclose(ang, th, atol=1e-9)
    assert th.min() >= 0 and th.max() < 2 * np.pi
    assert np.histogram(th, bins=4, range=(0, 2 * np.pi))[0].min() > 30
    np.testing.assert_array_equal(perturbation_angles("M06", 8, 10), perturbation_angles("M06", 8, 10))
    assert not np.array_equal(perturbation_angles("M06", 8, 10), perturbation_angles("M06", 9, 10))


def test_bad_input():
    with pytest.raises(ValueError, match="orthonormal"):
        tangent_offsets(np.array([[1.0, 0, 0], [1.0, 0, 0]]), np.zeros(3), 0.015)
    with pytest.raises(ValueError, match="offset_km"):
        tangent_offsets(np.array([[1.0, 0, 0], [0, 1.0, 0]]), np.zeros(3), -1.0)
    with pytest.raises(ValueError, match="n_targets"):
        perturbation_angles("M01", 0, 0)
