"""Time-of-flight sweep with warm starts and utopia-point selection (paper Sec. III-C).

t_f is swept over a grid in ascending order.  The first point starts from the warm start; every
next point starts from the previous converged solution, time-rescaled: the same node positions,
velocities scaled by tf_old / tf_new, the log-mass profile kept.  A point that does not converge
is skipped as a source: the next one starts from the last converged solution (or the warm start
when none has converged yet).  Selection: normalized utopia distance
d_k = sqrt(tbar_k^2 + w_m (1 - mbar_k)^2), w_m = m_wet / (m_wet - m_dry).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from hoplib.mission.selection import select_utopia
from hoplib.scp import HopModels, HopProblem, HopSolution, Reference, solve_hop

_log = logging.getLogger(__name__)

__all__ = ["SweepResult", "sweep", "chain_solves", "rescale_reference"]


@dataclass
class SweepResult:
    """tf_h (n,) hours; solutions (n,) HopSolution, grid order; selected: index into the grid of
    the utopia choice among converged points (None if none converged); distances (n,) utopia
    distances (NaN for points that did not converge)."""

    tf_h: np.ndarray
    solutions: list[HopSolution]
    selected: int | None
    distances: np.ndarray

    @property
    def best(self) -> HopSolution | None:
        return None if self.selected is None else self.solutions[self.selected]


def rescale_reference(sol: HopSolution, tf_new_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference for a new time of flight from a solution: positions (N+1,3) km unchanged,
    velocities (N+1,3) km/s scaled by tf_old/tf_new, log-mass (N+1,) ln(m/kg) unchanged."""
    if not tf_new_s > 0:
        raise ValueError(f"tf_new_s must be positive, got {tf_new_s}")
    return sol.r.copy(), sol.v * (sol.tf_s / tf_new_s), np.log(sol.m)


def chain_solves(
    problem: HopProblem,
    tf_h: Any,
    models: HopModels,
    settings: Any,
    init: str,
    first: Reference | None = None,
    last: HopSolution | None = None,
    solver_opts: dict | None = None,
) -> list[HopSolution]:
    """Solve the hop at each flight time of ``tf_h`` (hours, in the order given), each from the last
    converged solution time-rescaled (:func:`rescale_reference`; reference label ``init+sweep``), or
    from ``first`` (its positions only, label ``init``) while none has converged.  last: a converged
    solution to chain from before the first of ``tf_h`` (None: start from ``first``, which is then
    required).  ``first.trust_init_km`` is the first trust radius of the solves started from ``first``
    (None: the settings'); a time-rescaled start takes the settings' ``trust_init_km``: the rescaled hop is
    not near the new optimum, and a small first radius there costs iterations (a small radius belongs to
    a re-solve from a converged hop of the same t_f, e.g. the perturbation study's).
    Returns the solutions in the order of ``tf_h``."""
    if first is None and last is None:
        raise ValueError("chain_solves needs a first reference or a converged solution to chain from")
    trust = None if first is None else first.trust_init_km
    sols: list[HopSolution] = []
    for tfh in tf_h:
        tf_s = float(tfh) * 3600.0
        if last is None:
            ref = Reference(first.r, None, None, init, trust)
        else:
            r_ref, v_ref, z_ref = rescale_reference(last, tf_s)
            ref = Reference(r_ref, v_ref, z_ref, f"{init}+sweep")
        sol = solve_hop(problem.with_tf(tf_s), ref, models, settings, solver_opts)
        sols.append(sol)
        _log.info("%s seed %s: t_f %.2f h %s after %d iterations, fuel %.4f kg (%d of %d flight times done)",
                  problem.mission_id or "-", problem.seed, tfh, sol.status, sol.iterations, sol.fuel_kg,
                  len(sols), len(tf_h))
        if sol.converged:
            last = sol
    return sols


def sweep(
    problem: HopProblem,
    warm_start: Reference,
    models: HopModels,
    settings: Any,
    tf_grid_h: Any,
    solver_opts: dict | None = None,
) -> SweepResult:
    """Solve the hop for every t_f of ``tf_grid_h`` (hours; sorted ascending here) and select one.

    problem: the hop (its tf_s is replaced by each grid point); warm_start: the first reference
    (:class:`hoplib.scp.Reference`; only its positions are used, its ``init`` labels the chain);
    models, settings, solver_opts: as :func:`hoplib.scp.solve_hop`.  Every solve is audited
    (dense clearance on the audit shape, open-loop replay on exact gravity).  Returns a
    :class:`SweepResult` in ascending t_f order.
    """
    grid = np.sort(np.asarray(tf_grid_h, float).reshape(-1))
    if grid.size == 0 or np.any(grid <= 0) or len(np.unique(grid)) != len(grid):
        raise ValueError(f"tf_grid_h must be distinct positive hours, got {tf_grid_h}")
    init = warm_start.init or "line"
    sols = chain_solves(problem, grid, models, settings, init, first=warm_start, solver_opts=solver_opts)
    pick = select_utopia(grid, np.array([s.m[-1] for s in sols]), [s.converged for s in sols],
                         problem.m_wet_kg, problem.m_dry_kg)
    if pick.none_converged:  # a sweep names no hop when none converged
        return SweepResult(grid, sols, None, np.full(len(grid), np.nan))
    return SweepResult(grid, sols, pick.index, pick.distances)
