"""Benchmark of the closed-loop Monte Carlo kernel: ``python -m hoplib.bench.montecarlo``.

Options: ``--trajectory PATH`` (a selected-trajectory table; default: a synthetic, dynamically
consistent P1 -> P3 reference, a Bezier arc with its inverse-dynamics thrust on the exact
gravity, N = 300, t_f = 2 h), ``--grid PATH`` (gravity grid Parquet; default
resources/gravity_grid.parquet if present), ``--runs N`` (default 500).

Prints runs/s of the numba ``prange`` kernel (RK4 at dt/5, PD tracker, cruise clearance audit) on
the gravity grid and on the exact polyhedral gravity, their ratio, and the projected wall time of
the paper's 100,000 runs (200 trajectories x 500).  NUMBA_NUM_THREADS sets the thread count.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from numba import get_num_threads


def _find(name: str) -> Path:
    from hoplib.data import DataError, find_file

    try:
        return find_file(name)
    except DataError as exc:
        raise SystemExit(str(exc)) from None


def _synthetic(shape, gravity, omega: float):
    """P1 -> P3 quadratic Bezier over a control point 8 km above, t_f = 2 h, u from inverse dynamics."""
    from types import SimpleNamespace

    from hoplib.warmstart import bezier_curve, required_control

    P0 = np.array([-0.116, -3.076, 0.942])
    P2 = np.array([15.032, -3.657, 0.466])
    P1 = 0.5 * (P0 + P2) + np.array([0.0, -4.0, 12.0])
    tf, N = 7200.0, 300
    r, dr, ddr = bezier_curve(P0, P1, P2, N + 1)
    v, a = dr / tf, ddr / tf**2
    g, _ = gravity.field(r)
    u = required_control(r, v, a, g, omega)
    m = 250.0 - 30.0 * np.linspace(0.0, 1.0, N + 1) * 0.05
    return SimpleNamespace(t=np.linspace(0.0, tf, N + 1), r=r, v=v, u=u, m=m, seed=0, mission_id="BENCH")


def _time(ref, grav, settings, dr0, xi, surface, reps=1):
    from hoplib.dynamics.tracker import TrackingProblem, simulate

    problem = TrackingProblem(3.312e-4, 0.01, settings, 0.8)
    simulate(ref, grav, problem, dr0[:2], xi[:2], surface)  # compile / warm
    t0 = time.perf_counter()
    for _ in range(reps):
        out = simulate(ref, grav, problem, dr0, xi, surface)
    return (time.perf_counter() - t0) / reps, out


def main(argv: list[str] | None = None) -> None:
    from hoplib.config import schema_defaults
    from hoplib.dynamics.tracker import TrackerSettings, draw_dispersions, reference_from_solution
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import surface_index
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.studies import read_trajectory

    ap = argparse.ArgumentParser(prog="python -m hoplib.bench.montecarlo")
    ap.add_argument("--trajectory", type=Path)
    ap.add_argument("--grid", type=Path, default=Path("resources/gravity_grid.parquet"))
    ap.add_argument("--runs", type=int, default=500)
    ap.add_argument("--exact-runs", type=int, default=20, help="runs re-flown on the exact gravity")
    args = ap.parse_args(argv)

    shape = load_shape(_find("eros001708.tab"))
    exact = PolyhedralGravity(shape, 2670.0)
    surf = surface_index(shape)
    sol = read_trajectory(args.trajectory) if args.trajectory else _synthetic(shape, exact, 3.312e-4)
    ref = reference_from_solution(sol)
    st = TrackerSettings.from_config({**schema_defaults("montecarlo"), "runs": args.runs})
    n = ref.n_intervals * st.substeps
    dr0, xi = draw_dispersions("M01", 0, args.runs, n, st)
    rows = []
    grid_rate = None
    if args.grid.is_file():
        from hoplib.models.gravity.grid.store import load_grid

        grid = load_grid(args.grid, exact)
        dt, out = _time(ref, grid, st, dr0, xi, surf)
        grid_rate = args.runs / dt
        rows.append(("grid", args.runs, dt, grid_rate, float(np.mean(out["miss_m"]))))
    k = min(args.exact_runs, args.runs)
    dt, out = _time(ref, exact, st, dr0[:k], xi[:k], surf)
    exact_rate = k / dt
    rows.append(("exact", k, dt, exact_rate, float(np.mean(out["miss_m"]))))
    print(f"closed-loop Monte Carlo, N = {ref.n_intervals}, RK4 steps = {n}, threads = {get_num_threads()}, "
          f"reference = {args.trajectory or 'synthetic P1->P3 Bezier'}")
    print(f"{'gravity':8s} {'runs':>6s} {'wall s':>9s} {'runs/s':>10s} {'mean miss m':>12s}")
    for name, r, w, rate, miss in rows:
        print(f"{name:8s} {r:6d} {w:9.3f} {rate:10.1f} {miss:12.4f}")
    if grid_rate is not None:
        print(f"grid / exact speed ratio: {grid_rate / exact_rate:.1f}")
        print(f"projected 100,000 runs on the grid: {1e5 / grid_rate / 60:.1f} min")
    else:
        hours = 1e5 / exact_rate / 3600
        print(f"(no grid at {args.grid}; projected 100,000 runs on exact gravity: {hours:.1f} h)")


if __name__ == "__main__":
    main()
