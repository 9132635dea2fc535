"""``hoplib show``: the 3-D viewer (HTML) or a static figure (PNG) of one hop written by ``hoplib hop``
(positions km)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hoplib.cli.checks import CLIError, shape_path


def add_show_parser(sub: Any) -> None:
    """The ``hoplib show`` sub-parser: FILE.parquet (a trajectory, km) -o VIEW.html|VIEW.png."""
    sh = sub.add_parser("show", help="view one hop written by `hoplib hop`: 3-D HTML viewer or PNG")
    sh.add_argument("file", type=Path, metavar="FILE.parquet", help="trajectory written by hoplib hop")
    sh.add_argument("-o", "--output", type=Path, default=None, metavar="VIEW.html|VIEW.png",
                    help="output file (default: FILE with .html)")
    sh.add_argument("--config", type=Path, default=None, help="config YAML (default: config/config.yaml)")
    sh.add_argument("--shape", type=Path, default=None, metavar="MESH",
                    help="mesh to draw the hop on, with the hop's own sites (km; .tab, .icq, .obj, .ply, "
                         ".stl, .off; default: the config's data.shape and sites, found through the "
                         "config's search path or downloaded)")


def cmd_show(args: argparse.Namespace, out) -> int:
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
        shape, sites = load_shape(shape_path(cfg)), cfg["sites_km"]
    try:
        res = show_hop(src, dest, shape, sites)
    except ValueError as exc:  # not a trajectory table / not a hoplib Parquet file
        raise CLIError(f"FILE {str(src)!r} is not a trajectory written by hoplib hop: {exc}") from exc
    print(f"{src} -> {res}", file=out)
    return 0
