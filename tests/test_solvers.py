"""The conic solvers of the SCP subproblem (hoplib.scp.subproblem): QOCO against Clarabel on the same
subproblem, an infeasible subproblem, the ``scp.conic_solver`` switch and its dispatch in the loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hoplib.config import BodyParams, ConfigError, SCPSettings, Spacecraft, load_config
from hoplib.models.body import mission_catalog
from hoplib.scp import (
    Formulation,
    HopModels,
    HopProblem,
    Reference,
    SubproblemData,
    build_data,
    families,
    solve_clarabel,
    solve_conic,
    solve_qoco,
)
from hoplib.scp.loop import HopSolver
from hoplib.scp.subproblem import QOCO_DEFAULTS, STATUS_OK, assembled_violations


def _has_qoco() -> bool:
    try:
        import qoco  # noqa: F401
    except ImportError:
        return False
    return True


needs_qoco = pytest.mark.skipif(not _has_qoco(), reason="the qoco package is not importable (qoco==0.1.6)")
QOCO_SOLVED = ("optimal", "optimal_inaccurate")  # QOCO statuses whose point the accuracy assertions judge


def _qoco_rel(status: str) -> float:
    """Relative objective agreement to ask of a QOCO point of this status: 1e-6 at "optimal", QOCO's
    own reduced tolerance at "optimal_inaccurate"."""
    return 1e-6 if status == "optimal" else QOCO_DEFAULTS["reltol_inacc"]


@pytest.fixture(scope="module")
def setup(core_shape, config):
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    bp = BodyParams.from_config(config["body"])
    cat = mission_catalog(core_shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    return {"sc": Spacecraft.from_config(config["spacecraft"]), "bp": bp, "cat": cat, "shape": core_shape,
            "st": SCPSettings.from_config(config["scp"]),
            "models": HopModels(PolyhedralGravity(core_shape, bp.density_kg_m3), core_shape)}


def _solver(setup, name: str, n: int, conic_solver: str = "clarabel", observer=None) -> HopSolver:
    """HopSolver of M08 at 1.5 h (N = n) for formulation ``name``."""
    m = setup["cat"]["M08"]
    st = dataclasses.replace(setup["st"], formulation=name, conic_solver=conic_solver)
    sites = (m.origin.position, m.origin.normal, m.target.position, m.target.normal)
    prob = HopProblem.build(sites, 1.5 * 3600.0, n, setup["sc"], setup["bp"].omega_rad_s, m.id, 0)
    f = Formulation.from_settings(st)
    return HopSolver(prob, setup["models"], f, observer=observer)


def _line(setup, n: int) -> Reference:
    m = setup["cat"]["M08"]
    return Reference(np.linspace(m.origin.position, m.target.position, n + 1))


def _data(setup, name: str, n: int = 16, trust_km: float = 20.0):
    """(formulation, subproblem data) of M08 at 1.5 h on a straight-line reference, trust radius km."""
    solver = _solver(setup, name, n)
    state = solver.initial_state(_line(setup, n))
    return solver.f, build_data(solver.problem, solver.f, state.ref, setup["shape"], trust_km)


@needs_qoco
@pytest.mark.parametrize("name", ["paper", "safe"])
def test_qoco_matches_clarabel(setup, name):
    """Reference: Clarabel on the same assembled subproblem (N = 16): QOCO's optimum agrees in the
    objective to 1e-6 relative, in the final log-mass and in every node position to 1 m, and its
    point satisfies the Clarabel rows of every family (cone violation < 1e-6).  QOCO's status may be
    "optimal_inaccurate" (on the safe subproblem it ends at its full tolerance's edge: a rounding-level
    change of the gravity samples flips it); then the objective is judged at its reduced tolerance
    (QOCO_DEFAULTS reltol_inacc, 5e-5) and everything else as above."""
    f, d = _data(setup, name)
    fams = families(f.cos_alpha, f.pointing_cos)
    s1, t1, x1 = solve_clarabel(fams, d, f.weights)
    s2, t2, x2 = solve_qoco(fams, d, f.weights)
    assert s1 == "optimal" and s2 in QOCO_SOLVED
    assert t1 > 0 and t2 > 0
    assert set(x2) == set(x1)
    assert x2["objective"] == pytest.approx(x1["objective"], rel=_qoco_rel(s2))
    assert abs(x2["z"][-1] - x1["z"][-1]) < 1e-7
    assert np.abs(x2["r"] - x1["r"]).max() < 1e-3
    assert max(assembled_violations(fams, d, x2["x"]).values()) < 1e-6


def test_infeasible_subproblem_not_ok(setup):
    """A trust radius of 1 m about the straight line between the sites leaves the nodes next to the
    sites outside their glide-slope cones (the line leaves a site far from its normal): Clarabel
    certifies infeasibility; without the glide-slope family the same data are feasible."""
    f, d = _data(setup, "paper", trust_km=1e-3)
    fams = families(f.cos_alpha, f.pointing_cos)
    status, _, _ = solve_clarabel(fams, d, f.weights)
    assert status == "infeasible"
    assert solve_clarabel([fam for fam in fams if fam.name != "glide_slope"], d, f.weights)[0] == "optimal"


@needs_qoco
def test_infeasible_subproblem_qoco(setup):
    """QOCO 0.1 has no infeasibility certificate: on the same infeasible subproblem it stops without
    an optimum, with a status outside STATUS_OK (so the SCP loop shrinks the trust radius)."""
    f, d = _data(setup, "paper", trust_km=1e-3)
    status, _, _ = solve_qoco(families(f.cos_alpha, f.pointing_cos), d, f.weights)
    assert status not in STATUS_OK
    assert status in ("max_iterations", "numerical_error")


def test_bad_conic_solver_is_a_clear_error(setup):
    """An unknown solver name fails in the config schema, in Formulation and in the dispatch."""
    with pytest.raises(ConfigError, match="scp/conic_solver"):
        load_config(overrides={"scp": {"conic_solver": "gurobi"}})
    with pytest.raises(ValueError,
                       match=r"conic_solver must be one of \('clarabel', 'qoco', 'hopipm'\), got 'gurobi'"):
        Formulation.from_settings(dataclasses.replace(setup["st"], conic_solver="gurobi"))
    f, d = _data(setup, "paper")
    with pytest.raises(ValueError, match="conic solver must be one of"):
        solve_conic("gurobi", families(f.cos_alpha, f.pointing_cos), d, f.weights)


@needs_qoco
def test_qoco_unknown_setting_is_an_error(setup):
    """A Clarabel setting name given to QOCO fails loudly (QOCO itself would ignore it)."""
    f, d = _data(setup, "paper")
    fams = families(f.cos_alpha, f.pointing_cos)
    with pytest.raises(AttributeError, match="max_iter"):
        solve_qoco(fams, d, f.weights, {"max_iter": 2})
    assert solve_qoco(fams, d, f.weights, {"max_iters": 2})[0] == "max_iterations"


@needs_qoco
def test_step_dispatches_to_the_configured_solver(setup):
    """One SCP iteration with scp.conic_solver qoco and with clarabel from the same reference: the
    observer sees the subproblem data once per step; each iterate is the named solver's own optimum
    of those data (bit for bit), and the two agree (objective, fuel, node move)."""
    recs, seen = {}, {}
    for name in ("clarabel", "qoco"):
        seen[name] = []
        solver = _solver(setup, "safe", 16, name, observer=seen[name].append)
        state = solver.initial_state(_line(setup, 16))
        recs[name], _ = solver.step(state)
        assert len(seen[name]) == 1 and isinstance(seen[name][0], SubproblemData)
        own = solve_conic(name, solver.families, seen[name][0], solver.f.weights)[2]
        assert recs[name]["objective"] == own["objective"]
    assert np.array_equal(seen["clarabel"][0].clear_n, seen["qoco"][0].clear_n)
    a, b = recs["clarabel"], recs["qoco"]
    assert a["objective"] != b["objective"]  # two solvers, not one twice
    assert a["solver_status"] == "optimal" and b["solver_status"] in QOCO_SOLVED
    assert b["objective"] == pytest.approx(a["objective"], rel=_qoco_rel(b["solver_status"]))
    assert b["fuel_kg"] == pytest.approx(a["fuel_kg"], rel=1e-6)
    assert b["dr_max_km"] == pytest.approx(a["dr_max_km"], abs=1e-3)


def test_bench_switch_rule():
    """hoplib bench solvers' verdict on made-up records: a set-up replaces Clarabel only when it is
    optimal wherever Clarabel is, within 1e-6 relative in the objective, and at least 10% faster."""
    from hoplib.bench.solvers import summarize

    def rec(status, obj, wall):
        return {"status": status, "own_s": wall, "wall_s": wall, "objective": obj, "violation": 0.0}

    def three(s1, o1, s2, s3, wall):  # subproblems 2 and 3: objectives 2 and 5
        return [rec(s1, o1, wall), rec(s2, 2.0, wall), rec(s3, 5.0, wall)]

    res = {"clarabel": three("optimal", 1.0, "optimal", "infeasible", 1.0),
           "fast": three("optimal", 1.0 + 5e-7, "optimal", "max_iterations", 0.5),
           "inexact": three("optimal", 1.0 + 5e-6, "optimal", "infeasible", 0.5),
           "fails": three("optimal", 1.0, "numerical_error", "infeasible", 0.5),
           "slow": three("optimal", 1.0, "optimal", "infeasible", 0.95)}
    rows = {r["setup"]: r for r in summarize(res)}
    assert {k: r["switch"] for k, r in rows.items()} == {
        "clarabel": False, "fast": True, "inexact": False, "fails": False, "slow": False}
    assert rows["fast"]["optimal_where_base"] == "2/2" and rows["fails"]["optimal_where_base"] == "1/2"
    assert rows["fast"]["same_status"] == 2 and rows["fast"]["wall_ratio"] == pytest.approx(0.5)
    assert rows["inexact"]["max_rel_obj"] == pytest.approx(5e-6)
