"""Benchmark of the tour order search: ``python -m hoplib.bench.tour [--sizes 5 8 10] [--k 3]``.

For each size n, on synthetic catalog-like cost matrices, prints the median wall time (ms), search nodes
expanded and pruned of :func:`hoplib.tour.search.k_best_orders` with each bound (Held-Karp completion,
cheapest entering edge, none = partial cost only) and of the full enumeration
(:func:`hoplib.tour.search.brute_force_orders`, all (n-1)! orders costed and sorted), and checks that every
search returns the enumeration's K best costs.  Cost matrices: sites at random points of an ellipsoid
of Eros's size (17 x 6 x 6 km semi-axes), hop fuel 0.9 kg + 0.15 kg sqrt(chord / km), times a
log-normal factor (sigma 0.15) per ordered pair, so the matrix is asymmetric like the catalog's
(1.0 to 2.1 kg per hop).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from hoplib.tour.search import brute_force_orders, k_best_orders

__all__ = ["synthetic_costs", "run", "main"]


def synthetic_costs(n: int, seed: int) -> np.ndarray:
    """(n, n) catalog-like hop fuel, kg (see the module docstring); zero diagonal."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    p = d / np.linalg.norm(d, axis=1)[:, None] * np.array([17.0, 6.0, 6.0])
    chord = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    c = (0.9 + 0.15 * np.sqrt(chord)) * rng.lognormal(0.0, 0.15, (n, n))
    np.fill_diagonal(c, 0.0)
    return c


def run(sizes: list[int], k: int, matrices: int) -> list[dict]:
    """One row per (n, bound): median wall s, median expanded / pruned nodes; raises if a bound's K best
    costs differ from the enumeration's."""
    rows = []
    for n in sizes:
        per: dict[str, list] = {b: [] for b in ("held_karp", "min_in", "none", "enumerate")}
        for m in range(matrices):
            c = synthetic_costs(n, 1000 * n + m)
            t0 = time.perf_counter()
            every = brute_force_orders(c, 0)
            per["enumerate"].append((time.perf_counter() - t0, len(every), 0))
            ref = [o[0] for o in every[:k]]
            for bound in ("none", "min_in", "held_karp"):
                t0 = time.perf_counter()
                res = k_best_orders(c, 0, k, bound)
                wall = time.perf_counter() - t0
                costs = [o[0] for o in res.orders]
                if not np.allclose(costs, ref, atol=1e-12):
                    raise AssertionError(f"n={n} matrix {m}: bound {bound} gave {costs}, enumeration {ref}")
                per[bound].append((wall, res.expanded, res.pruned))
        for bound, vals in per.items():
            rows.append({"n": n, "orders": math.factorial(n - 1), "bound": bound, "k": k,
                         "wall_ms": 1e3 * statistics.median(v[0] for v in vals),
                         "expanded": int(statistics.median(v[1] for v in vals)),
                         "pruned": int(statistics.median(v[2] for v in vals)), "matrices": len(vals)})
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hoplib.bench.tour", description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[5, 8, 10], help="numbers of sites")
    p.add_argument("--k", type=int, default=3, help="orders kept (K best)")
    p.add_argument("--matrices", type=int, default=5, help="random cost matrices per size")
    a = p.parse_args(argv)
    rows = run(a.sizes, a.k, a.matrices)
    print(f"K = {a.k} best orders from site 0, median over {a.matrices} synthetic catalog-like matrices")
    print(f"{'n':>3} {'(n-1)!':>8} {'bound':>10} {'wall ms':>10} {'expanded':>10} {'pruned':>9}")
    for r in rows:
        print(f"{r['n']:>3} {r['orders']:>8} {r['bound']:>10} {r['wall_ms']:>10.2f} {r['expanded']:>10} "
              f"{r['pruned']:>9}")
    print("every bound returned the enumeration's K best costs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
