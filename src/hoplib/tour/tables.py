"""The tour's tables (legs, node histories, the cost matrix) with their units, the run metadata, and the
tour's settings, sites and the paper's reference tour from the config.  Units: km, s, kg; h."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from hoplib.config import BodyParams, SCPSettings, Spacecraft, WarmStartSettings
from hoplib.tour.chain import TourPlan, order_name
from hoplib.tour.legs import HopEntry, TourSettings
from hoplib.tour.search import TourError
from hoplib.tour.settings import TourOptions

__all__ = ["TOUR_UNITS", "LEG_NODE_UNITS", "HOP_UNITS", "tour_frame", "legs_frame", "hops_frame",
           "plan_metadata", "settings_from_config", "tour_sites", "paper_tour_reference"]


TOUR_UNITS = {
    "order": "",
    "catalog_rank": "1",
    "leg": "1",
    "origin": "",
    "target": "",
    "mission": "",
    "hop_source": "",
    "tf_h": "h",
    "m_start_kg": "kg",
    "m_end_kg": "kg",
    "fuel_kg": "kg",
    "min_clearance_km": "km (cruise nodes)",
    "audit_ok": "",
    "audit_reason": "",
    "audit_min_nominal_cruise_km": "km",
    "audit_min_flown_cruise_km": "km",
    "converged": "",
    "status": "",
    "iterations": "1",
    "resolved": "",
    "catalog_fuel_kg": "kg",
    "catalog_tf_h": "h",
    "order_catalog_fuel_kg": "kg",
    "order_fuel_kg": "kg",
    "order_tf_h": "h",
}

LEG_NODE_UNITS = {"order": "", "leg": "1", "t": "s", "x": "km", "y": "km", "z": "km", "m": "kg"}

HOP_UNITS = {"origin": "", "target": "", "mission": "", "source": "", "seed": "", "fuel_kg": "kg",
             "tf_h": "h", "converged": "", "min_clearance_km": "km (cruise nodes)"}


def _audit(sol: Any) -> dict:
    a = dict(getattr(sol, "audit", None) or {})
    return {"audit_ok": bool(a.get("audit_ok", False)),
            "audit_reason": str(a.get("audit_reason", "no audit")),
            "audit_min_nominal_cruise_km": float(a.get("audit_min_nominal_cruise_km", math.nan)),
            "audit_min_flown_cruise_km": float(a.get("audit_min_flown_cruise_km", math.nan))}


def tour_frame(plan: TourPlan, entries: Mapping[tuple[str, str], HopEntry]):
    """One row per leg of every re-optimized order (columns and units: :data:`TOUR_UNITS`).
    ``min_clearance_km``: the solution's minimum exact clearance over cruise nodes on the mesh it was
    solved against; ``audit_*``: the solution's own audit (dense clearance on the audit shape, replay),
    passed through as it reports it."""
    rows = []
    for rank, csum, ch in plan.chains:
        for i, leg in enumerate(ch.legs, 1):
            e = entries[(leg.origin, leg.target)]
            rows.append({
                "order": order_name(ch.order), "catalog_rank": rank, "leg": i, "origin": leg.origin,
                "target": leg.target, "mission": e.mission, "hop_source": e.source, "tf_h": leg.tf_h,
                "m_start_kg": leg.m_start_kg, "m_end_kg": leg.m_end_kg, "fuel_kg": leg.fuel_kg,
                "min_clearance_km": leg.min_clearance_km, **_audit(leg.solution),
                "converged": leg.converged, "status": leg.status, "iterations": leg.iterations,
                "resolved": leg.resolved, "catalog_fuel_kg": e.fuel_kg, "catalog_tf_h": e.tf_h,
                "order_catalog_fuel_kg": csum, "order_fuel_kg": ch.fuel_kg, "order_tf_h": ch.tf_total_h,
            })
    return pd.DataFrame(rows, columns=list(TOUR_UNITS))


def legs_frame(plan: TourPlan):
    """Node histories of every re-optimized leg: order, leg, t (s), x, y, z (km), m (kg)."""
    parts = []
    for _, _, ch in plan.chains:
        for i, leg in enumerate(ch.legs, 1):
            s = leg.solution
            r = np.asarray(s.r, float)
            parts.append(pd.DataFrame({"order": order_name(ch.order), "leg": i, "t": np.asarray(s.t, float),
                                       "x": r[:, 0], "y": r[:, 1], "z": r[:, 2],
                                       "m": np.asarray(s.m, float)}))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=list(LEG_NODE_UNITS))


def hops_frame(entries: Mapping[tuple[str, str], HopEntry]):
    """The cost matrix as rows (columns and units: :data:`HOP_UNITS`)."""
    rows = [{k: getattr(e, k) for k in HOP_UNITS} for e in entries.values()]
    return pd.DataFrame(rows, columns=list(HOP_UNITS))


def plan_metadata(plan: TourPlan, settings: TourSettings, extra: Mapping[str, Any] | None = None) -> dict:
    """Run metadata of a plan: sites, start, wet/dry mass (kg), budget (h), the search statistics."""
    best_rank, _, best = plan.best()
    md = {
        "sites": plan.sites, "start": plan.start, "m_wet_kg": float(settings.spacecraft.m_wet_kg),
        "m_dry_kg": float(settings.spacecraft.m_dry_kg), "time_budget_h": plan.budget_h,
        "seed": settings.seed, "tf_grid_h": list(settings.tf_grid_h),
        "search": {"bound": plan.search.bound, "n_orders": plan.search.n_orders,
                   "expanded": plan.search.expanded, "pruned": plan.search.pruned,
                   "wall_s": plan.search.wall_s,
                   "orders": [[order_name([plan.sites[j] for j in o]), c] for c, o in plan.search.orders]},
        "best_order": order_name(best.order), "best_catalog_rank": best_rank, "best_fuel_kg": best.fuel_kg,
    }
    md.update(dict(extra or {}))
    return md


def settings_from_config(cfg: Mapping[str, Any], options: TourOptions) -> TourSettings:
    """:class:`TourSettings` from a validated config (its ``spacecraft``, ``body``, ``scp`` and
    ``warmstart`` sections made settings; ``missions``) and its tour settings (``tf_grid_h`` None: the
    campaign's grid)."""
    grid = options.tf_grid_h or cfg["tf_grid_h"]
    return TourSettings(Spacecraft.from_config(cfg["spacecraft"]), BodyParams.from_config(cfg["body"]),
                        SCPSettings.from_config(cfg["scp"]), WarmStartSettings.from_config(cfg["warmstart"]),
                        tuple(float(t) for t in grid), int(options.seed), str(options.init),
                        dict(cfg["missions"]), str(options.warm_start))


def tour_sites(sites_km: Mapping[str, Any], options: TourOptions) -> list[str]:
    """The tour's site names: ``tour.sites`` (None: every configured site), checked against ``sites_km``."""
    names = list(options.sites or sites_km)
    unknown = [s for s in names if s not in sites_km]
    if unknown:
        raise TourError(f"tour sites {unknown} are not configured sites ({', '.join(sites_km)})")
    if len(names) < 2:
        raise TourError(f"a tour needs at least two sites, got {names}")
    return names


def paper_tour_reference(missions: Mapping[str, Sequence[str]], paper_catalog: Mapping[str, Any]) -> dict:
    """The paper's fixed tour (Sec. IV-A) as {order "P1-P2-...", fuel_kg, budget_pct} from the ``paper:
    catalog`` slice (``tour_missions``, ``tour_fuel_kg``, ``tour_budget_pct``) and mission id ->
    [origin, target]; {} when a mission is unknown."""
    mids = list(paper_catalog.get("tour_missions", []))
    if not mids or any(m not in missions for m in mids):
        return {}
    order = [missions[mids[0]][0]] + [missions[m][1] for m in mids]
    return {"order": order_name(order), "fuel_kg": paper_catalog.get("tour_fuel_kg"),
            "budget_pct": paper_catalog.get("tour_budget_pct")}
