"""File step of rule catalog: the catalog of every (mission, seed)'s selected hop and the sweep points,
with Delta-V from masses (m/s, as the paper reports it)."""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from hoplib.io import read_parquet, write_parquet
from hoplib.steps.optimize import FRONT_UNITS

__all__ = ["CATALOG_UNITS", "CATALOG_COLUMNS", "build_catalog"]

log = logging.getLogger("hoplib.campaign")


# ------------------------------------------------------------------------------------------- catalog
CATALOG_UNITS = {
    "mission": "",
    "pair": "",
    "seed": "",
    "d_km": "km",
    "tf_h": "h",
    "fuel_kg": "kg",
    "dv_scp_ms": "m/s",
    "dv_bal_ms": "m/s",
    "delta_pct": "%",
    "iterations": "1",
    "converged": "",
    "status": "",
    "min_clearance_km": "km",
}
#: the catalog table's columns, in order
CATALOG_COLUMNS = list(CATALOG_UNITS)


def build_catalog(
    front_files: Sequence[str | os.PathLike],
    catalog_out: str | os.PathLike,
    points_out: str | os.PathLike,
    meta: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """One row per (mission, seed) at its selected t_f (``catalog_out``) and every sweep solve
    (``points_out``), from the selection fronts."""
    fronts = [read_parquet(f)[0] for f in front_files]
    points = pd.concat(fronts, ignore_index=True)
    cat = points[points["selected"]][CATALOG_COLUMNS].reset_index(drop=True)
    dup = cat.duplicated(["mission", "seed"])
    if dup.any():
        raise ValueError(
            f"duplicate (mission, seed) rows in the catalog: {cat[dup][['mission', 'seed']].values}"
        )
    md = dict(meta or {})
    md.update(
        {"rows": len(cat), "missions": sorted(cat["mission"].unique()), "seeds": sorted(cat["seed"].unique())}
    )
    write_parquet(cat, catalog_out, md, CATALOG_UNITS)
    write_parquet(points, points_out, md, FRONT_UNITS)
    log.info("catalog: %d rows, %d sweep points", len(cat), len(points))
    return cat
