"""The SCP iteration table (hoplib.report.iterations) on synthetic solves."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from hoplib.report.iterations import (
    iteration_histogram,
    iteration_rows,
    iteration_summary,
    rejected_share,
    render_iterations,
    status_counts,
)

PAPER = {"iterations_median": 4.0, "iterations_mean": 5.2, "iterations_max": 19, "at_cap_pct": 1.8,
         "sweep_solves": 1800}


def _log(spec):
    """Records: (seconds, accepted, solver status, polish)."""
    return [{"total_s": t, "accepted": a, "solver_status": s, "polish": p} for t, a, s, p in spec]


def test_rejected_share_counts_rejected_and_failed_steps_not_polish():
    log = _log([(1.0, True, "optimal", False), (2.0, False, "optimal", False),
                (0.5, None, "infeasible", False), (4.0, True, "optimal", False),
                (3.0, None, "infeasible", True)])
    assert rejected_share(log) == (2.5, 10.5, 0.0, 0.0)
    assert rejected_share([{"total_s": 1.0, "solver_status": "optimal"}]) == (0.0, 1.0, 0.0, 0.0)
    # conic seconds and the subproblems handed to the Clarabel fallback, polish passes included
    log = [dict(r, solve_s=0.25, solver_fallback=i in (1, 4)) for i, r in enumerate(log)]
    assert rejected_share(log) == (2.5, 10.5, 1.25, 2.0)


def test_summary_histogram_and_statuses():
    """Reference: counted by hand; the cap (25) is its own bin and the at-cap share."""
    table = pd.DataFrame({"iterations": [2, 4, 4, 12, 25], "formulation": "safe",
                          "status": ["converged"] * 4 + ["stalled"]})
    logs = [_log([(1.0, True, "optimal", False)])] * 4 + [_log([(1.0, True, "optimal", False),
                                                                 (3.0, False, "optimal", False)])]
    pert = pd.DataFrame({"iterations": [2, 3], "status": "converged"})
    rows = pd.concat([iteration_rows("t_f sweeps", table, logs),
                      iteration_rows("perturbation", pert, formulation="safe")], ignore_index=True)
    s = iteration_summary(rows, 25, PAPER).set_index("study")
    assert s.loc["paper (Sec. IV-A)", "mean"] == 5.2 and s.loc["paper (Sec. IV-A)", "at_cap_pct"] == 1.8
    sw = s.loc["t_f sweeps"]
    assert (sw["solves"], sw["median"], sw["max"]) == (5, 4, 25)
    assert sw["mean"] == pytest.approx(47 / 5) and sw["at_cap_pct"] == pytest.approx(20.0)
    assert sw["converged_pct"] == pytest.approx(80.0) and sw["rejected_time_pct"] == pytest.approx(300 / 8)
    assert math.isnan(s.loc["perturbation", "rejected_time_pct"])
    assert sw["solver_fallbacks"] == 0 and math.isnan(s.loc["perturbation", "solver_fallbacks"])
    h = iteration_histogram(rows, 25).set_index("study")
    assert list(h.columns[-4:]) == ["11-15", "16-20", "21-24", "cap 25"]
    assert (h.loc["t_f sweeps", "2"], h.loc["t_f sweeps", "4"], h.loc["t_f sweeps", "11-15"],
            h.loc["t_f sweeps", "cap 25"]) == (1, 2, 1, 1)
    assert h.drop(columns="formulation").sum(axis=1).tolist() == [5, 2]
    st = status_counts(rows).set_index("study")
    assert list(st.columns[1:]) == ["converged", "stalled"] and st.loc["t_f sweeps", "stalled"] == 1
    md = render_iterations(rows, 25, PAPER)
    assert "## Histogram" in md and "| paper (Sec. IV-A) | paper | 1800 | 4 | 5.2 | 19 | 1.8 |" in md
    with pytest.raises(ValueError, match="logs"):
        iteration_rows("x", table, logs[:2])
