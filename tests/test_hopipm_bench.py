"""hoplib bench solvers with the hop interior-point method, on subproblems of the stand-in body: the
per-set-up summary (IPM iterations, median time ratio, the issue-25 rule) and the conditioning table."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hoplib.bench.solvers import Captured, conditioning, run, summarize
from hoplib.config import BodyParams, SCPSettings, Spacecraft
from hoplib.models.body import mission_catalog
from hoplib.scp import Formulation, HopModels, HopProblem, Reference, families, solve_hop

N = 16


@pytest.fixture(scope="module")
def caps(core_shape, config):
    """Captured subproblems of one Clarabel solve of M08 at 1.5 h (N = 16, paper formulation)."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    bp = BodyParams.from_config(config["body"])
    cat = mission_catalog(core_shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    m = cat["M08"]
    st = dataclasses.replace(SCPSettings.from_config(config["scp"]), formulation="paper", n_intervals=N)
    f = Formulation.from_settings(st)
    sites = (m.origin.position, m.origin.normal, m.target.position, m.target.normal)
    sc = Spacecraft.from_config(config["spacecraft"])
    prob = HopProblem.build(sites, 1.5 * 3600.0, N, sc, bp.omega_rad_s, m.id, 0)
    seen: list = []
    solve_hop(prob, Reference(np.linspace(m.origin.position, m.target.position, N + 1)),
              HopModels(PolyhedralGravity(core_shape, bp.density_kg_m3), core_shape), f, audit=False,
              observer=seen.append)
    fams = families(f.cos_alpha, f.pointing_cos)
    return [Captured("M08", "paper", i + 1, fams, f.weights, d) for i, d in enumerate(seen[:3])]


def test_summary_reports_ipm_iterations_and_agreement(caps):
    """hopipm beside Clarabel: the same statuses, IPM iterations counted (Clarabel's NaN), the median
    own-time ratio of Clarabel to itself 1, the objective within 1e-4 relative of Clarabel at 1e-11
    (Clarabel's defaults are as far from it on the N = 300 subproblems) and cone violations below 1e-6."""
    res = run(caps, ["clarabel", "hopipm", "clarabel 1e-11"])
    rows = {r["setup"]: r for r in summarize(res)}
    assert rows["hopipm"]["same_status"] == len(caps)
    assert rows["hopipm"]["ipm_iterations"] > 0 and np.isnan(rows["clarabel"]["ipm_iterations"])
    assert rows["clarabel"]["own_median_ratio"] == pytest.approx(1.0)
    assert rows["hopipm"]["max_rel_obj_tight"] <= 1e-4
    assert rows["hopipm"]["max_violation"] <= 1e-6


def test_conditioning_table(caps):
    """The conditioning table has one row per variant with every subproblem's status, and the
    scaled-column solve, mapped back to the original units, lands on Clarabel's objective to 1e-2
    relative (not to Clarabel's 1e-8: its tolerances then mean other quantities, measured 3e-4 here;
    a point not mapped back would be off by the weights, 1e4)."""
    text = conditioning(caps)
    lines = [ln for ln in text.splitlines() if ln.startswith("| ") and not ln.startswith("| variant")]
    assert len(lines) == 4
    scaled = next(ln for ln in lines if ln.startswith("| penalty columns scaled |"))
    assert float(scaled.rstrip(" |").split("|")[-1]) <= 1e-2
    assert "Largest multiplier" in text
