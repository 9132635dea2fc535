"""The input checks of the command line, run before any work: site arguments, argparse number types, the
output path, the t_f file tags and the distance of a site from the surface (km)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.config import schema_defaults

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


def positive_arg(flag: str, unit: str) -> Callable[[str], float]:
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


def seed_arg(s: str) -> int:
    """An argparse type: ``--seed``, a non-negative integer (the message names the flag)."""
    try:
        v = int(s)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {s!r}") from exc
    if v < 0:
        raise argparse.ArgumentTypeError(f"--seed must be a non-negative integer, got {s!r}")
    return v


def tolerance_km_arg(s: str) -> float:
    """An argparse type: ``--surface-tol``, a non-negative finite distance in km."""
    try:
        v = float(s)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--surface-tol must be a distance in km, got {s!r}") from exc
    if not (v >= 0 and np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"--surface-tol must be a non-negative distance in km, got {s!r}")
    return v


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


def shape_path(cfg: dict, key: str = "shape") -> Path:
    """The plate-model file (vertices km) of ``data.<key>`` of a validated config
    (:func:`hoplib.api.data_path`)."""
    from hoplib.api import data_path

    return data_path(cfg, key)
