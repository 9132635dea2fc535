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


@pytest.fixture(scope="module")
def nominal_m01(shape, config):
    """M01 (P1 -> P2) at 1.5 h from the straight line, N = 60, exact polyhedral gravity, safe formulation on
    the mesh under test: (trajectory, set-up, job) as :func:`perturb_solution` takes them."""
    from types import SimpleNamespace

    from hoplib.config import BodyParams, SCPSettings, Spacecraft
    from hoplib.io import Trajectory
    from hoplib.models.body import mission_catalog
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.scp import HopModels, HopProblem, Reference, solve_hop

    sc = Spacecraft.from_config(config["spacecraft"])
    st = SCPSettings.from_config(config["scp"])
    bp = BodyParams.from_config(config["body"])
    m = mission_catalog(shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)["M01"]
    models = HopModels(PolyhedralGravity(shape, bp.density_kg_m3), shape)
    n = 60
    prob = HopProblem.build((m.origin.position, m.origin.normal, m.target.position, m.target.normal),
                            5400.0, n, sc, bp.omega_rad_s, "M01", 0)
    line = m.origin.position + np.linspace(0.0, 1.0, n + 1)[:, None] * (m.target.position - m.origin.position)
    sol = solve_hop(prob, Reference(line, init="line"), models, st)
    assert sol.converged
    traj = Trajectory(sol.t, sol.r, sol.v, sol.m, sol.T, sol.u, sol.sigma, np.zeros(n + 1),
                      np.ones(n + 1, bool), {"mission": "M01", "seed": 0, "fuel_kg": sol.fuel_kg})
    setup = SimpleNamespace(mission=m, formulation=st.formulation, models=models)
    job = SimpleNamespace(spacecraft=sc, omega_rad_s=bp.omega_rad_s, scp=st)
    return traj, setup, job


def test_shifted_first_reference_converges_in_fewer_iterations_to_the_same_fuel(nominal_m01):
    """A re-solve from the nominal hop shifted toward the displaced target (the ballistic variation of
    :func:`shifted_reference`) converges in at most the nominal-reference re-solve's iterations, at most 2,
    to the same fuel within 0.05 g, and the shifted reference ends exactly on the displaced target."""
    from hoplib.config import PerturbationSettings
    from hoplib.studies.perturbation import perturb_solution, shifted_reference

    traj, setup, job = nominal_m01
    base = {"n_targets": 3, "offset_km": 0.015, "trust_km": 1.0}
    old = perturb_solution(traj, setup, job, PerturbationSettings(**base, first_reference="nominal"))
    new = perturb_solution(traj, setup, job, PerturbationSettings(**base, first_reference="shifted"))
    for a, b in zip(old, new, strict=True):
        assert a["converged"] and b["converged"], (a["error"], b["error"])
        assert (a["first_reference"], b["first_reference"]) == ("nominal", "shifted")  # rows name it
        assert b["iterations"] <= min(a["iterations"], 2)
        assert abs(a["dfuel_g"] - b["dfuel_g"]) < 0.05
        assert b["first_move_m"] < a["first_move_m"]
    assert sum(b["iterations"] for b in new) < sum(a["iterations"] for a in old)
    # the shift itself: origin fixed, arrival moved by the full offset
    d = np.array([0.01, -0.005, 0.002])
    jac = np.asarray(setup.models.gravity.field(traj.r)[1])
    r, v = shifted_reference(traj.r, traj.v, traj.t, d, jac, job.omega_rad_s)
    np.testing.assert_allclose(r[0], traj.r[0], atol=1e-15)
    np.testing.assert_allclose(r[-1] - traj.r[-1], d, atol=1e-12)
    assert v.shape == traj.v.shape and np.linalg.norm(v[0] - traj.v[0]) > 0


def test_first_reference_is_checked():
    from hoplib.config import ConfigError, PerturbationSettings

    with pytest.raises(ConfigError, match="first_reference"):
        PerturbationSettings(n_targets=1, offset_km=0.015, trust_km=1.0, first_reference="line")
