"""``hoplib tour``: the cheapest visiting order of surface sites (:mod:`hoplib.tour`), its legs re-flown with
chained masses (kg); flight times in h."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.cli.checks import CLIError, parse_site, positive_arg, seed_arg, shape_path

_tour_budget = positive_arg("--budget", "hours")


def add_tour_parser(sub: Any) -> None:
    """``hoplib tour SITE SITE ... [--start SITE] -o DIR``: the tour planner (:mod:`hoplib.tour`; the
    budget in h)."""
    t = sub.add_parser("tour", help="cheapest visiting order of sites, legs flown with chained masses")
    t.add_argument("sites", nargs="+", metavar="SITE", help="site names (P1) or x,y,z in km")
    t.add_argument("--start", default=None, help="start site (default: the first SITE)")
    t.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    t.add_argument("--k", type=int, default=None, help="orders re-optimized (default: tour.k of the config)")
    t.add_argument("--budget", type=_tour_budget, default=None, metavar="HOURS",
                   help="total flight-time budget, h (default: none)")
    t.add_argument("--seed", type=seed_arg, default=None, help="seed of catalog hops and warm starts")
    t.add_argument("--init", choices=["bo", "line"], default=None, help="warm start of hops computed here")
    t.add_argument("--catalog", type=Path, default=None, metavar="FILE",
                   help="a catalog.parquet whose hops to use (its selected/ and sweep/ folders beside it)")
    t.add_argument("--config", type=Path, default=None, help="config YAML (default: config/config.yaml)")
    t.add_argument("--grid", type=Path, default=Path("resources/gravity_grid.parquet"),
                   help="gravity grid file (used when scp.gravity_source is grid, present and matching)")


def _tour_catalog(path: Path | None, cfg: dict, seed: int) -> dict | None:
    """The catalog slice of :func:`hoplib.run_tour`: the table and the trajectory files beside it."""
    from hoplib.mission.timegrid import tf_tag

    if path is None:
        return None
    if not path.is_file():
        raise CLIError(f"--catalog {path}: no such file")
    root = path.parent
    sel = {m: root / "selected" / m / f"seed{seed}.parquet" for m in cfg["missions"]}
    sel = {m: f for m, f in sel.items() if f.is_file()}
    pts = {m: [root / "sweep" / m / f"seed{seed}" / f"tf{tf_tag(t)}.parquet" for t in cfg["tf_grid_h"]]
           for m in sel}
    pts = {m: fs for m, fs in pts.items() if all(f.is_file() for f in fs)}
    return {"table": path, "selected": sel, "points": pts}


def cmd_tour(args: argparse.Namespace, out) -> int:
    """``hoplib tour``: plan the tour (chained masses kg, flight times h) and write its tables, report and
    figure in ``-o DIR``; exit 0, or 3 when a leg of the best order did not converge."""
    from hoplib.config import load_config, load_paper_reference
    from hoplib.report.tour_report import render_tour
    from hoplib.steps.tour import run_tour
    from hoplib.tour.chain import order_name
    from hoplib.tour.search import TourError
    from hoplib.tour.settings import TourOptions
    from hoplib.tour.tables import paper_tour_reference, settings_from_config

    if args.output.exists() and not args.output.is_dir():
        raise CLIError(f"-o {args.output}: exists and is not a folder")
    if args.k is not None and args.k < 1:
        raise CLIError(f"--k must be a positive number of orders, got {args.k}")
    cfg = load_config(args.config)
    specs = [parse_site(t, cfg["sites_km"]) for t in args.sites]
    if args.start is not None:
        st = parse_site(args.start, cfg["sites_km"])
        match = [s for s in specs if s.name == st.name or np.allclose(s.xyz_km, st.xyz_km)]
        specs = specs if match else [st, *specs]
        start_spec = match[0] if match else st
    else:
        start_spec = specs[0]
    names = [s.name if s.named else f"C{i}" for i, s in enumerate(specs, 1)]
    clash = [n for s, n in zip(specs, names, strict=True) if not s.named and n in cfg["sites_km"]]
    if clash or len(set(names)) != len(names):
        raise CLIError(f"tour sites must be distinct (and coordinate sites are named C1, C2, ...): {names}")
    sites_km = {n: s.xyz_km.tolist() for n, s in zip(names, specs, strict=True)}
    for n, s in zip(names, specs, strict=True):
        print(f"site {n}: {s.text}", file=out)
    tcfg = dict(cfg["tour"])
    tcfg.update(start=names[specs.index(start_spec)], sites=names)
    for key, val in (("k", args.k), ("time_budget_h", args.budget), ("seed", args.seed), ("init", args.init)):
        if val is not None:
            tcfg[key] = val
    options = TourOptions.from_config(tcfg)
    settings = settings_from_config(cfg, options)
    o = args.output
    outputs = {"tour": o / "tour.parquet", "legs": o / "legs.parquet", "hops": o / "hops.parquet"}
    try:
        catalog = _tour_catalog(args.catalog, cfg, settings.seed)
        paths = {"shape": shape_path(cfg), "grid": args.grid, "audit": shape_path(cfg, "audit_shape")}
        if cfg["scp"]["formulation"] == "safe":
            paths["clearance"] = shape_path(cfg, "clearance_shape")
        plan = run_tour(paths, settings, sites_km, options, catalog, outputs, gravity_fallback=True)
    except TourError as exc:
        raise CLIError(str(exc)) from exc
    paper = paper_tour_reference(cfg["missions"], load_paper_reference().get("catalog", {}))
    render_tour(outputs["tour"], outputs["legs"], shape_path(cfg),
                {"md": o / "tour.md", "csv": o / "tour.csv", "png": o / "tour_best.png"}, paper)
    rank, csum, best = plan.best()
    print(f"best order {order_name(best.order)}: chained {best.fuel_kg:.4f} kg (summed catalog "
          f"{csum:.4f} kg), {best.tf_total_h:.2f} h, converged {best.converged} -> {o / 'tour.md'}", file=out)
    return 0 if best.converged else 3
