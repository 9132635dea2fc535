"""Command line: ``hoplib hop``, ``hoplib sweep``, ``hoplib bench``, ``hoplib show``, ``hoplib tour``.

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

The sub-commands live in :mod:`hoplib.cli.hop` (hop, sweep), :mod:`hoplib.cli.show`, :mod:`hoplib.cli.tour`;
the input checks in :mod:`hoplib.cli.checks`.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import logging
import sys
from collections.abc import Callable, Sequence
from typing import Any

from hoplib.cli.checks import (
    SURFACE_TOL_KM,
    CLIError,
    SiteSpec,
    check_on_surface,
    check_output,
    check_tf_tags,
    parse_site,
)
from hoplib.cli.hop import add_hop_parser, add_sweep_parser, cmd_hop, cmd_sweep
from hoplib.cli.show import add_show_parser, cmd_show
from hoplib.cli.tour import add_tour_parser, cmd_tour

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


def _add_bench(sub: Any) -> None:
    b = sub.add_parser("bench", help="benchmarks (hoplib.bench.<topic>.main)")
    b.add_argument("topic", choices=BENCH_TOPICS)
    b.add_argument("args", nargs=argparse.REMAINDER, help="passed on to the benchmark's main()")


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


# Sub-commands: name -> (adds its sub-parser, runs it and returns the exit code).  A new sub-command is one
# entry here; CLIError, ConfigError, DataError, ShapeError, FileNotFoundError become one-line exit-2 errors.
COMMANDS: dict[str, tuple[Callable[[Any], None], Callable[[argparse.Namespace, Any], int]]] = {
    "hop": (add_hop_parser, cmd_hop),
    "sweep": (add_sweep_parser, cmd_sweep),
    "bench": (_add_bench, _cmd_bench),
    "show": (add_show_parser, cmd_show),
    "tour": (add_tour_parser, cmd_tour),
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

