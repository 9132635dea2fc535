"""Provenance of a run for the report: software versions and the effective configuration."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "software_versions", "write_versions", "write_config"]

# the library's and the pipeline's direct dependencies (pyproject.toml) and the report's tools
PACKAGES = ("hoplib", "numpy", "scipy", "cvxpy", "clarabel", "qoco", "optuna", "trimesh", "pandas", "pyarrow",
            "numba", "llvmlite", "matplotlib", "plotly", "pooch", "PyYAML", "jsonschema", "snakemake",
            "docutils", "selenium", "polyhedral_gravity", "pytest")


def _git_commit(cwd: str | os.PathLike = ".") -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True,
                             timeout=10, check=False)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
                               capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return "unknown (no git)"
    if out.returncode != 0:
        return "unknown (not a git checkout)"
    return out.stdout.strip() + (" (with local changes)" if dirty.stdout.strip() else "")


def _browser_version() -> str:
    from hoplib.report.browser import BrowserUnavailable, find_browser

    try:
        b, _ = find_browser()
        return subprocess.run([b, "--version"], capture_output=True, text=True, timeout=30,
                              check=False).stdout.strip() or b
    except (BrowserUnavailable, OSError, subprocess.SubprocessError) as exc:
        return f"none ({exc})"


def _write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file beside it, then rename)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    return out


def software_versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str]:
    """{name: version} of the interpreter, the platform, the checkout and ``packages`` ('not installed'
    for a missing one)."""
    out = {"python": sys.version.split()[0], "platform": platform.platform(), "hoplib commit": _git_commit()}
    for p in packages:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "not installed"
    out["chromium"] = _browser_version()
    return out


def write_versions(path: str | os.PathLike, lock_file: str | os.PathLike | None = None) -> Path:
    """Write ``name: version`` lines of :func:`software_versions` to ``path``; with ``lock_file``
    (environment.lock), also every pinned package whose installed version differs from its pin."""
    v = software_versions()
    lines = [f"{k}: {val}" for k, val in v.items()]
    if lock_file is not None:
        drift = []
        for ln in Path(lock_file).read_text().splitlines():
            name, _, pin = ln.strip().partition("==")
            if not pin:
                continue
            try:
                have = metadata.version(name)
            except metadata.PackageNotFoundError:
                have = "not installed"
            if have.split("+")[0] != pin.split("+")[0]:  # a local build tag (+cpu) matches its pin
                drift.append(f"  {name}: pinned {pin}, installed {have}")
        lines += ["", f"environment.lock: {'all pins installed' if not drift else 'differences:'}"] + drift
    return _write_text(path, "\n".join(lines) + "\n")


def write_config(path: str | os.PathLike, config: Mapping[str, Any]) -> Path:
    """Write the effective ``config`` (the validated workflow config) as YAML to ``path``."""
    import yaml

    from hoplib.io import to_jsonable

    text = yaml.safe_dump(to_jsonable(dict(config)), sort_keys=False, default_flow_style=None)
    return _write_text(path, text)
