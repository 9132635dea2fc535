"""Benchmark of the SCP loop: ``python -m hoplib.bench.scp [--grid GRID.parquet] [--missions M01,M03]``.

Prints, for N = scp.n_intervals (300) on straight-line references:
- the one-time set-up per process (subproblem index structures, surface index of the nearest-facet
  queries, first Clarabel solve),
- median time per SCP iteration: Clarabel solve, and total (gravity at the midpoints, nearest
  facets, FOH discretization, assembly, solve, defect), per mission,
- the split of one iteration into its parts (medians of repeated calls, same run),
- Clarabel tolerance variants (solve time ratio to the defaults and the change in the objective),
- with ``--quality``: fuel, iterations (+ polish passes), exact cruise clearance and the open-loop
  RK4 replay miss on the exact polyhedron, from the straight line and from bo_warmstart seed 0.
Gravity: the exact polyhedron unless a saved grid is given (``--grid``).  The shape and the
config are found through HOPLIB_DATA_DIR and ``config/config.yaml``.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numpy as np

from hoplib.body import load_shape, mission_catalog
from hoplib.config import BodyParams, SCPSettings, Spacecraft, load_config

TF_H = {"M01": 4.0, "M03": 1.5, "M08": 1.5, "M13": 2.5}


def _find(name: str) -> Path:
    for d in os.environ.get("HOPLIB_DATA_DIR", "").split(":"):
        if d and (Path(d) / name).is_file():
            return Path(d) / name
    raise SystemExit(f"set HOPLIB_DATA_DIR to the folder holding {name}")


def _median_time(f, n: int = 7) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(Path(__file__).resolve().parents[3] / "config" / "config.yaml"))
    ap.add_argument("--grid", default=None, help="saved GravityGrid (else exact polyhedral gravity)")
    ap.add_argument("--missions", default="M01,M03")
    ap.add_argument("--quality", action="store_true",
                    help="also tabulate fuel, iterations, exact clearance and open-loop RK4 replay miss "
                         "on the exact polyhedron, from the straight line and from bo_warmstart seed 0")
    ap.add_argument("--polish", type=int, default=1, help="polish passes after convergence (solve_hop)")
    args = ap.parse_args(argv)

    t_import = time.perf_counter()
    from hoplib.geometry import nearest_facet
    from hoplib.gravity import PolyhedralGravity
    from hoplib.scp import ClarabelSubproblem, get_subproblem, solve_hop, subproblem_data

    t_import = time.perf_counter() - t_import
    cfg = load_config(args.config)
    sc = Spacecraft.from_config(cfg["spacecraft"])
    st = SCPSettings.from_config(cfg["scp"])
    bp = BodyParams.from_config(cfg["body"])
    shape = load_shape(_find(cfg["data"]["shape"]))
    cat = mission_catalog(shape, cfg["sites_km"], cfg["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    exact = PolyhedralGravity(shape, bp.density_kg_m3)
    if args.grid:
        from hoplib.gravity_grid import GravityGrid

        grav, gname = GravityGrid.load(args.grid, exact), "grid"
    else:
        grav, gname = exact, "exact"
    N = st.n_intervals
    t0 = math.sqrt(1.0 / sc.u_max_kms2)
    key = (N, bp.omega_rad_s * t0, math.cos(math.radians(st.glide_slope_deg)), st.pointing_cos,
           st.w_virtual, st.w_slack)

    print(f"SCP benchmark: N = {N}, gravity = {gname}, Clarabel direct assembly")
    print(f"{'one-time set-up per process':44s} {'s':>9s}")
    print(f"{'  import scp/geometry/gravity':44s} {t_import:9.3f}")
    t = time.perf_counter()
    get_subproblem(*key)
    print(f"{'  subproblem structures (per N)':44s} {time.perf_counter() - t:9.3f}")
    m = cat["M01"]
    rbar = np.linspace(m.origin.position, m.target.position, N + 1)
    t = time.perf_counter()
    nearest_facet(shape, rbar)
    print(f"{'  surface index (first nearest-facet query)':44s} {time.perf_counter() - t:9.3f}")
    t = time.perf_counter()
    mid = 0.5 * (rbar[:-1] + rbar[1:])
    pts = np.vstack([rbar, mid])  # what one SCP iteration evaluates: nodes and interval midpoints
    g, J = grav.field(mid)
    print(f"{'  first gravity evaluation (300 points)':44s} {time.perf_counter() - t:9.3f}")

    zdry = math.log(sc.m_dry_kg / sc.m_wet_kg)
    h = 4.0 * 3600.0 / N / t0
    _, fn, fc, _ = nearest_facet(shape, rbar)

    def data():
        return subproblem_data(rbar, np.linspace(0, zdry, N + 1), g, J, m.origin.position, m.target.position,
                               m.origin.normal, m.target.normal, fn, fc, h, t0, sc.u_max_kms2, sc.v_ex_kms,
                               zdry, st.d_safe_km, st.glide_radius_km, 20.0, bp.omega_rad_s * t0)

    d = data()
    sub: ClarabelSubproblem = get_subproblem(*key)
    t = time.perf_counter()
    sub.solve(d)
    print(f"{'  first Clarabel solve':44s} {time.perf_counter() - t:9.3f}")

    print()
    print(f"{'one iteration, parts (median of 7)':44s} {'s':>9s}")
    parts = {
        "gravity field at 601 nodes + midpoints": lambda: grav.field(pts),
        "nearest facets of 301 nodes": lambda: nearest_facet(shape, rbar),
        "FOH discretization + data": data,
        "assembly (A, b, cones)": lambda: sub.assemble(d),
        "Clarabel solve (incl. set-up)": lambda: sub.solve(d),
    }
    tp = {k: _median_time(f) for k, f in parts.items()}
    for k, v in tp.items():
        print(f"  {k:42s} {v:9.4f}")

    print()
    print(f"{'mission':8s} {'tf h':>5s} {'status':>10s} {'iters':>5s} {'fuel kg':>8s} {'solve s':>8s} "
          f"{'total s':>8s} {'wall s':>7s}")
    for mid_ in args.missions.split(","):
        m = cat[mid_]
        tf = TF_H.get(mid_, 2.0)
        ref = np.linspace(m.origin.position, m.target.position, N + 1)
        t = time.perf_counter()
        sol = solve_hop(m.origin.position, m.target.position, m.origin.normal, m.target.normal, tf * 3600.0,
                        ref, None, grav, shape, sc, st, bp.omega_rad_s, replay=False)
        wall = time.perf_counter() - t
        ms = float(np.median([r["solve_s"] for r in sol.log]))
        mt = float(np.median([r["total_s"] for r in sol.log]))
        print(f"{mid_:8s} {tf:5.2f} {sol.status:>10s} {sol.iterations:5d} {sol.fuel_kg:8.4f} {ms:8.4f} "
              f"{mt:8.4f} {wall:7.2f}")

    if args.quality:
        from hoplib.dynamics import replay
        from hoplib.warmstart import bo_warmstart, straight_line

        print()
        print(f"quality (gravity {gname} in the SCP, replay: RK4 FOH, 2 substeps, exact polyhedron)")
        print(f"{'mission':8s} {'init':5s} {'tf h':>5s} {'status':>10s} {'iters':>7s} {'fuel kg':>8s} "
              f"{'clr m':>7s} {'miss m':>7s} {'vmiss mm/s':>10s}")
        for mid_ in args.missions.split(","):
            m = cat[mid_]
            tf_s = TF_H.get(mid_, 2.0) * 3600.0
            r0, rf = m.origin.position, m.target.position
            for init in ("line", "bo"):
                if init == "line":
                    ref, vref = straight_line(r0, rf, tf_s, N + 1)
                else:
                    ws = bo_warmstart(r0, rf, tf_s, grav, shape, dict(cfg["warmstart"]), sc,
                                      bp.omega_rad_s, 0)
                    ref, vref = ws.reference(N + 1)
                sol = solve_hop(r0, rf, m.origin.normal, m.target.normal, tf_s, ref, None, grav, shape, sc,
                                st, bp.omega_rad_s, v_ref=vref, replay=False, polish=args.polish)
                miss, vmiss, _, _ = replay(sol, exact, substeps=2)
                its = f"{sol.iterations}+{len(sol.log) - sol.iterations}"
                print(f"{mid_:8s} {init:5s} {tf_s / 3600:5.2f} {sol.status:>10s} {its:>7s} "
                      f"{sol.fuel_kg:8.4f} {sol.min_clearance_cruise_km * 1e3:7.1f} {miss * 1e3:7.2f} "
                      f"{vmiss * 1e6:10.2f}")

    print()
    print("Clarabel tolerance variants on the M01 first subproblem (ratio to defaults, same run)")
    base_t = _median_time(lambda: sub.solve(d), 5)
    base = sub.solve(d)[2]["objective"]
    for opts in ({"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
                 {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-6},
                 {"direct_solve_method": "faer"}):
        try:
            tt = _median_time(lambda o=opts: sub.solve(d, **o), 5)
            obj = sub.solve(d, **opts)[2]["objective"]
            print(f"  {str(opts):62s} time x{tt / base_t:5.2f}  objective change {obj - base:+.2e}")
        except Exception as exc:  # noqa: BLE001 - an unsupported option is reported, not fatal
            print(f"  {str(opts):62s} unavailable: {exc}")


if __name__ == "__main__":
    main()
