"""Shared fixtures: the PDS shape models are found through HOPLIB_DATA_DIR (":"-separated),
falling back to ../shared/data/eros beside the repository."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hoplib.body import Shape, load_shape

REPO = Path(__file__).resolve().parents[1]


def _data_dirs() -> list[Path]:
    env = os.environ.get("HOPLIB_DATA_DIR", "")
    dirs = [Path(p) for p in env.split(":") if p]
    dirs.append(REPO.parent / "shared" / "data" / "eros")
    return dirs


def find_data(name: str) -> Path:
    for d in _data_dirs():
        if (d / name).is_file():
            return d / name
    pytest.skip(f"{name} not found: set HOPLIB_DATA_DIR to the folder holding the NEAR PDS files")


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return find_data("eros001708.tab").parent


@pytest.fixture(scope="session")
def shape() -> Shape:
    """The paper's 856-vertex, 1708-plate Eros model."""
    return load_shape(find_data("eros001708.tab"))


@pytest.fixture(scope="session")
def config() -> dict:
    from hoplib.config import load_config

    return load_config(REPO / "config" / "config.yaml")
