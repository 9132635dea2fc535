"""Why an SCP solve that did not converge stopped: a named status from its iteration log instead of a bare
"max_iterations".

:func:`stop_status` reads the last :data:`STOP_WINDOW` main iterations (polish passes left out) of a solve
that ran out of iterations with an iterate (no audit failure to report):

* ``infeasible``: every subproblem of the window failed and the last one was infeasible (the conic
  solver's certificate is its status, named in the reason);
* ``cycling``: failed subproblems (two or more) and solved ones alternate (a trust cap released and
  re-imposed), or the largest node moves of the solved steps repeat with a period of 2 or 3;
* ``stalled``: the largest node move stays at one value or does not shrink (the last is not the
  smallest of the window), the ratio test rejected every step of the window, or every subproblem failed
  without an infeasibility certificate;
* ``residual``: the node moves pass the position test but the virtual control or the clearance slack
  stays above its tolerance (the linear model's defect does not close);
* ``contracting``: the node moves were still shrinking when the budget ran out (the last is the
  smallest of the window, below 0.9 x the first).

The statuses ``converged``, ``solver_failed``, ``unsafe`` and ``unflyable`` are the loop's own; together
with these they are :data:`SOLVE_STATUSES`.  Lengths km.
"""

from __future__ import annotations

import math
from typing import Any

from hoplib.scp.subproblem import STATUS_OK

__all__ = ["STOP_STATUSES", "SOLVE_STATUSES", "STOP_WINDOW", "stop_status", "describe"]

STOP_STATUSES = ("infeasible", "cycling", "stalled", "residual", "contracting")
SOLVE_STATUSES = ("converged", "solver_failed", "unsafe", "unflyable") + STOP_STATUSES
#: main iterations judged at the end of a solve that did not converge
STOP_WINDOW = 10
#: relative agreement of two node moves that count as the same move
_SAME = 0.05


def _solved(rec: dict) -> bool:
    return rec.get("solver_status") in STATUS_OK and math.isfinite(rec.get("dr_max_km", math.nan))


def _repeats(moves: list[float], period: int) -> bool:
    """The last 2 x ``period`` moves repeat with that period within :data:`_SAME`."""
    if len(moves) < 2 * period:
        return False
    tail = moves[-2 * period:]
    return all(abs(tail[i] - tail[i + period]) <= _SAME * max(tail[i], tail[i + period])
               for i in range(period))


def stop_status(log: list[dict], tol: tuple[float, float, float]) -> tuple[str, str]:
    """(status of :data:`STOP_STATUSES`, reason) of a solve that ran out of iterations, from its iteration
    ``log`` (the records of :meth:`hoplib.scp.loop.HopSolver.step`) and the tolerances ``tol`` (position
    km, virtual control, slack km)."""
    window = [r for r in log if not r.get("polish")][-STOP_WINDOW:]
    if not window:
        return "contracting", "no iterations"
    ok = [_solved(r) for r in window]
    n_fail = ok.count(False)
    last = str(window[-1].get("solver_status", ""))
    if n_fail == len(window) and last.startswith("infeasible"):
        return "infeasible", f"the last {n_fail} subproblems failed, the last one {last} (solver certificate)"
    switches = sum(a != b for a, b in zip(ok, ok[1:], strict=False))
    if n_fail >= 2 and switches >= 2:
        failed = next(str(r.get("solver_status")) for r, s in zip(window, ok, strict=True) if not s)
        return "cycling", (f"{n_fail} of the last {len(window)} subproblems failed ({failed}), "
                           "alternating with solved ones (a trust cap released and re-imposed)")
    steps = [r for r, s in zip(window, ok, strict=True) if s]
    taken = [r for r in steps if r.get("accepted", True)]
    if steps and not taken:
        return "stalled", f"the ratio test rejected the last {len(steps)} steps"
    moves = [float(r["dr_max_km"]) for r in taken]
    if not moves:
        return "stalled", f"the last {n_fail} subproblems failed ({last})"
    if max(moves[-2:]) < tol[0]:
        nu, s = max(r["max_nu"] for r in taken[-2:]), max(r["max_s"] for r in taken[-2:])
        return "residual", (f"node moves {1e3 * moves[-1]:.1f} m pass the position test; virtual control "
                            f"{nu:.2g} (tolerance {tol[1]:.2g}), slack {1e3 * s:.2g} m "
                            f"(tolerance {1e3 * tol[2]:.2g} m)")
    for period in (2, 3):
        if _repeats(moves, period) and not _repeats(moves, 1):
            return "cycling", (f"largest node moves repeat with period {period}: "
                               + ", ".join(f"{1e3 * m:.0f}" for m in moves[-2 * period:]) + " m")
    listed = ", ".join(f"{1e3 * m:.0f}" for m in moves) + " m"
    if len(moves) == 1 or (not _repeats(moves, 1) and moves[-1] <= min(moves[:-1])
                           and moves[-1] < 0.9 * moves[0]):
        return "contracting", "largest node move still shrinking: " + listed
    return "stalled", "largest node move does not shrink: " + listed


def describe(status: str) -> str:
    """One line on a status of :data:`SOLVE_STATUSES` (for tables)."""
    return _TEXT.get(status, status)


_TEXT: dict[str, Any] = {
    "converged": "passed the convergence tests (and, formulation safe, the audit)",
    "solver_failed": "no subproblem solved",
    "unsafe": "the last iterate passed the tests but not the clearance or glide-cone audit",
    "unflyable": "the last iterate passed the tests but its open-loop replay missed the target",
    "infeasible": "out of iterations: the last subproblems were infeasible (solver certificate)",
    "cycling": "out of iterations: solved and failed subproblems, or node moves, cycle",
    "stalled": "out of iterations: the largest node move does not shrink, or every step was rejected",
    "residual": "out of iterations: nodes converged, virtual control or slack above tolerance",
    "contracting": "out of iterations while the node moves were still shrinking",
}
