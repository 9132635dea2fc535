"""Order search on catalog costs (pure): the K cheapest visiting orders by branch and bound, the exact
Held-Karp completion table, brute-force enumeration, and the per-leg choice under a total-time budget.
Costs kg, times h."""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TourError", "SearchResult", "order_cost", "brute_force_orders", "completion_table",
           "k_best_orders", "budget_choice"]


class TourError(ValueError):
    """Bad tour input: unknown start site, a missing hop, an infeasible time budget, an empty tank."""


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


def min_in_bound(c: np.ndarray, j: int, unvisited: Sequence[int]) -> float:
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
        return min_in_bound(c, j, unv) if bound == "min_in" else 0.0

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
