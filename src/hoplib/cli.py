"""Command line: ``hoplib hop``, ``hoplib sweep``, ``hoplib bench``.

    hoplib hop FROM TO --tf HOURS --seed S --init {bo,line} -o FILE.parquet [--config PATH] [--surface-tol KM]
    hoplib hop FROM TO --tf HOURS --body MESH --density KG_M3 --spin-period-h H -o FILE.parquet [--scale S]
    hoplib sweep FROM TO --seed S -o DIR [--config PATH] [--surface-tol KM]
    hoplib bench {gravity,geometry,scp,solvers,warmstart,scaling,montecarlo,tour}

With ``--body`` (any mesh :meth:`hoplib.api.Body.from_file` reads, km; no config file needed) the hop is
designed by :func:`hoplib.api.design_hop` on that body: FROM / TO are ``x,y,z`` (km), ``lat,lon`` (deg) or
``vN`` (vertex N), projected onto the surface (a point farther than the mesh's mean edge length is refused);
settings are the packaged schema's defaults, or the sections of ``--config`` when one is given, with
``--n-intervals`` for the node count.  Without ``--body``, the config's body (the paper's Eros) is used.

FROM / TO: a site name of the config (``P3``) or body-fixed coordinates in km (``15.032,-3.657,0.466``),
snapped to the nearest mesh vertex (the snap distance is reported); a point farther than ``--surface-tol``
(km, default the schema's ``mesh.cli_surface_tol_km``, 0.5) from the surface is refused.  Every input
(output path, config, t_f file tags, sites) is checked before the first solve; a bad one exits 2 with a
one-line message and nothing written.  Both paths run on :mod:`hoplib.api`: without ``--body`` on
:meth:`hoplib.api.Body.from_config` (gravity on ``data.shape``, clearance and audit on
``data.clearance_shape`` / ``data.audit_shape``), the snapped vertices as sites.

The trajectory Parquet holds per node t (s), x, y, z (km), vx, vy, vz (km/s), m (kg),
Tx, Ty, Tz (kN = kg km/s^2), ux, uy, uz, sigma (km/s^2),
clearance (km, exact signed distance) and cruise (bool); the schema metadata carries the units, the run
metadata (mission, sites, t_f, seed, init, fuel, iterations, status, config hash) and the SCP iteration log.

Gravity: with ``scp.gravity_source: grid`` the grid file (``--grid``, default
``resources/gravity_grid.parquet``) is used when present and built for the same mesh and density, else the
exact polyhedral gravity; the choice is printed.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import logging
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.config import schema_defaults

__all__ = [
    "main",
    "build_parser",
    "parse_site",
    "SiteSpec",
    "BENCH_TOPICS",
    "COMMANDS",
    "SURFACE_TOL_KM",
    "check_output",
    "check_tf_tags",
    "check_on_surface",
]

BENCH_TOPICS = ("gravity", "geometry", "scp", "solvers", "warmstart", "scaling", "montecarlo", "tour")
#: default --surface-tol, km: the schema's ``mesh.cli_surface_tol_km``
SURFACE_TOL_KM = float(schema_defaults("mesh")["cli_surface_tol_km"])


class CLIError(ValueError):
    """Bad command-line input (message names the argument)."""


class SiteSpec:
    """A parsed FROM/TO argument: a site ``name`` from the config or coordinates ``xyz_km`` (3,)."""

    def __init__(self, text: str, name: str, xyz_km: np.ndarray, named: bool) -> None:
        self.text, self.name, self.xyz_km, self.named = text, name, xyz_km, named


def parse_site(text: str, sites_km: dict[str, Sequence[float]]) -> SiteSpec:
    """``P3`` (a key of ``sites_km``) or ``x,y,z`` in km -> :class:`SiteSpec`; CLIError otherwise."""
    t = text.strip()
    if t in sites_km:
        return SiteSpec(text, t, np.asarray(sites_km[t], float), True)
    parts = [p for p in t.replace(" ", "").split(",")]
    if len(parts) == 3:
        try:
            xyz = np.array([float(p) for p in parts])
        except ValueError:
            xyz = None
        if xyz is not None:
            if not np.all(np.isfinite(xyz)):
                raise CLIError(f"site {text!r}: coordinates must be finite numbers (km)")
            return SiteSpec(text, f"({t})", xyz, False)
    known = ", ".join(sites_km) or "none"
    raise CLIError(f"site {text!r} is neither a configured site ({known}) nor 'x,y,z' coordinates in km")


def _positive(flag: str, unit: str) -> Callable[[str], float]:
    """An argparse type: a positive finite number of ``unit``; the message names ``flag``."""

    def parse(s: str) -> float:
        try:
            v = float(s)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"{flag} must be a number of {unit}, got {s!r}") from exc
        if not (v > 0 and np.isfinite(v)):
            raise argparse.ArgumentTypeError(f"{flag} must be positive {unit}, got {s!r}")
        return v

    return parse


_positive_hours = _positive("--tf", "hours")


def _seed(s: str) -> int:
    try:
        v = int(s)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {s!r}") from exc
    if v < 0:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {s!r}")
    return v


def _tolerance_km(s: str) -> float:
    try:
        v = float(s)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--surface-tol must be a distance in km, got {s!r}") from exc
    if not (v >= 0 and np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"--surface-tol must be a non-negative distance in km, got {s!r}")
    return v


def _add_common(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("origin", metavar="FROM", help="site name (P1) or x,y,z in km")
    sp.add_argument("target", metavar="TO", help="site name (P3) or x,y,z in km")
    sp.add_argument("--seed", type=_seed, default=0, help="seed of the BO warm start (default 0)")
    sp.add_argument("--config", type=Path, default=None, help="config YAML (default: config/config.yaml)")
    g = sp.add_argument_group("a body of your own (no config file needed)")
    g.add_argument("--body", type=Path, default=None, metavar="MESH",
                   help="closed mesh in km: .tab (PDS, 0- or 1-based), .icq, .obj, .ply, .stl, .off")
    g.add_argument("--density", type=_positive("--density", "kg/m^3"), default=None, metavar="KG_M3",
                   help="bulk density of --body, kg/m^3")
    g.add_argument("--spin-period-h", type=_positive("--spin-period-h", "hours"), default=None, metavar="H",
                   help="spin period of --body about +z, h")
    g.add_argument("--omega-rad-s", type=_positive("--omega-rad-s", "rad/s"), default=None, metavar="RAD_S",
                   help="spin rate of --body about +z, rad/s (instead of --spin-period-h)")
    g.add_argument("--scale", type=_positive("--scale", "times"), default=1.0,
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
        type=_tolerance_km,
        default=SURFACE_TOL_KM,
        metavar="KM",
        help=f"refuse a FROM/TO farther than this from the surface, km (default {SURFACE_TOL_KM:g})",
    )


def _add_hop(sub: Any) -> None:
    hop = sub.add_parser("hop", help="one fuel-optimal hop at a fixed flight time")
    _add_common(hop)
    hop.add_argument("--tf", type=_positive_hours, required=True, metavar="HOURS", help="flight time, h")
    hop.add_argument("--init", choices=["bo", "line"], default="bo", help="warm start (default bo)")
    hop.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.parquet")


def _add_sweep(sub: Any) -> None:
    sw = sub.add_parser("sweep", help="the t_f sweep of the config with the utopia-point selection")
    _add_common(sw)
    sw.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")


def _add_bench(sub: Any) -> None:
    b = sub.add_parser("bench", help="benchmarks (hoplib.bench.<topic>.main)")
    b.add_argument("topic", choices=BENCH_TOPICS)
    b.add_argument("args", nargs=argparse.REMAINDER, help="passed on to the benchmark's main()")


def build_parser() -> argparse.ArgumentParser:
    """The ``hoplib`` argument parser: one sub-parser per entry of :data:`COMMANDS`."""
    p = argparse.ArgumentParser(
        prog="hoplib",
        description="Fuel-optimal, collision-free powered hops between surface sites of small bodies "
                    "(any closed mesh with --body; the default config is the study's asteroid, 433 Eros).")
    sub = p.add_subparsers(dest="command", required=True)
    for add_parser, _ in COMMANDS.values():
        add_parser(sub)
    return p


def _file_ancestor(path: Path) -> Path | None:
    """The first existing ancestor of ``path`` that is not a folder (a regular file), or None."""
    for parent in path.absolute().parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def check_output(path: Path, kind: str) -> None:
    """Refuse an output path that cannot be written, before any work: CLIError naming the path.

    kind: ``"file"`` (``-o`` of ``hop``: must not be an existing folder) or ``"dir"`` (``-o`` of
    ``sweep``: must not be an existing non-folder).  No ancestor of ``path`` may be a regular file.
    """
    blocker = _file_ancestor(path)
    if blocker is not None:
        raise CLIError(f"-o {path}: {blocker} is a file, not a folder")
    if kind == "file" and path.is_dir():
        raise CLIError(f"-o {path}: is an existing folder; give a file name (FILE.parquet)")
    if kind == "dir" and path.exists() and not path.is_dir():
        raise CLIError(f"-o {path}: exists and is not a folder")


def check_tf_tags(tf_grid_h: Sequence[float]) -> list[float]:
    """The t_f grid (h) as floats; CLIError if two flight times share a file tag (two decimals)."""
    from hoplib.mission.timegrid import tf_tag

    tf = [float(t) for t in tf_grid_h]
    tags = [tf_tag(t) for t in tf]
    if len(set(tags)) != len(tags):
        raise CLIError(f"tf_grid_h values {tf} collide at two decimals (file tags {tags})")
    return tf


def check_on_surface(shape: Any, specs: Sequence[SiteSpec], tol_km: float) -> None:
    """CLIError if a site lies farther than ``tol_km`` (km) from the surface of ``shape`` (exact signed
    distance, :func:`hoplib.models.geometry.signed_clearance`); the message gives the distance in km."""
    from hoplib.models.geometry import signed_clearance

    d = signed_clearance(shape, np.array([s.xyz_km for s in specs], float))
    for spec, dist in zip(specs, d, strict=True):
        if abs(dist) > tol_km:
            where = "outside" if dist > 0 else "inside"
            raise CLIError(
                f"site {spec.text!r} is {abs(dist):.3f} km {where} the surface "
                f"(more than --surface-tol {tol_km:g} km)"
            )


def _shape_path(cfg: dict, key: str = "shape") -> Path:
    from hoplib.api import data_path

    return data_path(cfg, key)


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


def _cmd_hop(args: argparse.Namespace, out) -> int:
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


def _cmd_sweep(args: argparse.Namespace, out) -> int:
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


def _cmd_bench(args: argparse.Namespace, out) -> int:
    try:
        mod = importlib.import_module(f"hoplib.bench.{args.topic}")
    except ModuleNotFoundError as exc:
        if exc.name != f"hoplib.bench.{args.topic}":
            raise
        raise CLIError(f"no benchmark module hoplib.bench.{args.topic} in this install") from exc
    sys.argv = [f"hoplib bench {args.topic}", *args.args]
    takes_argv = bool(inspect.signature(mod.main).parameters)
    res = mod.main(list(args.args)) if takes_argv else mod.main()
    return int(res) if isinstance(res, int) else 0


# ------------------------------------------------------------------------------------------ hoplib show
def _add_show_parser(sub: Any) -> None:
    sh = sub.add_parser("show", help="view one hop written by `hoplib hop`: 3-D HTML viewer or PNG")
    sh.add_argument("file", type=Path, metavar="FILE.parquet", help="trajectory written by hoplib hop")
    sh.add_argument("-o", "--output", type=Path, default=None, metavar="VIEW.html|VIEW.png",
                    help="output file (default: FILE with .html)")
    sh.add_argument("--config", type=Path, default=None, help="config YAML (default: config/config.yaml)")
    sh.add_argument("--shape", type=Path, default=None, metavar="MESH",
                    help="mesh to draw the hop on, with the hop's own sites (km; .tab, .icq, .obj, .ply, "
                         ".stl, .off; default: the config's data.shape and sites, found through the "
                         "config's search path or downloaded)")


def _cmd_show(args: argparse.Namespace, out) -> int:
    """``hoplib show``: the self-contained viewer (.html) or a static figure (.png) of one hop on the
    config's shape model, with the config's sites."""
    from hoplib.config import load_config
    from hoplib.models.body import load_shape
    from hoplib.report.viewer import show_hop

    src = Path(args.file)
    dest = Path(args.output) if args.output is not None else src.with_suffix(".html")
    if dest.suffix.lower() not in (".html", ".png"):
        raise CLIError(f"-o {str(dest)!r}: the output must end in .html or .png")
    if not src.is_file():
        raise CLIError(f"FILE {str(src)!r} does not exist")
    cfg = load_config(args.config)
    if args.shape is not None and not Path(args.shape).is_file():
        raise CLIError(f"--shape {str(args.shape)!r} does not exist")
    if args.shape is not None:  # any mesh; the hop's own sites, not the config's
        from hoplib.io import read_parquet
        from hoplib.models.body import read_mesh

        shape = read_mesh(args.shape)
        try:
            meta = read_parquet(src)[1]
        except Exception as exc:  # not a Parquet file
            raise CLIError(f"FILE {str(src)!r} is not a trajectory written by hoplib hop: {exc}") from exc
        sites = {str(meta.get(k, k)): meta[f"{k}_km"] for k in ("origin", "target") if f"{k}_km" in meta}
    else:
        shape, sites = load_shape(_shape_path(cfg)), cfg["sites_km"]
    try:
        res = show_hop(src, dest, shape, sites)
    except ValueError as exc:  # not a trajectory table / not a hoplib Parquet file
        raise CLIError(f"FILE {str(src)!r} is not a trajectory written by hoplib hop: {exc}") from exc
    print(f"{src} -> {res}", file=out)
    return 0
# ------------------------------------------------------------------------------------------ hoplib tour
_tour_budget = _positive("--budget", "hours")


def _add_tour(sub: Any) -> None:
    """``hoplib tour SITE SITE ... [--start SITE] -o DIR``: the tour planner (:mod:`hoplib.tour`)."""
    t = sub.add_parser("tour", help="cheapest visiting order of sites, legs flown with chained masses")
    t.add_argument("sites", nargs="+", metavar="SITE", help="site names (P1) or x,y,z in km")
    t.add_argument("--start", default=None, help="start site (default: the first SITE)")
    t.add_argument("-o", "--output", type=Path, required=True, metavar="DIR")
    t.add_argument("--k", type=int, default=None, help="orders re-optimized (default: tour.k of the config)")
    t.add_argument("--budget", type=_tour_budget, default=None, metavar="HOURS",
                   help="total flight-time budget, h (default: none)")
    t.add_argument("--seed", type=_seed, default=None, help="seed of catalog hops and warm starts")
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


def _cmd_tour(args: argparse.Namespace, out) -> int:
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
        paths = {"shape": _shape_path(cfg), "grid": args.grid, "audit": _shape_path(cfg, "audit_shape")}
        if cfg["scp"]["formulation"] == "safe":
            paths["clearance"] = _shape_path(cfg, "clearance_shape")
        plan = run_tour(paths, settings, sites_km, options, catalog, outputs, gravity_fallback=True)
    except TourError as exc:
        raise CLIError(str(exc)) from exc
    paper = paper_tour_reference(cfg["missions"], load_paper_reference().get("catalog", {}))
    render_tour(outputs["tour"], outputs["legs"], _shape_path(cfg),
                {"md": o / "tour.md", "csv": o / "tour.csv", "png": o / "tour_best.png"}, paper)
    rank, csum, best = plan.best()
    print(f"best order {order_name(best.order)}: chained {best.fuel_kg:.4f} kg (summed catalog "
          f"{csum:.4f} kg), {best.tf_total_h:.2f} h, converged {best.converged} -> {o / 'tour.md'}", file=out)
    return 0 if best.converged else 3


# Sub-commands: name -> (adds its sub-parser, runs it and returns the exit code).  A new sub-command is one
# entry here; CLIError, ConfigError, DataError, ShapeError, FileNotFoundError become one-line exit-2 errors.
COMMANDS: dict[str, tuple[Callable[[Any], None], Callable[[argparse.Namespace, Any], int]]] = {
    "hop": (_add_hop, _cmd_hop),
    "sweep": (_add_sweep, _cmd_sweep),
    "bench": (_add_bench, _cmd_bench),
    "show": (_add_show_parser, _cmd_show),
    "tour": (_add_tour, _cmd_tour),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hoplib`` console script.  Exit code 0; 2 on bad input; 3: hop not converged."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command != "bench":
        logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
        for noisy in ("numba", "optuna", "matplotlib"):
            logging.getLogger(noisy).setLevel(logging.WARNING)
    from hoplib.config import ConfigError
    from hoplib.data import DataError
    from hoplib.models.body import ShapeError

    try:
        return COMMANDS[args.command][1](args, sys.stdout)
    except (CLIError, ConfigError, DataError, ShapeError, FileNotFoundError) as exc:
        parser.exit(2, f"hoplib {args.command}: error: {exc}\n")
    return 1


if __name__ == "__main__":
    sys.exit(main())
