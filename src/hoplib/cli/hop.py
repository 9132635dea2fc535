"""``hoplib hop`` and ``hoplib sweep``: one hop or a t_f sweep (h) through :mod:`hoplib.api`, on the config's
body (the paper's Eros, sites snapped to vertices) or on a mesh of one's own (``--body``, km), every input
checked before the first solve."""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.cli.checks import (
    SURFACE_TOL_KM,
    CLIError,
    SiteSpec,
    check_on_surface,
    check_output,
    check_tf_tags,
    parse_site,
    positive_arg,
    seed_arg,
    tolerance_km_arg,
)

_positive_hours = positive_arg("--tf", "hours")


def _add_common(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("origin", metavar="FROM", help="site name (P1) or x,y,z in km")
    sp.add_argument("target", metavar="TO", help="site name (P3) or x,y,z in km")
    sp.add_argument("--seed", type=seed_arg, default=0, help="seed of the BO warm start (default 0)")
    sp.add_argument("--config", type=Path, default=None, help="config YAML (default: config/config.yaml)")
    g = sp.add_argument_group("a body of your own (no config file needed)")
    g.add_argument("--body", type=Path, default=None, metavar="MESH",
                   help="closed mesh in km: .tab (PDS, 0- or 1-based), .icq, .obj, .ply, .stl, .off")
    g.add_argument("--density", type=positive_arg("--density", "kg/m^3"), default=None, metavar="KG_M3",
                   help="bulk density of --body, kg/m^3")
    g.add_argument("--spin-period-h", type=positive_arg("--spin-period-h", "hours"), default=None,
                   metavar="H", help="spin period of --body about +z, h")
    g.add_argument("--omega-rad-s", type=positive_arg("--omega-rad-s", "rad/s"), default=None,
                   metavar="RAD_S", help="spin rate of --body about +z, rad/s (instead of --spin-period-h)")
    g.add_argument("--scale", type=positive_arg("--scale", "times"), default=1.0,
                   help="multiplies the mesh coordinates (1e-3 for a mesh in metres; default 1)")
    g.add_argument("--n-intervals", type=int, default=None, metavar="N",
                   help="SCP and warm-start node intervals (default: the schema's / config's)")
    sp.add_argument(
        "--grid",
        type=Path,
        default=Path("resources/gravity_grid.parquet"),
        help="gravity grid file (used when scp.gravity_source is grid, present and matching)",
    )
    sp.add_argument(
        "--surface-tol",
        type=tolerance_km_arg,
        default=SURFACE_TOL_KM,
        metavar="KM",
        help=f"refuse a FROM/TO farther than this from the surface, km (default {SURFACE_TOL_KM:g})",
    )


def add_hop_parser(sub: Any) -> None:
    """The ``hoplib hop`` sub-parser: FROM TO --tf HOURS (h) -o FILE.parquet, on the config's body or
    ``--body``."""
    hop = sub.add_parser("hop", help="one fuel-optimal hop at a fixed flight time")
    _add_common(hop)
    hop.add_argument("--tf", type=_positive_hours, required=True, metavar="HOURS", help="flight time, h")
    hop.add_argument("--init", choices=["bo", "line"], default="bo", help="warm start (default bo)")
    hop.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.parquet")


def add_sweep_parser(sub: Any) -> None:
    """The ``hoplib sweep`` sub-parser: FROM TO -o DIR, the t_f grid (h) of the config or the schema."""
    sw = sub.add_parser("sweep", help="the t_f sweep of the config with the utopia-point selection")
    _add_common(sw)
    sw.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")


def _snap(shape: Any, cfg: dict, a: SiteSpec, b: SiteSpec, out) -> tuple[str, list[dict]]:
    """FROM/TO snapped to vertices of the gravity mesh (printed): the config's mission id ("custom" when
    none) and the two sites as :data:`hoplib.api.SiteLike` (``{"vertex": id, "name": ...}``)."""
    from hoplib.models.body import snap_site

    sa, sb = snap_site(shape, a.name, a.xyz_km), snap_site(shape, b.name, b.xyz_km)
    for spec, site in ((a, sa), (b, sb)):
        print(
            f"site {spec.text}: vertex {site.vertex} at {np.round(site.position, 4).tolist()} km "
            f"(snapped {1000 * site.snap_km:.1f} m)",
            file=out,
        )
    if sa.vertex == sb.vertex:
        raise CLIError(f"FROM and TO snap to the same vertex {sa.vertex}")
    mid = next(
        (k for k, (o, t) in cfg["missions"].items() if a.named and b.named and (o, t) == (a.name, b.name)),
        "custom",
    )
    return mid, [{"vertex": sa.vertex, "name": a.name}, {"vertex": sb.vertex, "name": b.name}]


def _paper_body(cfg: dict, grid: Path) -> tuple[Any, str]:
    """The config's body (:meth:`hoplib.api.Body.from_config`) and its gravity line: with
    ``scp.gravity_source: grid`` the grid file when present and built for the same mesh and density, else
    exact gravity (said in the line)."""
    import dataclasses

    from hoplib.api import Body
    from hoplib.mission.inputs import load_gravity

    body = Body.from_config(cfg)
    gravity, gdesc = load_gravity(str(cfg["scp"]["gravity_source"]), body.shape, body.density_kg_m3, grid,
                                  fallback=True)
    if not gdesc.startswith("exact"):
        body = dataclasses.replace(body, gravity_grid=gravity)
    return body, gdesc


class _Setup:
    """A hop on the config's body (the paper's Eros) through :mod:`hoplib.api`: the body, both sites and
    the settings, every input checked before the first solve."""

    def __init__(self, args: argparse.Namespace, out) -> None:
        from hoplib.config import config_hash, load_config

        check_output(args.output, "file" if args.command == "hop" else "dir")
        cfg = load_config(args.config)
        self.tf_grid = check_tf_tags(cfg["tf_grid_h"]) if args.command == "sweep" else [args.tf]
        a, b = parse_site(args.origin, cfg["sites_km"]), parse_site(args.target, cfg["sites_km"])
        self.body, self.gdesc = _paper_body(cfg, args.grid)
        check_on_surface(self.body.shape, [a, b], args.surface_tol)
        self.mid, self.sites = _snap(self.body.shape, cfg, a, b, out)
        print(f"gravity: {self.gdesc}; formulation {cfg['scp']['formulation']}", file=out)
        scp = dict(cfg["scp"])
        if self.gdesc.startswith("exact"):  # no (matching) grid: the fallback flies exact gravity
            scp["gravity_source"] = "exact"
        self.settings = {"scp": scp, "warmstart": cfg["warmstart"], "selection": cfg["selection"]}
        from hoplib.config import Spacecraft

        self.cfg, self.sc = cfg, Spacecraft.from_config(cfg["spacecraft"])
        self.chash = config_hash([cfg["warmstart"], cfg["scp"], cfg["spacecraft"], cfg["body"]])

    def write(self, hop: Any, path: Path, extra: dict) -> dict:
        """Write one hop (:class:`hoplib.api.Hop`) as a trajectory Parquet at ``path`` under the config's
        mission id; returns its metadata."""
        import dataclasses

        from hoplib.steps.trajectory import write_trajectory

        extra = {"gravity": self.gdesc, "config_hash": self.chash, **extra}
        glide = float(self.cfg["scp"]["glide_radius_km"])
        clearance = self.body.constraint_shape(str(self.cfg["scp"]["formulation"]))
        mission = dataclasses.replace(hop.mission, id=self.mid)
        return write_trajectory(hop.solution, path, mission, self.sc, clearance, glide, extra)


def _body_site(text: str) -> Any:
    """FROM/TO with ``--body``: ``vN`` (vertex id), ``x,y,z`` km or ``lat,lon`` deg; CLIError otherwise."""
    t = text.strip().replace(" ", "")
    if re.fullmatch(r"v\d+", t):
        return int(t[1:])
    try:
        vals = [float(p) for p in t.split(",")]
    except ValueError:
        vals = []
    if len(vals) == 3 and np.all(np.isfinite(vals)):
        return tuple(vals)
    if len(vals) == 2 and np.all(np.isfinite(vals)):
        return {"lat": vals[0], "lon": vals[1]}
    raise CLIError(f"site {text!r}: with --body give x,y,z (km), lat,lon (deg) or vN (vertex N)")


class _BodySetup:
    """A hop on ``--body``: the body, both sites and the settings, every one checked before any solve."""

    def __init__(self, args: argparse.Namespace, out) -> None:
        from hoplib.api import Body, resolve_settings

        check_output(args.output, "file" if args.command == "hop" else "dir")
        if args.density is None or (args.spin_period_h is None) == (args.omega_rad_s is None):
            raise CLIError("--body needs --density and one of --spin-period-h and --omega-rad-s")
        if args.n_intervals is not None and args.n_intervals < 10:
            raise CLIError(f"--n-intervals must be at least 10, got {args.n_intervals}")
        overrides: dict = {}
        if args.config is not None:
            from hoplib.config import load_config

            cfg = load_config(args.config)
            overrides = {k: dict(cfg[k]) for k in ("scp", "warmstart", "selection", "spacecraft")}
            self.tf_grid = check_tf_tags(cfg["tf_grid_h"])
        else:
            from hoplib.api import schema_defaults_top

            self.tf_grid = check_tf_tags(schema_defaults_top("tf_grid_h"))
        overrides.setdefault("scp", {})["gravity_source"] = "exact"
        if args.n_intervals is not None:
            overrides["scp"]["n_intervals"] = args.n_intervals
            overrides.setdefault("warmstart", {})["n_nodes"] = args.n_intervals
        if args.command == "hop":
            self.tf_grid = [args.tf]
        try:
            self.body = Body.from_file(args.body, args.density, spin_period_h=args.spin_period_h,
                                       omega_rad_s=args.omega_rad_s, scale=args.scale)
            self.sections = resolve_settings(None, overrides)
            radius = float(self.sections["scp"]["site_normal_radius_km"])
            self.sites = [_body_site(args.origin), _body_site(args.target)]
            for spec, text in zip(self.sites, (args.origin, args.target), strict=True):
                site = self.body.site(spec, text, radius)
                print(f"site {text}: {np.round(site.position, 4).tolist()} km on the surface "
                      f"(moved {1000 * site.snap_km:.1f} m)", file=out)
        except CLIError:
            raise
        except ValueError as exc:  # a bad mesh, site or setting: one line, before any solve
            raise CLIError(str(exc)) from exc
        self.settings = {k: v for k, v in self.sections.items() if k != "spacecraft"}
        print(f"body {args.body}: {len(self.body.shape.faces)} faces, mean radius "
              f"{self.body.mean_radius_km:.3f} km, density {args.density:g} kg/m^3, spin "
              f"{self.body.omega_rad_s:.4g} rad/s; gravity: exact polyhedron; formulation "
              f"{self.sections['scp']['formulation']}", file=out)


def _no_body_flags(args: argparse.Namespace) -> None:
    """CLIError when a flag of ``--body`` is given without it."""
    given = [f for f, v in (("--density", args.density), ("--spin-period-h", args.spin_period_h),
                            ("--omega-rad-s", args.omega_rad_s), ("--n-intervals", args.n_intervals))
             if v is not None] + (["--scale"] if args.scale != 1.0 else [])
    if given:
        raise CLIError(f"{', '.join(given)} describe(s) a body of your own: give --body MESH too")


def _cmd_body_hop(args: argparse.Namespace, out) -> int:
    from hoplib.api import design_hop

    s = _BodySetup(args, out)
    hop = design_hop(s.body, s.sites[0], s.sites[1], args.tf, s.sections["spacecraft"], s.settings,
                     seed=args.seed, init=args.init)
    hop.to_parquet(args.output)
    print(f"{args.origin} -> {args.target} t_f {args.tf:g} h: fuel {hop.fuel_kg:.4f} kg, {hop.iterations} "
          f"iterations, {hop.status}, min cruise clearance {1000 * hop.min_clearance_km:.1f} m -> "
          f"{args.output}", file=out)
    return 0 if hop.converged else 3


def _cmd_body_sweep(args: argparse.Namespace, out) -> int:
    from hoplib.api import sweep_hop
    from hoplib.io import write_parquet
    from hoplib.mission.timegrid import tf_tag

    s = _BodySetup(args, out)
    sw = sweep_hop(s.body, s.sites[0], s.sites[1], s.tf_grid, s.sections["spacecraft"], s.settings,
                   seed=args.seed)
    for hop in sw.hops:
        f = hop.to_parquet(args.output / f"tf{tf_tag(hop.tf_h)}.parquet")
        print(f"t_f {hop.tf_h:g} h: fuel {hop.fuel_kg:.4f} kg, {hop.iterations} iterations, {hop.status} "
              f"-> {f}", file=out)
    front = sw.front
    units = {"tf_h": "h", "fuel_kg": "kg", "m_final_kg": "kg", "converged": "", "status": "",
             "utopia_distance": "1", "selected": ""}
    write_parquet(front, args.output / "pareto.parquet", {"none_converged": sw.none_converged}, units)
    sel = sw.best.to_parquet(args.output / "selected.parquet")
    sw.plot(args.output / "pareto.png")
    print(f"selected t_f {sw.best.tf_h:g} h (fuel {sw.best.fuel_kg:.4f} kg) -> {sel}", file=out)
    return 0


def cmd_hop(args: argparse.Namespace, out) -> int:
    """``hoplib hop``: one hop at t_f ``--tf`` h written as a trajectory Parquet (km, s, kg); exit 0, or 3
    when it did not converge."""
    from hoplib.api import design_hop

    if args.body is not None:
        return _cmd_body_hop(args, out)
    _no_body_flags(args)
    s = _Setup(args, out)
    hop = design_hop(s.body, s.sites[0], s.sites[1], args.tf, s.sc, s.settings, seed=args.seed,
                     init=args.init)
    ws = hop.warmstart
    meta = s.write(hop, args.output, {"warmstart": {"init": ws["init"], "p1_km": ws["p1_km"],
                                                    "clears": ws["clears"]}})
    print(
        f"{hop.mission.pair} t_f {args.tf:g} h: fuel {meta['fuel_kg']:.4f} kg, "
        f"{meta['iterations']} iterations, {meta['status']}, "
        f"min cruise clearance {1000 * meta['min_clearance_km']:.1f} m -> {args.output}",
        file=out,
    )
    return 0 if hop.converged else 3


def cmd_sweep(args: argparse.Namespace, out) -> int:
    """``hoplib sweep``: the hop over the t_f grid (h), one trajectory Parquet per flight time, the front
    (fuel kg) and the utopia choice in ``-o DIR``."""
    from hoplib.api import sweep_hop
    from hoplib.mission.timegrid import tf_tag
    from hoplib.steps.optimize import run_selection

    if args.body is not None:
        return _cmd_body_sweep(args, out)
    _no_body_flags(args)
    s = _Setup(args, out)
    sw = sweep_hop(s.body, s.sites[0], s.sites[1], s.tf_grid, s.sc, s.settings, seed=args.seed)
    files = []
    for hop, tf in zip(sw.hops, s.tf_grid, strict=True):
        f = args.output / f"tf{tf_tag(tf)}.parquet"
        m = s.write(hop, f, {})
        print(
            f"t_f {tf:g} h: fuel {m['fuel_kg']:.4f} kg, {m['iterations']} iterations, {m['status']} -> {f}",
            file=out,
        )
        files.append(f)
    front, selected = args.output / "pareto.parquet", args.output / "selected.parquet"
    sel = run_selection(files, s.sc, s.cfg["selection"]["method"], front, selected)
    print(f"selected t_f {sel['tf_h']:g} h (fuel {sel['fuel_kg']:.4f} kg) -> {selected}", file=out)
    return 0
