"""Tour planner: the cheapest order to visit a set of surface sites, each leg flown at the mass the
previous one left (the paper's "optimal multi-site tour sequencing", Sec. IV-A / V).

Two stages:

1. **Order search on catalog costs.**  ``cost[i, j]`` is the fuel (kg) of the selected hop i -> j at the
   wet mass (the catalog, or a hop computed on the fly for a pair the catalog lacks).  Every visiting
   order starts at the start site and visits each other site once (an open path, no return): there are
   (n-1)! of them.  :func:`k_best_orders` finds the K cheapest exactly by depth-first branch and bound
   with an admissible lower bound on the cost still to come:

   * ``bound="held_karp"`` (default): the exact cheapest completion from (current site, unvisited set),
     a Held-Karp table (:func:`completion_table`, O(n^2 2^n) time, O(n 2^n) memory) computed once; the
     search then only walks paths that can still be among the K best.
   * ``bound="min_in"``: the sum, over unvisited sites, of the cheapest edge that could enter each of them
     (from the current site or another unvisited site): no table, weaker pruning.
   * ``bound="none"``: the partial cost alone (costs are non-negative, so 0 bounds the rest).

   :func:`brute_force_orders` enumerates all (n-1)! orders (the reference).

   ``python -m hoplib.bench.tour`` measures the three at 5, 8 and 10 sites on synthetic cost matrices.

2. **Chained re-optimization.**  Each of the best K orders (and any reference order, e.g. the paper's
   P1-P2-P3-P4-P5) is flown leg by leg: leg i starts at the final mass of leg i-1 (leg 1 at m_wet).  Each
   leg is a t_f sweep with a spacecraft whose ``m_wet_kg`` is the leg's start mass and the utopia
   selection at that mass.  Warm start (``warm_start``): ``"per_tf"`` (default) solves each t_f from the
   hop's own wet-mass solution at that t_f (the catalog's sweep point; positions, velocities, mass profile
   scaled to the start mass), so every point stays in the basin the catalog found; ``"selected"`` runs
   :func:`hoplib.campaign.compute_sweep` from the positions of the hop's selected solution.  With
   ``"selected"`` the short-t_f points start from a long-t_f path and can land in a worse basin, which
   widens the fuel span the utopia rule normalises over and moves the selection (smoke run, P2->P4 from
   248.56 kg: 2.89 kg at 1.5 h instead of 2.19 kg, and the utopia pick moved from 4.0 h to 2.0 h, +0.26 kg).
   Only the start mass changes: the tank's dry mass stays ``m_dry_kg`` (220 kg),
   so the SCP's terminal bound z_N >= ln(m_dry / m_start) still stops at the same empty tank, the thrust
   bound T_max / m uses the true mass, and the utopia weight w_m = m_start / (m_start - m_dry) grows as
   the tank empties (the leg's own selection rule "at that mass").  With a total-time budget (instead of
   the utopia rule) the per-leg
   t_f are chosen among each leg's converged sweep points to minimise the summed fuel subject to
   sum t_f <= budget (:func:`budget_choice`, exact Pareto dynamic programme over legs); legs whose choice
   or start mass changed are then re-solved at their chosen t_f and true start mass, so the chain stays
   exact.

Chained-mass consistency (:func:`check_chain`): every leg starts at the previous leg's final mass, and
the tour's fuel equals m_wet - m_final.

Units: km, s, kg; flight times in h where the name says so.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from hoplib.mission.selection import select_utopia

log = logging.getLogger("hoplib.tour")

__all__ = [
    "TourError",
    "SearchResult",
    "order_cost",
    "brute_force_orders",
    "completion_table",
    "k_best_orders",
    "budget_choice",
    "TrajectoryReference",
    "LegResult",
    "ChainResult",
    "LegSolver",
    "chain_order",
    "check_chain",
    "order_name",
    "TourPlan",
    "plan_orders",
    "plan_tour",
    "HopEntry",
    "TourSettings",
    "snap_sites",
    "catalog_entries",
    "HopLegs",
    "tour_frame",
    "legs_frame",
    "hops_frame",
    "plan_metadata",
    "settings_from_config",
    "run_tour",
    "paper_tour_reference",
]


class TourError(ValueError):
    """Bad tour input: unknown start site, a missing hop, an infeasible time budget, an empty tank."""


# ------------------------------------------------------------------------------------- order search
@dataclass
class SearchResult:
    """K cheapest visiting orders: ``orders`` [(cost kg, order as site indices starting at the start)]
    cheapest first; ``expanded``: search nodes (partial paths) visited; ``pruned``: partial paths cut by
    the bound; ``n_orders``: (n-1)!; ``bound``; ``wall_s`` (s, including the Held-Karp table)."""

    orders: list[tuple[float, tuple[int, ...]]]
    expanded: int
    pruned: int
    n_orders: int
    bound: str
    wall_s: float


def _check_cost(cost: Any, start: int) -> np.ndarray:
    c = np.asarray(cost, float)
    if c.ndim != 2 or c.shape[0] != c.shape[1] or c.shape[0] < 2:
        raise TourError(f"cost must be a square (n, n) matrix with n >= 2, got shape {c.shape}")
    n = c.shape[0]
    if not 0 <= int(start) < n:
        raise TourError(f"start index {start} is outside 0..{n - 1}")
    off = ~np.eye(n, dtype=bool)
    if not np.all(np.isfinite(c[off])) or np.any(c[off] < 0):
        raise TourError("off-diagonal hop costs must be finite and non-negative (kg)")
    return c


def order_cost(cost: Any, order: Sequence[int]) -> float:
    """Summed cost (kg) of the hops of ``order`` (site indices, visited in turn) in ``cost`` (n, n) kg."""
    c = np.asarray(cost, float)
    return float(sum(c[a, b] for a, b in itertools.pairwise(order)))


def brute_force_orders(cost: Any, start: int) -> list[tuple[float, tuple[int, ...]]]:
    """Every order that starts at ``start`` and visits all other sites once, with its summed cost (kg),
    cheapest first (ties by order).  (n-1)! orders: the reference for small n."""
    c = _check_cost(cost, start)
    others = [i for i in range(len(c)) if i != start]
    out = [(order_cost(c, (start, *p)), (start, *p)) for p in itertools.permutations(others)]
    out.sort()
    return out


def completion_table(cost: Any, start: int) -> np.ndarray:
    """Held-Karp table h[mask, j] (kg): the cheapest way to visit every site of ``mask`` (bit set over the
    n sites, never holding ``start``) starting from site j, j not in mask; inf where j is in mask.
    O(n^2 2^n) time; h[0, j] = 0."""
    c = _check_cost(cost, start)
    n = len(c)
    full = 1 << n
    h = np.full((full, n), np.inf)
    h[0, :] = 0.0
    sbit = 1 << start
    masks = sorted((m for m in range(1, full) if not m & sbit), key=int.bit_count)
    for mask in masks:
        members = [u for u in range(n) if mask >> u & 1]
        sub = np.array([h[mask ^ (1 << u), u] for u in members])  # finish at u after entering it
        for j in range(n):
            if mask >> j & 1:
                continue
            h[mask, j] = float(np.min(c[j, members] + sub))
    return h


def _min_in_bound(c: np.ndarray, j: int, unvisited: Sequence[int]) -> float:
    """Admissible: each unvisited site is entered once, from j or from another unvisited site."""
    total = 0.0
    for u in unvisited:
        srcs = [j, *(w for w in unvisited if w != u)]
        total += float(np.min(c[srcs, u]))
    return total


def k_best_orders(cost: Any, start: int, k: int = 1, bound: str = "held_karp") -> SearchResult:
    """The ``k`` cheapest visiting orders from ``start`` (exact), by depth-first branch and bound.

    cost: (n, n) hop fuel, kg (cost[i, j] for the hop i -> j; the diagonal is ignored).  bound:
    ``"held_karp"`` (exact completion cost), ``"min_in"`` (cheapest entering edge per unvisited site) or
    ``"none"`` (zero: the partial cost alone).  A partial path is cut when its cost plus the bound
    cannot beat the k-th best complete order found so far; both bounds never exceed the true completion
    cost, so no order of the k best is ever cut (ties at the k-th cost may be resolved either way).
    """
    if bound not in ("held_karp", "min_in", "none"):
        raise TourError(f"bound must be 'held_karp', 'min_in' or 'none', got {bound!r}")
    if int(k) < 1:
        raise TourError(f"k must be a positive number of orders, got {k}")
    t0 = time.perf_counter()
    c = _check_cost(cost, start)
    n = len(c)
    table = completion_table(c, start) if bound == "held_karp" else None
    best: list[tuple[float, tuple[int, ...]]] = []  # max-heap via negated cost
    stats = {"expanded": 0, "pruned": 0}
    eps = 1e-12

    def lower(j: int, unv: list[int]) -> float:
        if table is not None:
            return float(table[sum(1 << u for u in unv), j])
        return _min_in_bound(c, j, unv) if bound == "min_in" else 0.0

    def visit(path: list[int], cost_so_far: float, unv: list[int]) -> None:
        stats["expanded"] += 1
        j = path[-1]
        if not unv:
            item = (-cost_so_far, tuple(path))
            if len(best) < k:
                heapq.heappush(best, item)
            elif cost_so_far < -best[0][0]:
                heapq.heapreplace(best, item)
            return
        if len(best) == k and cost_so_far + lower(j, unv) >= -best[0][0] - eps:
            stats["pruned"] += 1
            return
        for u in sorted(unv, key=lambda u: c[j, u]):
            visit([*path, u], cost_so_far + float(c[j, u]), [w for w in unv if w != u])

    visit([int(start)], 0.0, [i for i in range(n) if i != start])
    orders = sorted((-nc, o) for nc, o in best)
    return SearchResult(orders, stats["expanded"], stats["pruned"], math.factorial(n - 1), bound,
                        time.perf_counter() - t0)


# ------------------------------------------------------------------------------------- time budget
def budget_choice(options: Sequence[Sequence[tuple[float, float]]], budget_h: float) -> list[int]:
    """Per-leg choice minimising the summed fuel subject to sum t_f <= ``budget_h`` (h).

    options[i]: the candidates of leg i as (t_f h, fuel kg).  Exact: a dynamic programme over legs that
    keeps the Pareto front of (elapsed time, fuel) of the partial choices.  Returns one index per leg;
    TourError when even the fastest choices exceed the budget.
    """
    if not (budget_h > 0 and math.isfinite(budget_h)):
        raise TourError(f"time budget must be a positive number of hours, got {budget_h}")
    front: list[tuple[float, float, tuple[int, ...]]] = [(0.0, 0.0, ())]
    for i, opts in enumerate(options):
        if not opts:
            raise TourError(f"leg {i + 1} has no candidate flight time")
        new = [(t + tf, f + fu, (*ch, j)) for t, f, ch in front for j, (tf, fu) in enumerate(opts)
               if t + tf <= budget_h + 1e-9]
        if not new:
            fastest = sum(min(tf for tf, _ in o) for o in options)
            raise TourError(f"time budget {budget_h:g} h is shorter than the fastest tour ({fastest:g} h)")
        new.sort(key=lambda s: (s[0], s[1]))
        front, f_best = [], math.inf
        for s in new:
            if s[1] < f_best - 1e-15:
                front.append(s)
                f_best = s[1]
    return list(min(front, key=lambda s: (s[1], s[0]))[2])


# --------------------------------------------------------------------------------------- leg chain
@dataclass
class TrajectoryReference:
    """A stored trajectory as a warm start: positions ``r`` (M, 3) km uniform in time over ``tf_s`` s.
    ``reference(n)`` resamples it (linear in normalised time) on n nodes: r (n, 3) km, v (n, 3) km/s
    (finite differences), the interface :func:`hoplib.campaign.compute_sweep` expects."""

    r: np.ndarray
    tf_s: float
    init: str = "catalog"

    def reference(self, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
        from hoplib.warmstart import resample_path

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


def _utopia_index(sols: Sequence[Any], m_start: float, m_dry: float) -> int:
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
        k = _utopia_index(sols, m, m_dry)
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
              options: Mapping[str, Any] | None = None,
              progress: Callable[[str], None] | None = None) -> TourPlan:
    """Rank every order of ``sites`` from ``start`` on ``cost`` (kg) and re-optimize the best ones.

    options: ``k`` (orders re-optimized, default 3), ``time_budget_h`` (h or None),
    ``reference_orders`` (site-name lists also re-optimized), ``bound`` (see :func:`k_best_orders`).
    """
    opt = dict(options or {})
    budget = opt.get("time_budget_h")
    res, picked = plan_orders(sites, start, cost, int(opt.get("k", 3)), opt.get("reference_orders", ()),
                              str(opt.get("bound", "held_karp")))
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


# ------------------------------------------------------------------------- hops on the real solver
@dataclass
class HopEntry:
    """One hop of the cost matrix at the wet mass: sites, catalog mission id ("" when none), source
    ("catalog" | "computed"), seed, fuel (kg), selected t_f (h), converged, minimum cruise clearance (km),
    its selected trajectory as a warm start (:class:`TrajectoryReference`), and ``points``: every sweep
    solution of the hop at the wet mass by t_f tag ("1.50"; objects with tf_s s, r km, v km/s, m kg)."""

    origin: str
    target: str
    mission: str
    source: str
    seed: int
    fuel_kg: float
    tf_h: float
    converged: bool
    min_clearance_km: float
    reference: TrajectoryReference = field(repr=False)
    points: dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass(frozen=True)
class TourSettings:
    """The config slices a tour needs: ``spacecraft`` (m_wet_kg, m_dry_kg kg, thrust_max_kN, isp_s, g0),
    ``body``, ``scp``, ``warmstart``, ``tf_grid_h`` (h, ascending), ``seed`` (catalog seed and seed of the
    hops computed on the fly), ``init`` ("bo" | "line": warm start of a hop computed on the fly),
    ``missions`` (config id -> [origin, target], to name catalog hops), ``warm_start``: ``"per_tf"``
    (each t_f of a leg's sweep re-solved from the hop's own wet-mass solution at that t_f, masses scaled
    to the leg's start mass; default) or ``"selected"`` (:func:`hoplib.campaign.compute_sweep` from the
    positions of the hop's selected solution: one reference for the whole ascending sweep)."""

    spacecraft: Mapping[str, Any]
    body: Mapping[str, Any]
    scp: Mapping[str, Any]
    warmstart: Mapping[str, Any]
    tf_grid_h: tuple[float, ...]
    seed: int = 0
    init: str = "bo"
    missions: Mapping[str, Sequence[str]] = field(default_factory=dict)
    warm_start: str = "per_tf"

    def mission_id(self, origin: str, target: str) -> str:
        return next((k for k, (a, b) in self.missions.items() if (a, b) == (origin, target)), "")


def snap_sites(shape: Any, sites_km: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """Site name -> :class:`hoplib.models.body.Site` (``sites_km`` name -> [x, y, z] km, snapped to a vertex);
    TourError when two names snap to the same vertex."""
    from hoplib.models.body import snap_site

    out = {name: snap_site(shape, name, xyz) for name, xyz in sites_km.items()}
    seen: dict[int, str] = {}
    for name, s in out.items():
        if s.vertex in seen:
            raise TourError(f"sites {seen[s.vertex]} and {name} snap to the same mesh vertex {s.vertex}")
        seen[s.vertex] = name
    return out


def _mission(sites: Mapping[str, Any], a: str, b: str, mid: str, body: Mapping[str, Any]) -> Any:
    from hoplib.models.body import Mission, ballistic_dv

    d = float(np.linalg.norm(sites[b].position - sites[a].position))
    return Mission(mid or f"{a}->{b}", sites[a], sites[b], d,
                   ballistic_dv(d, float(body["mu_km3_s2"]), float(body["mean_radius_km"])))


def catalog_entries(catalog: Any, trajectories: Mapping[str, Any], names: Sequence[str],
                    settings: TourSettings, points: Mapping[str, Sequence[Any]] | None = None
                    ) -> dict[tuple[str, str], HopEntry]:
    """Hop entries from the catalog table (one row per (mission, seed); fuel kg, t_f h) for every
    configured mission between two of ``names`` at ``settings.seed`` whose selected trajectory file is
    in ``trajectories`` (mission id -> path); ``points``: mission id -> its sweep trajectory files (one
    per t_f), kept as the entry's per-t_f warm starts."""
    from hoplib.campaign import tf_tag
    from hoplib.studies import read_trajectory

    out: dict[tuple[str, str], HopEntry] = {}
    rows = catalog[catalog["seed"].astype(int) == int(settings.seed)]
    for _, row in rows.iterrows():
        mid = str(row["mission"])
        if mid not in settings.missions or mid not in trajectories:
            continue
        a, b = (str(s) for s in settings.missions[mid])
        if a not in names or b not in names:
            continue
        tr = read_trajectory(trajectories[mid])
        pts = {}
        for f in (points or {}).get(mid, []):
            p = read_trajectory(f)
            pts[tf_tag(p.tf_s / 3600.0)] = p
        out[(a, b)] = HopEntry(a, b, mid, "catalog", int(settings.seed), float(row["fuel_kg"]),
                               float(row["tf_h"]), bool(row["converged"]), float(row["min_clearance_km"]),
                               TrajectoryReference(tr.r, tr.tf_s, "catalog"), pts)
    return out


class HopLegs:
    """:class:`LegSolver` on the SCP: the hops between ``sites`` (snapped to the gravity mesh ``shape``,
    km) solved with ``models`` (:class:`hoplib.scp.HopModels`: gravity, clearance and audit shapes; each
    hop's sites placed by :func:`hoplib.mission.setup.setup_for`); missing hops computed on the fly at the wet
    mass (:meth:`entry`); legs swept at their start mass (cached per (origin, target, start mass))."""

    def __init__(self, shape: Any, models: Any, gravity_desc: str, sites: Mapping[str, Any],
                 settings: TourSettings, entries: Mapping[tuple[str, str], HopEntry] | None = None) -> None:
        if settings.warm_start not in ("per_tf", "selected"):
            raise TourError(f"tour warm_start must be 'per_tf' or 'selected', got {settings.warm_start!r}")
        if not settings.tf_grid_h or list(settings.tf_grid_h) != sorted(settings.tf_grid_h):
            grid = list(settings.tf_grid_h)
            raise TourError(f"tour t_f grid must be non-empty and ascending (h), got {grid}")
        self.shape, self.models, self.gravity_desc = shape, models, gravity_desc
        self.sites, self.settings = dict(sites), settings
        self.entries: dict[tuple[str, str], HopEntry] = dict(entries or {})
        self.m_dry_kg = float(settings.spacecraft["m_dry_kg"])
        self._sweeps: dict[tuple[str, str, float], list] = {}
        self._setups: dict[tuple[str, str], Any] = {}
        self.n_sweeps = 0

    def _sc(self, m_start_kg: float) -> dict:
        return {**dict(self.settings.spacecraft), "m_wet_kg": float(m_start_kg)}

    def setup(self, a: str, b: str) -> Any:
        """The :class:`hoplib.mission.setup.HopSetup` of the hop a -> b."""
        if (a, b) not in self._setups:
            from hoplib.mission.setup import setup_for

            coarse = _mission(self.sites, a, b, self.settings.mission_id(a, b), self.settings.body)
            self._setups[(a, b)] = setup_for(self.shape, self.models, coarse, self.settings.scp,
                                             self.gravity_desc)
        return self._setups[(a, b)]

    def entry(self, a: str, b: str) -> HopEntry:
        """The hop a -> b at the wet mass: from the catalog, or computed now (warm start ``settings.init``
        at the first t_f, the t_f sweep and the utopia selection, as the catalog does)."""
        if (a, b) in self.entries:
            return self.entries[(a, b)]
        from hoplib.campaign import compute_sweep, compute_warmstart, tf_tag

        st, setup = self.settings, self.setup(a, b)
        t0 = time.perf_counter()
        sections = {"warmstart": st.warmstart, "spacecraft": st.spacecraft, "body": st.body}
        ws = compute_warmstart(self.shape, self.models.gravity, setup.coarse_mission, st.seed, st.init,
                               st.tf_grid_h[0], sections)
        sols = compute_sweep(setup, ws, st.tf_grid_h, st.scp, st.spacecraft, st.body, st.seed)
        m_wet = float(st.spacecraft["m_wet_kg"])
        sel = sols[_utopia_index(sols, m_wet, self.m_dry_kg)]
        e = HopEntry(a, b, st.mission_id(a, b), "computed", st.seed, float(sel.fuel_kg), sel.tf_s / 3600.0,
                     bool(sel.converged), float(sel.min_clearance_cruise_km),
                     TrajectoryReference(sel.r, sel.tf_s, f"{ws.init}+tour"),
                     {tf_tag(s.tf_s / 3600.0): s for s in sols})
        log.info("hop %s->%s computed (%s warm start): fuel %.4f kg at %.2f h, %s, %.1f s", a, b, ws.init,
                 e.fuel_kg, e.tf_h, sel.status, time.perf_counter() - t0)
        self.entries[(a, b)] = e
        return e

    def cost_matrix(self, names: Sequence[str]) -> np.ndarray:
        """(n, n) wet-mass hop fuel (kg) between ``names`` (computing missing hops); zero diagonal."""
        n = len(names)
        c = np.zeros((n, n))
        for i, j in itertools.permutations(range(n), 2):
            c[i, j] = self.entry(names[i], names[j]).fuel_kg
        return c

    def sweep(self, origin: str, target: str, m_start_kg: float) -> list:
        key = (origin, target, float(m_start_kg))
        if key not in self._sweeps:
            from hoplib.campaign import compute_sweep

            st, e = self.settings, self.entry(origin, target)
            if st.warm_start == "per_tf" and e.points:
                self._sweeps[key] = self._sweep_per_tf(e, float(m_start_kg))
            else:
                self._sweeps[key] = compute_sweep(self.setup(origin, target), e.reference, st.tf_grid_h,
                                                  st.scp, self._sc(m_start_kg), st.body, st.seed)
            self.n_sweeps += 1
        return self._sweeps[key]

    def _solve(self, a: str, b: str, m_start_kg: float, tf_h: float, ref: Any) -> Any:
        from hoplib.scp import solve_hop

        st = self.settings
        problem = self.setup(a, b).problem(tf_h, int(st.scp["n_intervals"]), self._sc(m_start_kg),
                                           float(st.body["omega_rad_s"]), st.seed)
        return solve_hop(problem, ref, self.models, dict(st.scp))

    def _point_reference(self, p: Any, m_start_kg: float, init: str) -> Any:
        """A wet-mass solution as the reference of the same t_f at ``m_start_kg``: positions, velocities,
        and the mass profile scaled by m_start / m_0 (resampled when its node count differs)."""
        from hoplib.scp import Reference

        n1 = int(self.settings.scp["n_intervals"]) + 1
        r, v, m = np.asarray(p.r, float), np.asarray(p.v, float), np.asarray(p.m, float)
        if len(r) != n1:
            r, v = TrajectoryReference(r, float(p.tf_s)).reference(n1)
            return Reference(r, v, None, init)
        return Reference(r, v, np.log(m * m_start_kg / m[0]), init)

    def _sweep_per_tf(self, e: HopEntry, m_start_kg: float) -> list:
        """Each t_f of the grid solved from the hop's wet-mass solution at that t_f (positions, velocities
        and the mass profile scaled by m_start / m_wet); a t_f the hop lacks starts from the previous
        solution of this sweep, time-rescaled (as :func:`hoplib.mission.sweep.sweep` does), or the selected
        one."""
        from hoplib.campaign import tf_tag
        from hoplib.mission.sweep import rescale_reference
        from hoplib.scp import Reference

        sols: list = []
        n1 = int(self.settings.scp["n_intervals"]) + 1
        for tf_h in self.settings.tf_grid_h:
            p = e.points.get(tf_tag(tf_h))
            if p is not None:
                ref = self._point_reference(p, m_start_kg, f"{e.source}@tf")
            elif sols and sols[-1].converged:
                ref = Reference(*rescale_reference(sols[-1], tf_h * 3600.0), f"{e.source}+sweep")
            else:
                r, v = e.reference.reference(n1)
                ref = Reference(r, v * (e.reference.tf_s / (tf_h * 3600.0)), None, f"{e.source}@selected")
            sol = self._solve(e.origin, e.target, m_start_kg, tf_h, ref)
            log.info("%s->%s from %.4f kg: t_f %.2f h %s after %d iterations, fuel %.4f kg", e.origin,
                     e.target, m_start_kg, tf_h, sol.status, sol.iterations, sol.fuel_kg)
            sols.append(sol)
        return sols

    def resolve(self, origin: str, target: str, m_start_kg: float, tf_h: float, start: Any) -> Any:
        from hoplib.mission.sweep import rescale_reference
        from hoplib.scp import Reference

        r, v, z = rescale_reference(start, float(tf_h) * 3600.0)
        ref = Reference(r, v, z - z[0] + math.log(m_start_kg), "tour+budget")  # mass profile from m_start
        return self._solve(origin, target, m_start_kg, tf_h, ref)


# ------------------------------------------------------------------------------------------ tables
TOUR_UNITS = {
    "order": "",
    "catalog_rank": "1",
    "leg": "1",
    "origin": "",
    "target": "",
    "mission": "",
    "hop_source": "",
    "tf_h": "h",
    "m_start_kg": "kg",
    "m_end_kg": "kg",
    "fuel_kg": "kg",
    "min_clearance_km": "km (cruise nodes)",
    "audit_ok": "",
    "audit_reason": "",
    "audit_min_nominal_cruise_km": "km",
    "audit_min_flown_cruise_km": "km",
    "converged": "",
    "status": "",
    "iterations": "1",
    "resolved": "",
    "catalog_fuel_kg": "kg",
    "catalog_tf_h": "h",
    "order_catalog_fuel_kg": "kg",
    "order_fuel_kg": "kg",
    "order_tf_h": "h",
}

LEG_NODE_UNITS = {"order": "", "leg": "1", "t": "s", "x": "km", "y": "km", "z": "km", "m": "kg"}

HOP_UNITS = {"origin": "", "target": "", "mission": "", "source": "", "seed": "", "fuel_kg": "kg",
             "tf_h": "h", "converged": "", "min_clearance_km": "km (cruise nodes)"}


def _audit(sol: Any) -> dict:
    a = dict(getattr(sol, "audit", None) or {})
    return {"audit_ok": bool(a.get("audit_ok", False)),
            "audit_reason": str(a.get("audit_reason", "no audit")),
            "audit_min_nominal_cruise_km": float(a.get("audit_min_nominal_cruise_km", math.nan)),
            "audit_min_flown_cruise_km": float(a.get("audit_min_flown_cruise_km", math.nan))}


def tour_frame(plan: TourPlan, entries: Mapping[tuple[str, str], HopEntry]):
    """One row per leg of every re-optimized order (columns and units: :data:`TOUR_UNITS`).
    ``min_clearance_km``: the solution's minimum exact clearance over cruise nodes on the mesh it was
    solved against; ``audit_*``: the solution's own audit (dense clearance on the audit shape, replay),
    passed through as it reports it."""
    import pandas as pd

    rows = []
    for rank, csum, ch in plan.chains:
        for i, leg in enumerate(ch.legs, 1):
            e = entries[(leg.origin, leg.target)]
            rows.append({
                "order": order_name(ch.order), "catalog_rank": rank, "leg": i, "origin": leg.origin,
                "target": leg.target, "mission": e.mission, "hop_source": e.source, "tf_h": leg.tf_h,
                "m_start_kg": leg.m_start_kg, "m_end_kg": leg.m_end_kg, "fuel_kg": leg.fuel_kg,
                "min_clearance_km": leg.min_clearance_km, **_audit(leg.solution),
                "converged": leg.converged, "status": leg.status, "iterations": leg.iterations,
                "resolved": leg.resolved, "catalog_fuel_kg": e.fuel_kg, "catalog_tf_h": e.tf_h,
                "order_catalog_fuel_kg": csum, "order_fuel_kg": ch.fuel_kg, "order_tf_h": ch.tf_total_h,
            })
    return pd.DataFrame(rows, columns=list(TOUR_UNITS))


def legs_frame(plan: TourPlan):
    """Node histories of every re-optimized leg: order, leg, t (s), x, y, z (km), m (kg)."""
    import pandas as pd

    parts = []
    for _, _, ch in plan.chains:
        for i, leg in enumerate(ch.legs, 1):
            s = leg.solution
            r = np.asarray(s.r, float)
            parts.append(pd.DataFrame({"order": order_name(ch.order), "leg": i, "t": np.asarray(s.t, float),
                                       "x": r[:, 0], "y": r[:, 1], "z": r[:, 2],
                                       "m": np.asarray(s.m, float)}))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=list(LEG_NODE_UNITS))


def hops_frame(entries: Mapping[tuple[str, str], HopEntry]):
    """The cost matrix as rows (columns and units: :data:`HOP_UNITS`)."""
    import pandas as pd

    rows = [{k: getattr(e, k) for k in HOP_UNITS} for e in entries.values()]
    return pd.DataFrame(rows, columns=list(HOP_UNITS))


def plan_metadata(plan: TourPlan, settings: TourSettings, extra: Mapping[str, Any] | None = None) -> dict:
    """Run metadata of a plan: sites, start, wet/dry mass (kg), budget (h), the search statistics."""
    best_rank, _, best = plan.best()
    md = {
        "sites": plan.sites, "start": plan.start, "m_wet_kg": float(settings.spacecraft["m_wet_kg"]),
        "m_dry_kg": float(settings.spacecraft["m_dry_kg"]), "time_budget_h": plan.budget_h,
        "seed": settings.seed, "tf_grid_h": list(settings.tf_grid_h),
        "search": {"bound": plan.search.bound, "n_orders": plan.search.n_orders,
                   "expanded": plan.search.expanded, "pruned": plan.search.pruned,
                   "wall_s": plan.search.wall_s,
                   "orders": [[order_name([plan.sites[j] for j in o]), c] for c, o in plan.search.orders]},
        "best_order": order_name(best.order), "best_catalog_rank": best_rank, "best_fuel_kg": best.fuel_kg,
    }
    md.update(dict(extra or {}))
    return md


# ------------------------------------------------------------------------------------- one step
def settings_from_config(cfg: Mapping[str, Any], tour_cfg: Mapping[str, Any]) -> TourSettings:
    """:class:`TourSettings` from a validated config and its ``tour`` slice (``tf_grid_h`` null: the
    campaign's grid)."""
    grid = tour_cfg.get("tf_grid_h") or cfg["tf_grid_h"]
    return TourSettings(dict(cfg["spacecraft"]), dict(cfg["body"]), dict(cfg["scp"]), dict(cfg["warmstart"]),
                        tuple(float(t) for t in grid), int(tour_cfg.get("seed", 0)),
                        str(tour_cfg.get("init", "bo")), dict(cfg.get("missions", {})),
                        str(tour_cfg.get("warm_start", "per_tf")))


def tour_sites(sites_km: Mapping[str, Any], tour_cfg: Mapping[str, Any]) -> list[str]:
    """The tour's site names: ``tour.sites`` (null: every configured site), checked against ``sites_km``."""
    names = list(tour_cfg.get("sites") or sites_km)
    unknown = [s for s in names if s not in sites_km]
    if unknown:
        raise TourError(f"tour sites {unknown} are not configured sites ({', '.join(sites_km)})")
    if len(names) < 2:
        raise TourError(f"a tour needs at least two sites, got {names}")
    return names


def run_tour(paths: Mapping[str, Any], settings: TourSettings, sites_km: Mapping[str, Any],
             tour_cfg: Mapping[str, Any], catalog: Mapping[str, Any] | None, outputs: Mapping[str, Any],
             gravity_fallback: bool = False) -> TourPlan:
    """Plan a tour and write ``outputs["tour"]`` (one row per leg, :data:`TOUR_UNITS`), ``outputs["legs"]``
    (node histories) and ``outputs["hops"]`` (the cost matrix), Parquet with units and run metadata.

    paths: ``shape`` (gravity mesh), ``clearance``, ``audit`` (plate models), ``grid`` (gravity grid or
    None), as :func:`hoplib.mission.setup.load_models`; sites_km: name -> [x, y, z] km of every site the tour
    may use (snapped to the gravity mesh); tour_cfg: ``start``, ``sites``, ``k``, ``time_budget_h`` (h),
    ``reference_orders``, ``bound``, ``warm_start``; catalog: {"table": catalog Parquet path, "selected":
    mission id -> selected trajectory path, "points" (optional): mission id -> its sweep trajectory
    files} or None (every hop computed on the fly).
    """
    from hoplib.io import read_parquet, write_parquet
    from hoplib.mission.setup import load_models

    names = tour_sites(sites_km, tour_cfg)
    start = str(tour_cfg.get("start", names[0]))
    if start not in names:
        raise TourError(f"tour start {start!r} is not one of the tour's sites {names}")
    shape, models, gdesc = load_models(paths, settings.scp, settings.body, fallback=gravity_fallback)
    log.info("tour over %s from %s; gravity: %s; formulation %s", names, start, gdesc,
             settings.scp.get("formulation", ""))
    sites = snap_sites(shape, {n: sites_km[n] for n in names})
    entries = (catalog_entries(read_parquet(catalog["table"])[0], catalog["selected"], names, settings,
                               catalog.get("points")) if catalog else {})
    n_cat = len(entries)
    legs = HopLegs(shape, models, gdesc, sites, settings, entries)
    t0 = time.perf_counter()
    cost = legs.cost_matrix(names)
    hops_s = time.perf_counter() - t0
    log.info("cost matrix: %d hops from the catalog, %d computed in %.1f s", n_cat, len(legs.entries) - n_cat,
             hops_s)
    t1 = time.perf_counter()
    plan = plan_tour(names, start, cost, legs, float(settings.spacecraft["m_wet_kg"]), tour_cfg)
    md = plan_metadata(plan, settings, {
        "gravity": gdesc, "formulation": settings.scp.get("formulation", ""), "hops_from_catalog": n_cat,
        "hops_computed": len(legs.entries) - n_cat, "hops_s": hops_s, "chain_s": time.perf_counter() - t1,
        "leg_sweeps": legs.n_sweeps, "sites_km": {n: sites[n].position for n in names},
    })
    write_parquet(hops_frame(legs.entries), outputs["hops"], md, HOP_UNITS)
    write_parquet(legs_frame(plan), outputs["legs"], md, LEG_NODE_UNITS)
    write_parquet(tour_frame(plan, legs.entries), outputs["tour"], md, TOUR_UNITS)
    return plan


def paper_tour_reference(missions: Mapping[str, Sequence[str]], paper_catalog: Mapping[str, Any]) -> dict:
    """The paper's fixed tour (Sec. IV-A) as {order "P1-P2-...", fuel_kg, budget_pct} from the ``paper:
    catalog`` slice (``tour_missions``, ``tour_fuel_kg``, ``tour_budget_pct``) and mission id ->
    [origin, target]; {} when a mission is unknown."""
    mids = list(paper_catalog.get("tour_missions", []))
    if not mids or any(m not in missions for m in mids):
        return {}
    order = [missions[mids[0]][0]] + [missions[m][1] for m in mids]
    return {"order": order_name(order), "fuel_kg": paper_catalog.get("tour_fuel_kg"),
            "budget_pct": paper_catalog.get("tour_budget_pct")}
