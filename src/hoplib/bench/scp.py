"""Benchmark of the SCP loop: ``python -m hoplib.bench.scp [--grid GRID.parquet] [--missions M01,M03]``.

Prints, for N = scp.n_intervals (300) on straight-line references, all in one run:
- the one-time set-up per process (surface indexes of the gravity and the clearance meshes, first solve);
- the split of one iteration into its parts (medians of repeated calls) for the paper and the safe
  formulation;
- the time of one SCP iteration (linearization + solve) with each clearance mesh (1708, 7790,
  22540 plates, safe formulation), as a ratio to the 1708-plate mesh;
- per mission: status, iterations, fuel, dense flown clearance on the audit shape and the replay
  miss of both formulations (with ``--quality``, also from bo_warmstart seed 0).
Gravity: the exact polyhedron unless a saved grid is given (``--grid``).  The shapes and the
config are found through HOPLIB_DATA_DIR and ``config/config.yaml``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from hoplib.config import BodyParams, SCPSettings, Spacecraft, load_config
from hoplib.models.body import load_shape, mission_catalog

TF_H = {"M01": 4.0, "M03": 1.5, "M08": 1.5, "M13": 2.5}
MESHES = ("eros001708.tab", "eros007790.tab", "eros022540.tab")


def find_data_file(name: str) -> Path:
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


def _iteration_parts(ctx: dict, name: str, clearance) -> dict[str, float]:
    """Median times (s) of the parts of one iteration of formulation ``name`` on ``clearance``."""
    from hoplib.scp import Formulation, HopModels, HopSolver, Reference, build_data, families, solve_clarabel
    from hoplib.scp.linearize import clearance_model
    from hoplib.scp.subproblem import assemble, layout_of

    f = Formulation.from_settings(dataclasses.replace(ctx["st"], formulation=name))
    solver = HopSolver(ctx["problem"], HopModels(ctx["grav"], clearance), f)
    state = solver.initial_state(Reference(ctx["line"]))
    d = build_data(solver.problem, f, state.ref, clearance, 20.0)
    fams = families(f.cos_alpha, f.pointing_cos)
    pts = np.vstack([ctx["line"], ctx["line"][:-1]] + ([ctx["line"][:-1]] * (f.interior_points)))
    parts = {
        "gravity samples": lambda: solver.sample(ctx["line"], np.zeros_like(ctx["line"])),
        f"clearance model ({len(pts)} points)": lambda: clearance_model(
            clearance, pts[: len(d.clear_n)], f.clearance_linearization, f.d_safe_km),
        "linearization (FOH, clearance, data)": lambda: build_data(solver.problem, f, state.ref, clearance,
                                                                   20.0),
        "assembly (A, b, cones)": lambda: assemble(fams, layout_of(d), d),
        "Clarabel solve (incl. set-up)": lambda: solve_clarabel(fams, d, f.weights),
    }
    return {k: _median_time(fn) for k, fn in parts.items()}


def bench_context(args) -> dict:
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.scp import HopProblem

    cfg = load_config(args.config)
    sc = Spacecraft.from_config(cfg["spacecraft"])
    st = SCPSettings.from_config(cfg["scp"])
    bp = BodyParams.from_config(cfg["body"])
    shape = load_shape(find_data_file(cfg["data"]["shape"]))
    cat = mission_catalog(shape, cfg["sites_km"], cfg["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    exact = PolyhedralGravity(shape, bp.density_kg_m3)
    grav = exact
    if args.grid:
        from hoplib.models.gravity.grid.store import load_grid

        grav = load_grid(args.grid, exact)
    m = cat["M01"]
    N = st.n_intervals
    sites = (m.origin.position, m.origin.normal, m.target.position, m.target.normal)
    problem = HopProblem.build(sites, 4.0 * 3600.0, N, sc, bp.omega_rad_s, "M01")
    return {"cfg": cfg, "sc": sc, "st": st, "bp": bp, "shape": shape, "cat": cat, "exact": exact,
            "grav": grav,
            "problem": problem, "line": np.linspace(m.origin.position, m.target.position, N + 1),
            "gname": "grid" if args.grid else "exact"}


def _setup_section(ctx: dict, meshes: dict) -> None:
    from hoplib.models.geometry import surface_index

    print(f"{'one-time set-up per process':48s} {'s':>9s}")
    for name in MESHES:
        t = time.perf_counter()
        meshes[name] = load_shape(find_data_file(name))
        surface_index(meshes[name])
        print(f"  {'load + surface index ' + name:46s} {time.perf_counter() - t:9.3f}")


def _parts_section(ctx: dict, meshes: dict) -> None:
    print()
    print(f"{'one iteration, parts (median of 7)':48s} {'paper s':>9s} {'safe s':>9s}")
    a = _iteration_parts(ctx, "paper", ctx["shape"])
    b = _iteration_parts(ctx, "safe", meshes[MESHES[-1]])
    for (ka, va), (kb, vb) in zip(a.items(), b.items(), strict=True):
        label = ka if ka == kb else f"{ka.split(' (')[0]} (paper/safe points)"
        print(f"  {label:46s} {va:9.4f} {vb:9.4f}")


def _mesh_section(ctx: dict, meshes: dict) -> None:
    from hoplib.scp import Formulation, HopModels, HopSolver, Reference

    print()
    print("one SCP iteration (linearization + Clarabel) per clearance mesh, safe formulation, median of 7")
    f = Formulation.from_settings(dataclasses.replace(ctx["st"], formulation="safe"))
    base = None
    for name in MESHES:
        solver = HopSolver(ctx["problem"], HopModels(ctx["grav"], meshes[name]), f)
        ref = Reference(ctx["line"])

        def one(solver=solver, ref=ref):
            solver.step(solver.initial_state(ref))

        one()
        t = _median_time(one)
        base = base or t
        print(f"  {name:24s} {len(meshes[name].faces):6d} plates {t:8.4f} s   x{t / base:5.2f}")


def _mission_section(ctx: dict, meshes: dict, missions: list[str], quality: bool) -> None:
    from hoplib.models.geometry import project_site
    from hoplib.scp import HopModels, HopProblem, Reference, solve_hop
    from hoplib.warmstart import WarmStartLeg, bo_warmstart

    fine = meshes[MESHES[-1]]
    st, sc, bp = ctx["st"], ctx["sc"], ctx["bp"]
    print()
    print(f"per mission (gravity {ctx['gname']} in the SCP; audit on {MESHES[-1]}, replay RK4 on the "
          "exact polyhedron)")
    print(f"{'mission':8s} {'form':6s} {'init':5s} {'tf h':>5s} {'status':>14s} {'iters':>5s} "
          f"{'fuel kg':>8s} "
          f"{'flown clr m':>11s} {'miss m':>7s} {'wall s':>7s}")
    for mid in missions:
        m = ctx["cat"][mid]
        tf_s = TF_H.get(mid, 2.0) * 3600.0
        for form in ("paper", "safe"):
            o, t_ = m.origin, m.target
            if form == "safe":
                o = project_site(fine, o, st.site_normal_radius_km)
                t_ = project_site(fine, t_, st.site_normal_radius_km)
            models = HopModels(ctx["grav"], ctx["shape"] if form == "paper" else fine, fine, ctx["exact"])
            prob = HopProblem.build((o.position, o.normal, t_.position, t_.normal), tf_s, st.n_intervals, sc,
                                    bp.omega_rad_s, mid, 0)
            inits = ("line", "bo") if quality else ("line",)
            for init in inits:
                if init == "line":
                    ref = Reference(np.linspace(o.position, t_.position, st.n_intervals + 1), init="line")
                else:
                    leg = WarmStartLeg(m.origin.position, m.target.position, tf_s, bp.omega_rad_s)
                    ws = bo_warmstart(leg, ctx["grav"], ctx["shape"], dict(ctx["cfg"]["warmstart"]), sc, 0)
                    r, v = ws.reference(st.n_intervals + 1)
                    ref = Reference(r, v, None, "bo")
                t = time.perf_counter()
                sol = solve_hop(prob, ref, models, dataclasses.replace(st, formulation=form))
                wall = time.perf_counter() - t
                a = sol.audit
                print(f"{mid:8s} {form:6s} {init:5s} {tf_s / 3600:5.2f} {sol.status:>14s} "
                      f"{sol.iterations:5d} {sol.fuel_kg:8.4f} "
                      f"{a.get('audit_min_flown_cruise_km', np.nan) * 1e3:11.1f} "
                      f"{sol.replay_miss_km * 1e3:7.2f} {wall:7.2f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(Path(__file__).resolve().parents[3] / "config" / "config.yaml"))
    ap.add_argument("--grid", default=None, help="saved GravityGrid (else exact polyhedral gravity)")
    ap.add_argument("--missions", default="M01,M03")
    ap.add_argument("--quality", action="store_true", help="also solve from bo_warmstart seed 0")
    args = ap.parse_args(argv)
    ctx = bench_context(args)
    print(f"SCP benchmark: N = {ctx['st'].n_intervals}, gravity = {ctx['gname']}, Clarabel direct assembly")
    meshes: dict = {}
    _setup_section(ctx, meshes)
    _parts_section(ctx, meshes)
    _mesh_section(ctx, meshes)
    _mission_section(ctx, meshes, [m for m in args.missions.split(",") if m], args.quality)


if __name__ == "__main__":
    main()
