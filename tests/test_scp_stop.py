"""Named statuses of SCP solves that ran out of iterations (hoplib.scp.stop), on synthetic iteration logs."""

from __future__ import annotations

import math

import pytest

from hoplib.scp.stop import SOLVE_STATUSES, STOP_STATUSES, STOP_WINDOW, describe, stop_status

TOL = (0.01, 1e-3, 1e-3)


def _step(move_km: float, nu: float = 1e-5, s: float = 0.0, accepted: bool | None = None) -> dict:
    rec = {"solver_status": "optimal", "dr_max_km": move_km, "max_nu": nu, "max_s": s, "polish": False}
    if accepted is not None:
        rec["accepted"] = accepted
    return rec


def _failed(status: str = "infeasible") -> dict:
    return {"solver_status": status, "dr_max_km": math.nan, "max_nu": math.nan, "max_s": math.nan,
            "polish": False}


def test_every_failed_subproblem_infeasible_is_named_with_its_certificate():
    status, why = stop_status([_step(1.0)] + [_failed()] * STOP_WINDOW, TOL)
    assert status == "infeasible" and "infeasible" in why and "certificate" in why


def test_failed_and_solved_subproblems_alternating_is_cycling():
    """Reference: the capped subproblem turns infeasible, the cap is released a step, and again (the
    issue's small body: every other subproblem infeasible, the others moving the nodes by 304 m)."""
    log = [_step(0.5)] + [_failed(), _step(0.304)] * 4
    status, why = stop_status(log, TOL)
    assert status == "cycling" and "alternating" in why
    # the bilobed body's A_end -> B_end under the contraction rule: cap -> infeasible, released x2 ...
    log = [_step(0.111), _step(0.053), _failed(), _failed(), _failed(), _step(0.130)]
    assert stop_status(log, TOL)[0] == "cycling"
    assert stop_status([_step(0.2)] + [_failed("numerical_error")] * STOP_WINDOW, TOL)[0] == "stalled"


@pytest.mark.parametrize("period", [2, 3])
def test_node_moves_repeating_with_a_period_is_cycling(period):
    """Reference: the period-3 cycle of 12-62 m at N = 100 on M13."""
    cyc = [0.012, 0.062, 0.030][:period]
    status, why = stop_status([_step(m) for m in (cyc * 4)], TOL)
    assert status == "cycling" and f"period {period}" in why


def test_a_constant_or_growing_move_is_stalled_and_a_shrinking_one_is_contracting():
    assert stop_status([_step(0.304)] * 8, TOL)[0] == "stalled"
    assert stop_status([_step(m) for m in (0.05, 0.06, 0.08, 0.05, 0.09, 0.07)], TOL)[0] == "stalled"
    status, why = stop_status([_step(0.4 * 0.7 ** k) for k in range(8)], TOL)
    assert status == "contracting" and why.startswith("largest node move still shrinking")


def test_every_step_rejected_is_stalled():
    log = [_step(0.2, accepted=True)] + [_step(0.1 / 2 ** k, accepted=False) for k in range(STOP_WINDOW)]
    status, why = stop_status(log, TOL)
    assert status == "stalled" and "rejected" in why


def test_converged_nodes_with_virtual_control_above_tolerance_is_residual():
    status, why = stop_status([_step(0.004, nu=5e-3)] * 8, TOL)
    assert status == "residual" and "virtual control" in why


def test_polish_passes_are_not_judged_and_the_names_are_listed():
    log = [_step(0.4 * 0.7 ** k) for k in range(8)] + [{**_failed(), "polish": True}]
    assert stop_status(log, TOL)[0] == "contracting"
    assert set(STOP_STATUSES) <= set(SOLVE_STATUSES) and "max_iterations" not in SOLVE_STATUSES
    assert all(describe(s) != s for s in SOLVE_STATUSES)
