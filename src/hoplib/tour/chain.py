"""Chained re-optimization: each order flown leg by leg at the mass the previous leg left (each leg a t_f
sweep at its start mass, the utopia rule or a time budget), and the ranking of the best orders.
Units: km, s, kg; flight times in h where the name says so."""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from hoplib.mission.selection import select_utopia
from hoplib.tour.search import SearchResult, TourError, budget_choice, k_best_orders, order_cost
from hoplib.tour.settings import TourOptions
from hoplib.warmstart import resample_path

__all__ = ["TrajectoryReference", "LegResult", "ChainResult", "LegSolver", "order_name", "utopia_index",
           "chain_order", "check_chain", "TourPlan", "plan_orders", "plan_tour"]

log = logging.getLogger("hoplib.tour")


@dataclass
class TrajectoryReference:
    """A stored trajectory as a warm start: positions ``r`` (M, 3) km uniform in time over ``tf_s`` s.
    ``reference(n)`` resamples it (linear in normalised time) on n nodes: r (n, 3) km, v (n, 3) km/s
    (finite differences), the interface :func:`hoplib.mission.solve.compute_sweep` expects."""

    r: np.ndarray
    tf_s: float
    init: str = "catalog"

    def reference(self, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
        rn = resample_path(self.r, n_nodes)
        v = np.gradient(rn, np.linspace(0.0, 1.0, int(n_nodes)) * self.tf_s, axis=0)
        return rn, v


@dataclass
class LegResult:
    """One flown leg: sites, chosen t_f (h), start/end mass (kg), fuel (kg), minimum cruise clearance
    (km, as the solution reports it), convergence; ``sweep``: (t_f h, fuel kg, converged) of every sweep
    point at this leg's start mass; ``solution``: the chosen HopSolution."""

    origin: str
    target: str
    tf_h: float
    m_start_kg: float
    m_end_kg: float
    fuel_kg: float
    min_clearance_km: float
    converged: bool
    status: str
    iterations: int
    solution: Any = field(repr=False, default=None)
    sweep: list[tuple[float, float, bool]] = field(default_factory=list)
    resolved: bool = False


@dataclass
class ChainResult:
    """A re-optimized order: site names, legs, wet mass (kg); fuel (kg) = m_wet - final mass."""

    order: tuple[str, ...]
    legs: list[LegResult]
    m_wet_kg: float

    @property
    def m_final_kg(self) -> float:
        return self.legs[-1].m_end_kg if self.legs else self.m_wet_kg

    @property
    def fuel_kg(self) -> float:
        return self.m_wet_kg - self.m_final_kg

    @property
    def tf_total_h(self) -> float:
        return float(sum(leg.tf_h for leg in self.legs))

    @property
    def converged(self) -> bool:
        return all(leg.converged for leg in self.legs)


class LegSolver(Protocol):
    """What :func:`chain_order` needs: a t_f sweep of a hop at a start mass (kg), and one re-solve."""

    m_dry_kg: float

    def sweep(self, origin: str, target: str, m_start_kg: float) -> list[Any]:
        """HopSolutions (attributes tf_s, m, converged, status, iterations, min_clearance_cruise_km) of
        the hop's t_f grid, ascending, flown from ``m_start_kg``."""
        ...

    def resolve(self, origin: str, target: str, m_start_kg: float, tf_h: float, start: Any) -> Any:
        """The hop at ``tf_h`` h from ``m_start_kg`` kg, warm-started from the solution ``start``."""
        ...


def order_name(order: Sequence[str]) -> str:
    """``("P1", "P2", "P3") -> "P1-P2-P3"``."""
    return "-".join(order)


def utopia_index(sols: Sequence[Any], m_start: float, m_dry: float) -> int:
    """The leg's sweep point by the utopia rule at the leg's start mass (over every point when none
    converged: a tour flies a leg regardless, and the leg says it did not converge)."""
    return select_utopia([s.tf_s / 3600.0 for s in sols], [float(s.m[-1]) for s in sols],
                         [bool(s.converged) for s in sols], m_start, m_dry).index


def _leg(origin: str, target: str, m_start: float, sol: Any, sweep_pts: list, resolved: bool) -> LegResult:
    m_end = float(sol.m[-1])
    return LegResult(origin, target, float(sol.tf_s) / 3600.0, float(m_start), m_end, float(m_start) - m_end,
                     float(getattr(sol, "min_clearance_cruise_km", math.nan)), bool(sol.converged),
                     str(sol.status), int(sol.iterations), sol, sweep_pts, resolved)


def _check_tank(m_start: float, m_dry: float, origin: str, target: str) -> None:
    if not m_start > m_dry + 1e-9:
        raise TourError(f"leg {origin}->{target}: the tank is empty (start mass {m_start:.4f} kg, "
                        f"dry mass {m_dry:g} kg)")


def chain_order(order: Sequence[str], solver: LegSolver, m_wet_kg: float,
                budget_h: float | None = None) -> ChainResult:
    """Fly ``order`` (site names) leg by leg from ``m_wet_kg`` kg: each leg's t_f sweep at its true start
    mass and the utopia selection at that mass; with ``budget_h`` (h), per-leg t_f minimising the summed
    fuel under sum t_f <= budget_h among the converged sweep points, re-solving the legs whose t_f or
    start mass changed.  Returns the :class:`ChainResult` (checked by :func:`check_chain`)."""
    if len(order) < 2:
        raise TourError(f"an order needs at least two sites, got {list(order)}")
    m_dry = float(solver.m_dry_kg)
    m, legs, sweeps = float(m_wet_kg), [], []
    for a, b in itertools.pairwise(order):
        _check_tank(m, m_dry, a, b)
        sols = solver.sweep(a, b, m)
        k = utopia_index(sols, m, m_dry)
        pts = [(s.tf_s / 3600.0, m - float(s.m[-1]), bool(s.converged)) for s in sols]
        legs.append(_leg(a, b, m, sols[k], pts, False))
        sweeps.append((sols, k))
        m = legs[-1].m_end_kg
    chain = ChainResult(tuple(order), legs, float(m_wet_kg))
    if budget_h is not None:
        chain = _rechain_under_budget(chain, sweeps, solver, budget_h)
    check_chain(chain)
    return chain


def _rechain_under_budget(chain: ChainResult, sweeps: list, solver: LegSolver,
                          budget_h: float) -> ChainResult:
    """Choose per-leg sweep points under the budget, then re-fly the chain at the true start masses."""
    options, index = [], []
    for leg, (sols, _) in zip(chain.legs, sweeps, strict=True):
        ok = [i for i, s in enumerate(sols) if s.converged] or list(range(len(sols)))
        options.append([(sols[i].tf_s / 3600.0, leg.m_start_kg - float(sols[i].m[-1])) for i in ok])
        index.append(ok)
    pick = [index[i][j] for i, j in enumerate(budget_choice(options, budget_h))]
    m, legs = chain.m_wet_kg, []
    for leg, (sols, _), p in zip(chain.legs, sweeps, pick, strict=True):
        src = sols[p]
        if abs(leg.m_start_kg - m) <= 1e-12:  # same start mass as the sweep: its solution stands
            legs.append(_leg(leg.origin, leg.target, m, src, leg.sweep, False))
        else:
            _check_tank(m, float(solver.m_dry_kg), leg.origin, leg.target)
            sol = solver.resolve(leg.origin, leg.target, m, src.tf_s / 3600.0, src)
            legs.append(_leg(leg.origin, leg.target, m, sol, leg.sweep, True))
        m = legs[-1].m_end_kg
    log.info("%s: time budget %.2f h: t_f %s h", order_name(chain.order), budget_h,
             [round(leg.tf_h, 2) for leg in legs])
    return ChainResult(chain.order, legs, chain.m_wet_kg)


def check_chain(chain: ChainResult, tol_kg: float = 1e-9) -> None:
    """Raise TourError unless the chain is mass-consistent (kg): leg 1 starts at m_wet, each next leg at
    the previous leg's final mass, each leg's solution starts at its start mass and burns
    fuel = m_start - m_end, and the tour's fuel equals m_wet - m_final."""
    m = chain.m_wet_kg
    for i, leg in enumerate(chain.legs, 1):
        if abs(leg.m_start_kg - m) > tol_kg:
            raise TourError(f"leg {i} starts at {leg.m_start_kg} kg, the previous leg left {m} kg")
        if leg.solution is not None and abs(float(leg.solution.m[0]) - leg.m_start_kg) > 1e-6:
            raise TourError(f"leg {i}: its solution starts at {float(leg.solution.m[0])} kg, not "
                            f"{leg.m_start_kg} kg")
        if abs(leg.fuel_kg - (leg.m_start_kg - leg.m_end_kg)) > tol_kg:
            raise TourError(f"leg {i}: fuel {leg.fuel_kg} kg != start - end mass")
        m = leg.m_end_kg
    total = sum(leg.fuel_kg for leg in chain.legs)
    if abs(total - (chain.m_wet_kg - chain.m_final_kg)) > 1e-6:
        used = chain.m_wet_kg - chain.m_final_kg
        raise TourError(f"summed leg fuel {total} kg != m_wet - m_final {used} kg")


# ------------------------------------------------------------------------ ranking + re-optimization
@dataclass
class TourPlan:
    """The planner's result: site names, start, catalog cost matrix (kg), the search, the re-optimized
    chains with their catalog rank (0 for a reference order outside the K best) and catalog sum (kg)."""

    sites: list[str]
    start: str
    cost: np.ndarray
    search: SearchResult
    chains: list[tuple[int, float, ChainResult]]
    budget_h: float | None = None

    def best(self) -> tuple[int, float, ChainResult]:
        """The re-optimized order with the least chained fuel (converged ones first)."""
        return min(self.chains, key=lambda x: (not x[2].converged, x[2].fuel_kg))


def plan_orders(sites: Sequence[str], start: str, cost: Any, k: int,
                reference_orders: Sequence[Sequence[str]] = (), bound: str = "held_karp"
                ) -> tuple[SearchResult, list[tuple[int, float, tuple[str, ...]]]]:
    """The orders to re-optimize: the ``k`` cheapest on ``cost`` (kg) from ``start``, then each reference
    order (site names) that visits exactly ``sites`` from ``start`` and is not among them (rank 0).
    Returns the search and [(catalog rank, catalog sum kg, order names)]."""
    names = list(sites)
    if start not in names:
        raise TourError(f"start site {start!r} is not one of the tour's sites {names}")
    if len(set(names)) != len(names):
        raise TourError(f"tour sites must be distinct, got {names}")
    res = k_best_orders(cost, names.index(start), min(int(k), math.factorial(len(names) - 1)), bound)
    picked = [(i + 1, c, tuple(names[j] for j in o)) for i, (c, o) in enumerate(res.orders)]
    seen = {o for _, _, o in picked}
    for ref in reference_orders:
        ref = tuple(ref)
        if ref in seen:
            continue
        if ref[0] != start or sorted(ref) != sorted(names):
            log.info("reference order %s skipped: it does not visit exactly %s from %s", order_name(ref),
                     names, start)
            continue
        picked.append((0, order_cost(cost, [names.index(s) for s in ref]), ref))
        seen.add(ref)
    return res, picked


def plan_tour(sites: Sequence[str], start: str, cost: Any, solver: LegSolver, m_wet_kg: float,
              options: TourOptions, progress: Callable[[str], None] | None = None) -> TourPlan:
    """Rank every order of ``sites`` from ``start`` on ``cost`` (kg) and re-optimize the best ones.

    options: the tour's settings: ``k`` (orders re-optimized), ``time_budget_h`` (h or None),
    ``reference_orders`` (site-name lists also re-optimized), ``bound`` (see :func:`k_best_orders`).
    """
    budget = options.time_budget_h
    res, picked = plan_orders(sites, start, cost, int(options.k), options.reference_orders or (),
                              str(options.bound))
    log.info("order search (%s bound): %d of %d orders kept, %d nodes expanded, %d pruned, %.3f s",
             res.bound, len(res.orders), res.n_orders, res.expanded, res.pruned, res.wall_s)
    chains = []
    for rank, csum, order in picked:
        chain = chain_order(order, solver, m_wet_kg, budget)
        msg = (f"{order_name(order)} (catalog rank {rank or '-'}): catalog {csum:.4f} kg, chained "
               f"{chain.fuel_kg:.4f} kg, {chain.tf_total_h:.2f} h, converged {chain.converged}")
        log.info(msg)
        if progress:
            progress(msg)
        chains.append((rank, csum, chain))
    return TourPlan(list(sites), start, np.asarray(cost, float), res, chains, budget)
