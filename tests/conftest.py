"""Shared fixtures.

The PDS shape models are found through HOPLIB_DATA_DIR (":"-separated), falling back to ../shared/data/eros
beside the repository; HOPLIB_TESTS_NO_PDS=1 hides them all (to check what runs without the data).
Tests of the NEAR numbers (``shape``, ``data_dir``) skip without them.  The core tests (kernels vs oracles,
geometry vs brute force, SCP properties, mesh checks) take ``core_shape``: the paper's mesh when present, else
the stand-in tests/data/standin_eros320.tab (a generated body, written here by tests/data/make_standin.py
before collection; not tracked), so they run anywhere.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

from hoplib.models.body import Shape, load_shape

REPO = Path(__file__).resolve().parents[1]
STANDIN = REPO / "tests" / "data" / "standin_eros320.tab"


def _write_standin() -> None:
    spec = importlib.util.spec_from_file_location("make_standin", REPO / "tests" / "data" / "make_standin.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.ensure(STANDIN)


_write_standin()


def pytest_report_header(config) -> str:
    where = _pds_path("eros001708.tab")
    return f"hoplib shape for core tests: {where or STANDIN.name + ' (stand-in; no PDS files)'}"


def _data_dirs() -> list[Path]:
    if os.environ.get("HOPLIB_TESTS_NO_PDS", "") not in ("", "0"):
        return []
    env = os.environ.get("HOPLIB_DATA_DIR", "")
    dirs = [Path(p) for p in env.split(":") if p]
    dirs.append(REPO.parent / "shared" / "data" / "eros")
    return dirs


def _pds_path(name: str) -> Path | None:
    return next((d / name for d in _data_dirs() if (d / name).is_file()), None)


def find_data(name: str) -> Path:
    found = _pds_path(name)
    if found is None:
        pytest.skip(f"{name} not found: set HOPLIB_DATA_DIR to the folder holding the NEAR PDS files")
    return found


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return find_data("eros001708.tab").parent


@pytest.fixture(scope="session")
def shape() -> Shape:
    """The paper's 856-vertex, 1708-plate Eros model."""
    return load_shape(find_data("eros001708.tab"))


@pytest.fixture(scope="session")
def core_shape() -> Shape:
    """The paper's Eros model when the PDS files are found, else the committed 320-plate stand-in body."""
    return load_shape(_pds_path("eros001708.tab") or STANDIN)


@pytest.fixture(scope="session")
def config() -> dict:
    from hoplib.config import load_config

    return load_config(REPO / "config" / "config.yaml")


@pytest.fixture(scope="session")
def bilobed_body(tmp_path_factory) -> dict:
    """The generated bilobed body (tests/data/make_bilobed.py; not Eros): its shape, exact constant-density
    gravity (the script's DENSITY_KG_M3) and spin rate rad/s (the script's SPIN_PERIOD_H)."""
    import math

    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.scp import HopModels

    spec = importlib.util.spec_from_file_location("make_bilobed", REPO / "tests" / "data" / "make_bilobed.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    shape = load_shape(gen.ensure(tmp_path_factory.mktemp("bilobed") / "bilobed.tab"))
    return {"shape": shape, "models": HopModels(PolyhedralGravity(shape, gen.DENSITY_KG_M3), shape),
            "omega": 2.0 * math.pi / (gen.SPIN_PERIOD_H * 3600.0)}
