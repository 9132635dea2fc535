"""Gravity benchmarks: ``python -m hoplib.bench.gravity [--grid] [--shape eros001708.tab]``.

Without ``--grid``: points/s of ``PolyhedralGravity.field`` (g + J) and of polyhedral-gravity's cached
``GravityEvaluable`` (potential + g + second derivatives) on the same points in the same run, their ratio,
the largest differences between the two, and the time of an exact evaluation at 300 points.

With ``--grid``: builds the :class:`hoplib.models.gravity.grid.field.GravityGrid` (build time, nodes, memory,
Parquet size),
measures single-point kernel evaluations/s in a serial njit loop (trajectory-like coherent points and random
points), the fraction of points 0-40 km out that fall back to exact gravity, and the error table vs direct
evaluation binned by signed clearance (hoplib.models.geometry) over the points the grid serves.
The shape is found through HOPLIB_DATA_DIR unless given.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from hoplib.models.body import Shape, load_shape
from hoplib.models.gravity.polyhedron import PolyhedralGravity


def _find_shape(arg: str | None) -> Path:
    from hoplib.data import DataError, find_file

    if arg:
        return Path(arg)
    try:
        return find_file("eros001708.tab")
    except DataError as exc:
        raise SystemExit(f"give --shape, or: {exc}") from None


def surface_points(shape: Shape, n: int, alt_lo: float, alt_hi: float, seed: int) -> np.ndarray:
    """Random points on random faces pushed out along the normal by a log-uniform height in [lo, hi] km."""
    rng = np.random.default_rng(seed)
    f = rng.integers(0, len(shape.faces), n)
    w = rng.dirichlet(np.ones(3), n)
    base = np.einsum("ni,nij->nj", w, shape.face_vertices[f])
    h = np.exp(rng.uniform(np.log(alt_lo), np.log(alt_hi), n))
    return base + h[:, None] * shape.face_normals[f]


def _best(fn, repeat: int = 3) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts)


def bench_exact(shape: Shape, density: float, n: int = 20_000) -> None:
    import polyhedral_gravity as pg

    grav = PolyhedralGravity(shape, density)
    P = surface_points(shape, n, 0.05, 100.0, seed=0)
    grav.field(P[:32])
    t_h = _best(lambda: grav.field(P), 2)
    poly = pg.Polyhedron(
        (shape.vertices, shape.faces),
        density * 1e9,
        integrity_check=pg.PolyhedronIntegrity.DISABLE,
        metric_unit=pg.MetricUnit.KILOMETER,
    )
    ev = pg.GravityEvaluable(poly)
    ev(P[:32])
    res = None

    def run():
        nonlocal res
        res = ev(P)

    t_p = _best(run, 2)
    gr = np.array([r[1] for r in res])
    t6 = np.array([r[2] for r in res])
    Jr = np.stack([t6[:, [0, 3, 4]], t6[:, [3, 1, 5]], t6[:, [4, 5, 2]]], axis=1)
    g, J = grav.field(P)
    eg = np.linalg.norm(g - gr, axis=1) / np.linalg.norm(gr, axis=1)
    eJ = np.linalg.norm(J - Jr, axis=(1, 2)) / np.linalg.norm(Jr, axis=(1, 2))
    # one thread each (robust against other load on the machine)
    import numba

    nthr = numba.get_num_threads()
    numba.set_num_threads(1)
    Q = P[:4000]
    t_h1 = _best(lambda: grav.field(Q), 2)
    numba.set_num_threads(nthr)
    t_p1 = _best(lambda: ev(Q, parallel=False), 2)
    P300 = P[:300]
    t300 = _best(lambda: grav.field(P300), 5)
    threads = os.environ.get("NUMBA_NUM_THREADS", "default")
    print(
        f"exact polyhedral gravity, {len(shape.faces)} faces, {n} points 50 m - 100 km, "
        f"NUMBA_NUM_THREADS={threads}"
    )
    print(f"{'evaluator':58s} {'points/s':>12s}")
    print(f"{'hoplib PolyhedralGravity.field (g + J)':58s} {n / t_h:12.0f}")
    print(f"{'polyhedral_gravity GravityEvaluable (cached), parallel':58s} {n / t_p:12.0f}")
    print(f"{'ratio hoplib / polyhedral_gravity (same run)':58s} {t_p / t_h:12.2f}")
    print(f"{'hoplib, 1 thread (4000 points)':58s} {len(Q) / t_h1:12.0f}")
    print(f"{'polyhedral_gravity GravityEvaluable, parallel=False':58s} {len(Q) / t_p1:12.0f}")
    print(f"{'ratio, 1 thread each':58s} {t_p1 / t_h1:12.2f}")
    print(f"max relative difference vs polyhedral_gravity: g {eg.max():.2e}, J {eJ.max():.2e}")
    print(f"exact field at 300 points: {t300 * 1e3:.2f} ms")
    print(f"volume {shape.volume:.4f} km^3, mu = G rho V = {grav.mu:.6e} km^3/s^2")


@njit(cache=True)
def _serial_loop(kernel, args, P, g, J):
    for i in range(P.shape[0]):
        kernel(*args, P[i, 0], P[i, 1], P[i, 2], g, J)


@dataclass(frozen=True)
class GridBench:
    """What to benchmark: density kg/m^3; fine spacing km, coarse box half extents (3,) km, coarse factor
    and fine band width (coarse cells); outer level factor and half extents (3,) km (None: no outer level);
    a saved grid to load instead of building (``load``) or a file to keep the built grid in (``save``)."""

    density: float
    spacing: float
    half_extent: Any
    coarse_factor: int
    band_cells: int
    outer_factor: int
    outer_half_extent: Any
    load: str | None
    save: str | None


def _grid_for_bench(grav: PolyhedralGravity, opts: GridBench):
    """(grid, build s, save s, load s, Parquet bytes): the saved grid loaded, or one built, saved, loaded."""
    from hoplib.models.gravity.grid.field import GravityGrid
    from hoplib.models.gravity.grid.layout import OuterLevel
    from hoplib.models.gravity.grid.store import load_grid, save_grid

    t0 = time.perf_counter()
    if opts.load:
        grid = load_grid(opts.load, grav)
        t_load = time.perf_counter() - t0
        disk = Path(opts.load).stat().st_size
        return grid, float(grid.meta["build_s"]["total"]), float("nan"), t_load, disk
    outer = None
    if opts.outer_half_extent is not None:
        outer = OuterLevel(opts.outer_half_extent, opts.outer_factor, None)
    grid = GravityGrid.build(grav, opts.spacing, opts.half_extent, coarse_factor=opts.coarse_factor,
                             band_cells=opts.band_cells, outer=outer)
    t_build = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as td:
        path = Path(opts.save) if opts.save else Path(td) / "grid.parquet"
        t0 = time.perf_counter()
        save_grid(grid, path)
        t_save = time.perf_counter() - t0
        disk = path.stat().st_size
        t0 = time.perf_counter()
        load_grid(path, grav)
        t_load = time.perf_counter() - t0
    return grid, t_build, t_save, t_load, disk


def _print_layout(grid, band_cells: int, times: tuple, disk: int) -> None:
    t_build, t_save, t_load = times
    nc, nf = grid.n_nodes
    print(
        f"gravity grid: fine {grid.fine.h:g} km near the surface (band {band_cells} coarse cells), "
        f"coarse {grid.hc:g} km, box lo {grid.lo.tolist()} km hi {grid.meta['bounds_hi_km']} km"
    )
    if grid.outer is not None:
        print(
            f"outer {grid.outer.h:g} km, box lo {grid.meta['outer_bounds_lo_km']} km "
            f"hi {grid.meta['outer_bounds_hi_km']} km, blend {grid.blend_km:g} km"
        )
    print(
        f"nodes: coarse {nc}, fine {nf}, outer {grid.n_outer_nodes}; memory {grid.nbytes / 2**20:.0f} MiB; "
        f"Parquet {disk / 2**20:.0f} MiB; "
        f"build {t_build:.1f} s ({grid.meta['build_s']}), save {t_save:.1f} s, load {t_load:.1f} s"
    )


def _errors_by_altitude(shape: Shape, grav: PolyhedralGravity, grid, n: int) -> np.ndarray:
    """Print the grid's relative g and J errors against direct evaluation by clearance bin and the
    fall-backs to exact gravity; returns the points (km) the grid served."""
    from hoplib.models.geometry import signed_clearance

    P = np.vstack(
        [
            surface_points(shape, n // 4, 0.001, 0.05, seed=0),
            surface_points(shape, n, 0.05, 1.0, seed=1),
            surface_points(shape, n // 2, 1.0, 40.0, seed=2),
            surface_points(shape, n // 4, 15.0, 40.0, seed=4),
        ]
    )
    alt = signed_clearance(shape, P)
    P, alt = P[alt >= 0.0], alt[alt >= 0.0]
    ge, Je = grav.field(P)
    gg, Jg, fb = grid.field_info(P)
    far = alt >= 15.0
    print(
        f"fall-backs to exact gravity, points 0-40 km out along the normals: {int(fb.sum())} of {len(P)} "
        f"({fb.mean():.2%}); beyond 15 km: {int(fb[far].sum())} of {int(far.sum())} ({fb[far].mean():.2%})"
    )
    P, alt, ge, Je, gg, Jg = (a[~fb] for a in (P, alt, ge, Je, gg, Jg))
    eg = np.linalg.norm(gg - ge, axis=1) / np.linalg.norm(ge, axis=1)
    eJ = np.linalg.norm(Jg - Je, axis=(1, 2)) / np.linalg.norm(Je, axis=(1, 2))
    print(f"error vs direct evaluation ({len(P)} points served by the grid, clearance >= 0)")
    print(f"{'clearance':>12s} {'n':>7s} {'g p99':>10s} {'g max':>10s} {'J p99':>10s} {'J max':>10s}")
    for a, b, lab in [
        (0.0, 0.05, "0-50 m"),
        (0.05, 0.1, "50-100 m"),
        (0.1, 1.0, "0.1-1 km"),
        (1.0, 5.0, "1-5 km"),
        (5.0, 15.0, "5-15 km"),
        (15.0, 1e9, "> 15 km"),
    ]:
        k = (alt >= a) & (alt < b)
        if k.any():
            print(
                f"{lab:>12s} {int(k.sum()):7d} {np.percentile(eg[k], 99):10.2e} {eg[k].max():10.2e} "
                f"{np.percentile(eJ[k], 99):10.2e} {eJ[k].max():10.2e}"
            )
    return P


def _throughput(grav: PolyhedralGravity, grid, P: np.ndarray) -> None:
    """Print the single-point kernel's serial rate along segments and in random order, and the batch
    field time of 300 points, grid against exact."""
    g = np.empty(3)
    J = np.empty((3, 3))
    rng = np.random.default_rng(3)
    ext = P[rng.permutation(len(P))[:20_000]]
    A = ext[rng.integers(0, len(ext), 600)]
    B = ext[rng.integers(0, len(ext), 600)]
    s = np.linspace(0.0, 1.0, 301)[:, None]
    T = np.ascontiguousarray((A[:, None, :] * (1 - s) + B[:, None, :] * s).reshape(-1, 3))
    _, _, fbT = grid.field_info(T)
    T = np.ascontiguousarray(T[~fbT])
    R = np.ascontiguousarray(T[rng.permutation(len(T))])
    _serial_loop(grid.kernel, grid.kernel_args, T[:8], g, J)
    tc = _best(lambda: _serial_loop(grid.kernel, grid.kernel_args, T, g, J))
    tr = _best(lambda: _serial_loop(grid.kernel, grid.kernel_args, R, g, J))
    print("single-point kernel, serial njit loop (1 core), points outside the body:")
    print(f"  along 600 straight 300-interval segments: {len(T) / tc:12.0f} evals/s")
    print(f"  same points in random order:             {len(R) / tr:12.0f} evals/s")
    P300 = T[:300]
    grid.field(P300)
    grav.field(P300)
    tg = _best(lambda: grid.field(P300), 20)
    te = _best(lambda: grav.field(P300), 5)
    print(f"300 points: exact field {te * 1e3:.2f} ms, grid field {tg * 1e3:.3f} ms (ratio {te / tg:.0f})")


def bench_grid(shape: Shape, opts: GridBench, n: int = 40_000) -> None:
    """Benchmark a gravity grid of ``shape`` (km) as ``opts`` says: layout, memory, build/save/load time,
    errors by clearance against direct evaluation (``n`` points 0-40 km out) and evaluation rates."""
    grav = PolyhedralGravity(shape, opts.density)
    grav.field(shape.vertices[:4] * 2)
    grid, t_build, t_save, t_load, disk = _grid_for_bench(grav, opts)
    _print_layout(grid, opts.band_cells, (t_build, t_save, t_load), disk)
    P = _errors_by_altitude(shape, grav, grid, n)
    _throughput(grav, grid, P)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m hoplib.bench.gravity")
    ap.add_argument("--grid", action="store_true", help="benchmark the gravity grid instead of exact gravity")
    ap.add_argument(
        "--shape", default=None, help="PDS plate model (default: eros001708.tab in HOPLIB_DATA_DIR)"
    )
    ap.add_argument("--density", type=float, default=2670.0, help="kg/m^3")
    ap.add_argument("--spacing", type=float, default=0.1, help="fine grid spacing, km")
    ap.add_argument("--half-extent", type=float, nargs=3, default=[24.0, 14.8, 12.8], help="coarse box, km")
    ap.add_argument("--outer-factor", type=int, default=2, help="outer spacing / coarse spacing")
    ap.add_argument(
        "--outer-half-extent", type=float, nargs=3, default=[40.0, 40.0, 40.0], help="outer box, km"
    )
    ap.add_argument("--no-outer", action="store_true", help="no outer level: fall back beyond the coarse box")
    ap.add_argument("--coarse-factor", type=int, default=4)
    ap.add_argument("--band-cells", type=int, default=2)
    ap.add_argument("--save", default=None, help="keep the built grid in this Parquet file")
    ap.add_argument("--load", default=None, help="benchmark a saved grid instead of building one")
    a = ap.parse_args(argv)
    shape = load_shape(_find_shape(a.shape))
    if a.grid:
        opts = GridBench(
            density=a.density,
            spacing=a.spacing,
            half_extent=a.half_extent,
            coarse_factor=a.coarse_factor,
            band_cells=a.band_cells,
            outer_factor=a.outer_factor,
            outer_half_extent=None if a.no_outer else a.outer_half_extent,
            load=a.load,
            save=a.save,
        )
        bench_grid(shape, opts)
    else:
        bench_exact(shape, a.density)


if __name__ == "__main__":
    main()
