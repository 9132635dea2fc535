"""File step of the tour planner (rule tour and ``hoplib tour``)."""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from typing import Any

from hoplib.io import read_parquet, write_parquet
from hoplib.mission.setup import load_models
from hoplib.tour.chain import TourPlan, plan_tour
from hoplib.tour.legs import HopLegs, TourSettings, catalog_entries, snap_sites
from hoplib.tour.search import TourError
from hoplib.tour.settings import TourOptions
from hoplib.tour.tables import (
    HOP_UNITS,
    LEG_NODE_UNITS,
    TOUR_UNITS,
    hops_frame,
    legs_frame,
    plan_metadata,
    tour_frame,
    tour_sites,
)

__all__ = ["run_tour"]

log = logging.getLogger("hoplib.tour")


def run_tour(paths: Mapping[str, Any], settings: TourSettings, sites_km: Mapping[str, Any],
             options: TourOptions, catalog: Mapping[str, Any] | None, outputs: Mapping[str, Any],
             gravity_fallback: bool = False) -> TourPlan:
    """Plan a tour and write ``outputs["tour"]`` (one row per leg, :data:`TOUR_UNITS`), ``outputs["legs"]``
    (node histories) and ``outputs["hops"]`` (the cost matrix), Parquet with units and run metadata.

    paths: ``shape`` (gravity mesh), ``clearance``, ``audit`` (plate models), ``grid`` (gravity grid or
    None), as :func:`hoplib.mission.setup.load_models`; sites_km: name -> [x, y, z] km of every site the tour
    may use (snapped to the gravity mesh); options: the tour's settings (config ``tour``,
    :class:`hoplib.tour.settings.TourOptions`); catalog: {"table": catalog Parquet path, "selected":
    mission id -> selected trajectory path, "points" (optional): mission id -> its sweep trajectory
    files} or None (every hop computed on the fly).
    """
    names = tour_sites(sites_km, options)
    start = str(options.start)
    if start not in names:
        raise TourError(f"tour start {start!r} is not one of the tour's sites {names}")
    shape, models, gdesc = load_models(paths, settings.scp, settings.body, fallback=gravity_fallback)
    log.info("tour over %s from %s; gravity: %s; formulation %s", names, start, gdesc,
             settings.scp.formulation)
    sites = snap_sites(shape, {n: sites_km[n] for n in names})
    entries = (catalog_entries(read_parquet(catalog["table"])[0], catalog["selected"], names, settings,
                               catalog.get("points")) if catalog else {})
    n_cat = len(entries)
    legs = HopLegs(shape, models, gdesc, sites, settings, entries)
    t0 = time.perf_counter()
    cost = legs.cost_matrix(names)
    hops_s = time.perf_counter() - t0
    log.info("cost matrix: %d hops from the catalog, %d computed in %.1f s", n_cat, len(legs.entries) - n_cat,
             hops_s)
    t1 = time.perf_counter()
    plan = plan_tour(names, start, cost, legs, float(settings.spacecraft.m_wet_kg), options)
    md = plan_metadata(plan, settings, {
        "gravity": gdesc, "formulation": settings.scp.formulation, "hops_from_catalog": n_cat,
        "hops_computed": len(legs.entries) - n_cat, "hops_s": hops_s, "chain_s": time.perf_counter() - t1,
        "leg_sweeps": legs.n_sweeps, "sites_km": {n: sites[n].position for n in names},
    })
    write_parquet(hops_frame(legs.entries), outputs["hops"], md, HOP_UNITS)
    write_parquet(legs_frame(plan), outputs["legs"], md, LEG_NODE_UNITS)
    write_parquet(tour_frame(plan, legs.entries), outputs["tour"], md, TOUR_UNITS)
    return plan
