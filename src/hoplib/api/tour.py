"""A multi-site tour: :func:`design_tour` (-> :class:`Tour`), planned by :mod:`hoplib.tour` with chained
masses (kg), flight times in h."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from hoplib.api.body import Body, SiteLike, body_params, solve_gravity
from hoplib.api.hop import Hop, check_run, hop_models
from hoplib.api.settings import resolve_settings, schema_defaults_top, settings_section
from hoplib.config import SCPSettings, Spacecraft, WarmStartSettings


@dataclasses.dataclass(eq=False)
class Tour:
    """A multi-site tour planned by :mod:`hoplib.tour`: every hop between the sites solved at the wet mass
    (the cost matrix, kg), the cheapest visiting orders found on it, and each of them re-flown leg by leg
    with the mass the previous leg left (chained).  ``plan``: the :class:`hoplib.tour.chain.TourPlan`
    (``cost`` kg, ``search``, ``chains``); ``legs``: the :class:`hoplib.tour.legs.HopLegs` that solved the
    hops (``entries``: the wet-mass hops); ``settings``: the config sections used."""

    body: Body
    plan: Any
    legs: Any
    settings: dict

    @property
    def best(self) -> Any:
        """The re-flown order with the least chained fuel (converged first): a
        :class:`hoplib.tour.chain.ChainResult` (order, legs with t_f h and masses kg, fuel_kg kg)."""
        return self.plan.best()[2]

    @property
    def order(self) -> tuple[str, ...]:
        """The best order's site names, from the start site."""
        return tuple(self.best.order)

    @property
    def fuel_kg(self) -> float:
        """The best order's chained fuel, kg (m_wet - the last leg's final mass)."""
        return float(self.best.fuel_kg)

    @property
    def tf_h(self) -> float:
        """The best order's total flight time, h."""
        return float(self.best.tf_total_h)

    @property
    def converged(self) -> bool:
        """True when every leg of the best order converged (and passed its audit)."""
        return bool(self.best.converged)

    @property
    def table(self) -> pd.DataFrame:
        """One row per leg of every re-flown order (:func:`hoplib.tour.tables.tour_frame`; tf_h h, masses
        and fuel kg, min_clearance_km km; units in :data:`hoplib.tour.tables.TOUR_UNITS`)."""
        from hoplib.tour.tables import tour_frame

        return tour_frame(self.plan, self.legs.entries)

    def hops(self, order: Sequence[str] | None = None) -> list[Hop]:
        """The legs of ``order`` (site names; default the best order) as :class:`Hop` objects, each with
        the spacecraft's wet mass set to the leg's start mass (kg), so ``.to_parquet()`` and ``.show()``
        work as for one hop."""
        want = tuple(order) if order is not None else self.order
        chain = next((c for _, _, c in self.plan.chains if tuple(c.order) == want), None)
        if chain is None:
            flown = [tuple(c.order) for _, _, c in self.plan.chains]
            raise ValueError(f"order {want} was not re-flown; the re-flown orders are {flown}")
        out = []
        for leg in chain.legs:
            sec = {**self.settings, "spacecraft": {**self.settings["spacecraft"], "m_wet_kg": leg.m_start_kg}}
            mission = self.legs.setup(leg.origin, leg.target).mission
            out.append(Hop(self.body, mission, leg.solution, sec, {"init": str(leg.solution.init)}))
        return out


def design_tour(body: Body, sites: Mapping[str, SiteLike], start: str | None = None,
                tf_grid_h: Sequence[float] | None = None,
                spacecraft: Spacecraft | Mapping[str, Any] | None = None,
                settings: Mapping[str, Mapping[str, Any]] | None = None, seed: int = 0,
                init: str = "bo") -> Tour:
    """Plan a tour of ``sites`` (name -> :data:`SiteLike`; at least two) from ``start`` (a name; default the
    first) with :mod:`hoplib.tour`: every hop between two sites is solved over the flight-time grid
    ``tf_grid_h`` (h, ascending; default the schema's ``tf_grid_h``) at the wet mass and the utopia point
    taken (the cost matrix, kg); the ``tour.k`` cheapest visiting orders (an open path from ``start``) are
    found by branch and bound and each re-flown with chained masses (every leg a t_f sweep from the mass
    the previous leg left, its own utopia choice; or, with ``tour.time_budget_h`` h, the cheapest t_f per
    leg within the budget).  settings: as :func:`design_hop`, plus a ``tour`` section (``k``,
    ``time_budget_h``, ``warm_start``, ``bound``, ``reference_orders``; defaults from the schema).
    Returns a :class:`Tour`."""
    from hoplib.tour.chain import plan_tour
    from hoplib.tour.legs import HopLegs, TourSettings
    from hoplib.tour.settings import TourOptions

    names = list(sites)
    start = names[0] if start is None and names else start
    grid = [float(t) for t in (schema_defaults_top("tf_grid_h") if tf_grid_h is None else tf_grid_h)]
    if len(names) < 2 or start not in names:
        raise ValueError(f"a tour needs at least two named sites and a start among them, got {names}, "
                         f"start {start!r}")
    if not grid or grid != sorted(grid) or len(set(grid)) != len(grid):
        raise ValueError(f"tf_grid_h must be distinct ascending hours, got {grid}")
    for t in grid:
        check_run(t, seed, init)
    sections = resolve_settings(spacecraft, {k: v for k, v in (settings or {}).items() if k != "tour"})
    tour_section = settings_section("tour", (settings or {}).get("tour"))
    options = TourOptions.from_config({**tour_section, "start": start,
                                       "sites": names, "seed": int(seed), "init": init, "tf_grid_h": grid})
    scp = sections["scp"]
    formulation, radius = str(scp["formulation"]), float(scp["site_normal_radius_km"])
    on_gravity = {n: body._sites(w, n, radius, formulation)[0] for n, w in sites.items()}
    seen: dict[tuple, str] = {}
    for n, s in on_gravity.items():
        key = tuple(np.round(s.position, 9))
        if key in seen:
            raise ValueError(f"sites {seen[key]} and {n} are the same surface point")
        seen[key] = n
    gravity, gdesc = solve_gravity(body, scp)
    models = hop_models(body, gravity, formulation)
    ts = TourSettings(Spacecraft.from_config(sections["spacecraft"]), body_params(body),
                      SCPSettings.from_config(scp), WarmStartSettings.from_config(sections["warmstart"]),
                      tuple(grid), int(seed), init, {}, str(options.warm_start))
    legs = HopLegs(body.shape, models, gdesc, on_gravity, ts)
    plan = plan_tour(names, start, legs.cost_matrix(names), legs, float(sections["spacecraft"]["m_wet_kg"]),
                     options)
    return Tour(body, plan, legs, {**sections, "tour": dataclasses.asdict(options)})
