"""Benchmark of the surface-distance queries: ``python -m hoplib.bench.geometry [shape.tab]``.

Prints points/s (and ratios measured in the same run) of
- ``signed_clearance`` (numba, parallel, BVH + grid seed) vs ``trimesh.proximity.signed_distance``
  on the same points,
- the njit point kernel ``SurfaceIndex.kernel`` called in a serial njit loop,
- the audit kernel ``SurfaceIndex.bounded_kernel`` (cutoff 0.15 km) in a serial njit loop,
and the SurfaceIndex build time.  The shape is found through HOPLIB_DATA_DIR unless given.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from hoplib.models.body import Shape, load_shape
from hoplib.models.geometry import SurfaceIndex, signed_clearance, surface_index


def _find_shape(argv: list[str]) -> Path:
    from hoplib.data import DataError, find_file

    if argv:
        return Path(argv[0])
    try:
        return find_file("eros001708.tab")
    except DataError as exc:
        raise SystemExit(f"give the shape file as argument, or: {exc}") from None


def _points(shape: Shape, n: int, seed: int = 0) -> np.ndarray:
    """Trajectory-like mix: half uniform in the body box padded by 3 km, half within 0-2 km of
    random surface points along the facet normal (both sides)."""
    rng = np.random.default_rng(seed)
    v, f = shape.vertices, shape.faces
    a = rng.uniform(v.min(0) - 3.0, v.max(0) + 3.0, (n // 2, 3))
    fi = rng.integers(0, len(f), n - n // 2)
    bary = rng.dirichlet([1.0, 1.0, 1.0], len(fi))
    h = rng.uniform(-0.5, 2.0, (len(fi), 1))
    s = np.einsum("ij,ijk->ik", bary, v[f[fi]]) + shape.face_normals[fi] * h
    return np.concatenate([a, s])


def _make_loop(kern):
    @njit
    def loop(P, *args):
        out = np.empty(P.shape[0])
        for i in range(P.shape[0]):
            out[i] = kern(*args, P[i, 0], P[i, 1], P[i, 2])
        return out

    return loop


def _make_bounded_loop(kern):
    @njit
    def loop(P, cutoff, *args):
        out = np.empty(P.shape[0])
        for i in range(P.shape[0]):
            out[i] = kern(*args, P[i, 0], P[i, 1], P[i, 2], cutoff)
        return out

    return loop


def _rate(fn, n: int, repeat: int = 3) -> tuple[float, float]:
    """(points per wall-clock second, CPU microseconds per point summed over threads); best of repeat."""
    best, cpu = np.inf, np.inf
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        best = min(best, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return n / best, cpu / n * 1e6


def main(argv: list[str] | None = None) -> None:
    import numba
    import trimesh

    path = _find_shape(sys.argv[1:] if argv is None else argv)
    shape = load_shape(path)
    t = time.perf_counter()
    SurfaceIndex(shape)  # compiled now; time a second, warm build below
    t = time.perf_counter()
    si = SurfaceIndex(shape)
    build_s = time.perf_counter() - t
    surface_index(shape)
    n_tm, n_big = 20_000, 400_000
    P = _points(shape, n_tm)
    Pb = _points(shape, n_big, seed=1)
    mesh = trimesh.Trimesh(shape.vertices, shape.faces, process=False)

    signed_clearance(shape, P[:10])
    loop = _make_loop(si.kernel)
    bloop = _make_bounded_loop(si.bounded_kernel)
    loop(P[:10], *si.kernel_args)
    bloop(P[:10], 0.15, *si.kernel_args)

    r_tm = _rate(lambda: trimesh.proximity.signed_distance(mesh, P), n_tm, repeat=1)
    r_ours_same = _rate(lambda: signed_clearance(shape, P), n_tm)
    r_ours_big = _rate(lambda: signed_clearance(shape, Pb), n_big)
    r_kern = _rate(lambda: loop(Pb, *si.kernel_args), n_big)
    r_bound = _rate(lambda: bloop(Pb, 0.15, *si.kernel_args), n_big)
    d = signed_clearance(shape, P)
    ref = -trimesh.proximity.signed_distance(mesh, P)
    dmax = float(np.max(np.abs(np.abs(d) - np.abs(ref))))
    near = float(np.mean(np.abs(signed_clearance(shape, Pb)) < 0.15))

    print(f"shape {path.name}: {len(shape.faces)} facets, BVH {si.n_nodes} nodes, grid {si.grid_shape} "
          f"@ {si.grid_spacing_km * 1e3:.0f} m, build {build_s:.2f} s; "
          f"numba threads {numba.get_num_threads()}")
    print(f"{'query':52s} {'points':>8s} {'points/s':>12s} {'ratio':>8s} {'CPU us/pt':>10s}")
    rows = [
        ("trimesh.proximity.signed_distance", n_tm, r_tm),
        ("hoplib signed_clearance (same points)", n_tm, r_ours_same),
        ("hoplib signed_clearance", n_big, r_ours_big),
        ("njit kernel, serial loop", n_big, r_kern),
        (f"njit bounded kernel (cutoff 150 m, {near:.0%} near), serial", n_big, r_bound),
    ]
    for name, n, (r, c) in rows:
        print(f"{name:52s} {n:8d} {r:12.3g} {r / r_tm[0]:8.1f} {c:10.2f}")
    print("ratio = points/s over trimesh's points/s, same run; CPU us/pt sums all threads")
    print(f"max | |phi| - |trimesh| | on the {n_tm} points: {dmax:.2e} km "
          "(trimesh's accelerated query can miss the nearest facet near edges)")


if __name__ == "__main__":
    main()
