"""The tour's hops on the real solver: catalog hops as entries of the cost matrix, missing hops computed
on the fly, and each leg's sweep at its start mass (:class:`HopLegs`, the :class:`hoplib.tour.chain.LegSolver`
of the pipeline).  Units: km, s, kg; flight times in h."""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hoplib.config import BodyParams, SCPSettings, Spacecraft, WarmStartSettings
from hoplib.io import read_trajectory
from hoplib.mission.setup import setup_for
from hoplib.mission.solve import WarmStartInputs, compute_sweep, compute_warmstart
from hoplib.mission.sweep import rescale_reference
from hoplib.mission.timegrid import tf_tag
from hoplib.models.body import Mission, ballistic_dv, snap_site
from hoplib.scp import Reference, solve_hop
from hoplib.tour.chain import TrajectoryReference, utopia_index
from hoplib.tour.search import TourError

__all__ = ["HopEntry", "TourSettings", "snap_sites", "catalog_entries", "HopLegs"]

log = logging.getLogger("hoplib.tour")


@dataclass
class HopEntry:
    """One hop of the cost matrix at the wet mass: sites, catalog mission id ("" when none), source
    ("catalog" | "computed"), seed, fuel (kg), selected t_f (h), converged, minimum cruise clearance (km),
    its selected trajectory as a warm start (:class:`TrajectoryReference`), and ``points``: every sweep
    solution of the hop at the wet mass by t_f tag ("1.50"; objects with tf_s s, r km, v km/s, m kg)."""

    origin: str
    target: str
    mission: str
    source: str
    seed: int
    fuel_kg: float
    tf_h: float
    converged: bool
    min_clearance_km: float
    reference: TrajectoryReference = field(repr=False)
    points: dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass(frozen=True)
class TourSettings:
    """The settings a tour needs: ``spacecraft`` (m_wet_kg, m_dry_kg kg, thrust_max_kN, isp_s, g0),
    ``body``, ``scp``, ``warmstart`` (the settings of those config sections), ``tf_grid_h`` (h,
    ascending), ``seed`` (catalog seed and seed of the hops computed on the fly), ``init`` ("bo" | "line":
    warm start of a hop computed on the fly), ``missions`` (config id -> [origin, target], to name catalog
    hops), ``warm_start``: ``"per_tf"`` (each t_f of a leg's sweep re-solved from the hop's own wet-mass
    solution at that t_f, masses scaled to the leg's start mass) or ``"selected"``
    (:func:`hoplib.mission.solve.compute_sweep` from the positions of the hop's selected solution: one
    reference for the whole ascending sweep)."""

    spacecraft: Spacecraft
    body: BodyParams
    scp: SCPSettings
    warmstart: WarmStartSettings
    tf_grid_h: tuple[float, ...]
    seed: int
    init: str
    missions: Mapping[str, Sequence[str]]
    warm_start: str

    def mission_id(self, origin: str, target: str) -> str:
        return next((k for k, (a, b) in self.missions.items() if (a, b) == (origin, target)), "")


def snap_sites(shape: Any, sites_km: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """Site name -> :class:`hoplib.models.body.Site` (``sites_km`` name -> [x, y, z] km, snapped to a vertex);
    TourError when two names snap to the same vertex."""
    out = {name: snap_site(shape, name, xyz) for name, xyz in sites_km.items()}
    seen: dict[int, str] = {}
    for name, s in out.items():
        if s.vertex in seen:
            raise TourError(f"sites {seen[s.vertex]} and {name} snap to the same mesh vertex {s.vertex}")
        seen[s.vertex] = name
    return out


def _mission(sites: Mapping[str, Any], a: str, b: str, mid: str, body: BodyParams) -> Any:
    d = float(np.linalg.norm(sites[b].position - sites[a].position))
    return Mission(mid or f"{a}->{b}", sites[a], sites[b], d,
                   ballistic_dv(d, float(body.mu_km3_s2), float(body.mean_radius_km)))


def catalog_entries(catalog: Any, trajectories: Mapping[str, Any], names: Sequence[str],
                    settings: TourSettings, points: Mapping[str, Sequence[Any]] | None = None
                    ) -> dict[tuple[str, str], HopEntry]:
    """Hop entries from the catalog table (one row per (mission, seed); fuel kg, t_f h) for every
    configured mission between two of ``names`` at ``settings.seed`` whose selected trajectory file is
    in ``trajectories`` (mission id -> path); ``points``: mission id -> its sweep trajectory files (one
    per t_f), kept as the entry's per-t_f warm starts."""
    out: dict[tuple[str, str], HopEntry] = {}
    rows = catalog[catalog["seed"].astype(int) == int(settings.seed)]
    for _, row in rows.iterrows():
        mid = str(row["mission"])
        if mid not in settings.missions or mid not in trajectories:
            continue
        a, b = (str(s) for s in settings.missions[mid])
        if a not in names or b not in names:
            continue
        tr = read_trajectory(trajectories[mid])
        pts = {}
        for f in (points or {}).get(mid, []):
            p = read_trajectory(f)
            pts[tf_tag(p.tf_s / 3600.0)] = p
        out[(a, b)] = HopEntry(a, b, mid, "catalog", int(settings.seed), float(row["fuel_kg"]),
                               float(row["tf_h"]), bool(row["converged"]), float(row["min_clearance_km"]),
                               TrajectoryReference(tr.r, tr.tf_s, "catalog"), pts)
    return out


class HopLegs:
    """:class:`LegSolver` on the SCP: the hops between ``sites`` (snapped to the gravity mesh ``shape``,
    km) solved with ``models`` (:class:`hoplib.scp.HopModels`: gravity, clearance and audit shapes; each
    hop's sites placed by :func:`hoplib.mission.setup.setup_for`); missing hops computed on the fly at the wet
    mass (:meth:`entry`); legs swept at their start mass (cached per (origin, target, start mass))."""

    def __init__(self, shape: Any, models: Any, gravity_desc: str, sites: Mapping[str, Any],
                 settings: TourSettings, entries: Mapping[tuple[str, str], HopEntry] | None = None) -> None:
        if settings.warm_start not in ("per_tf", "selected"):
            raise TourError(f"tour warm_start must be 'per_tf' or 'selected', got {settings.warm_start!r}")
        if not settings.tf_grid_h or list(settings.tf_grid_h) != sorted(settings.tf_grid_h):
            grid = list(settings.tf_grid_h)
            raise TourError(f"tour t_f grid must be non-empty and ascending (h), got {grid}")
        self.shape, self.models, self.gravity_desc = shape, models, gravity_desc
        self.sites, self.settings = dict(sites), settings
        self.entries: dict[tuple[str, str], HopEntry] = dict(entries or {})
        self.m_dry_kg = float(settings.spacecraft.m_dry_kg)
        self._sweeps: dict[tuple[str, str, float], list] = {}
        self._setups: dict[tuple[str, str], Any] = {}
        self.n_sweeps = 0

    def _sc(self, m_start_kg: float) -> Spacecraft:
        return dataclasses.replace(self.settings.spacecraft, m_wet_kg=float(m_start_kg))

    def setup(self, a: str, b: str) -> Any:
        """The :class:`hoplib.mission.setup.HopSetup` of the hop a -> b."""
        if (a, b) not in self._setups:
            coarse = _mission(self.sites, a, b, self.settings.mission_id(a, b), self.settings.body)
            self._setups[(a, b)] = setup_for(self.shape, self.models, coarse, self.settings.scp,
                                             self.gravity_desc)
        return self._setups[(a, b)]

    def entry(self, a: str, b: str) -> HopEntry:
        """The hop a -> b at the wet mass: from the catalog, or computed now (warm start ``settings.init``
        at the first t_f, the t_f sweep and the utopia selection, as the catalog does)."""
        if (a, b) in self.entries:
            return self.entries[(a, b)]
        st, setup = self.settings, self.setup(a, b)
        t0 = time.perf_counter()
        ws = compute_warmstart(self.shape, self.models.gravity, setup.coarse_mission, st.seed, st.init,
                               st.tf_grid_h[0], WarmStartInputs(st.warmstart, st.spacecraft, st.body))
        sols = compute_sweep(setup, ws, st.tf_grid_h, st.scp, st.spacecraft, st.body, st.seed)
        m_wet = float(st.spacecraft.m_wet_kg)
        sel = sols[utopia_index(sols, m_wet, self.m_dry_kg)]
        e = HopEntry(a, b, st.mission_id(a, b), "computed", st.seed, float(sel.fuel_kg), sel.tf_s / 3600.0,
                     bool(sel.converged), float(sel.min_clearance_cruise_km),
                     TrajectoryReference(sel.r, sel.tf_s, f"{ws.init}+tour"),
                     {tf_tag(s.tf_s / 3600.0): s for s in sols})
        log.info("hop %s->%s computed (%s warm start): fuel %.4f kg at %.2f h, %s, %.1f s", a, b, ws.init,
                 e.fuel_kg, e.tf_h, sel.status, time.perf_counter() - t0)
        self.entries[(a, b)] = e
        return e

    def cost_matrix(self, names: Sequence[str]) -> np.ndarray:
        """(n, n) wet-mass hop fuel (kg) between ``names`` (computing missing hops); zero diagonal."""
        n = len(names)
        c = np.zeros((n, n))
        for i, j in itertools.permutations(range(n), 2):
            c[i, j] = self.entry(names[i], names[j]).fuel_kg
        return c

    def sweep(self, origin: str, target: str, m_start_kg: float) -> list:
        key = (origin, target, float(m_start_kg))
        if key not in self._sweeps:
            st, e = self.settings, self.entry(origin, target)
            if st.warm_start == "per_tf" and e.points:
                self._sweeps[key] = self._sweep_per_tf(e, float(m_start_kg))
            else:
                self._sweeps[key] = compute_sweep(self.setup(origin, target), e.reference, st.tf_grid_h,
                                                  st.scp, self._sc(m_start_kg), st.body, st.seed)
            self.n_sweeps += 1
        return self._sweeps[key]

    def _solve(self, a: str, b: str, m_start_kg: float, tf_h: float, ref: Any) -> Any:
        st = self.settings
        problem = self.setup(a, b).problem(tf_h, int(st.scp.n_intervals), self._sc(m_start_kg),
                                           float(st.body.omega_rad_s), st.seed)
        return solve_hop(problem, ref, self.models, st.scp)

    def _point_reference(self, p: Any, m_start_kg: float, init: str) -> Any:
        """A wet-mass solution as the reference of the same t_f at ``m_start_kg``: positions, velocities,
        and the mass profile scaled by m_start / m_0 (resampled when its node count differs)."""
        n1 = int(self.settings.scp.n_intervals) + 1
        r, v, m = np.asarray(p.r, float), np.asarray(p.v, float), np.asarray(p.m, float)
        if len(r) != n1:
            r, v = TrajectoryReference(r, float(p.tf_s)).reference(n1)
            return Reference(r, v, None, init)
        return Reference(r, v, np.log(m * m_start_kg / m[0]), init)

    def _sweep_per_tf(self, e: HopEntry, m_start_kg: float) -> list:
        """Each t_f of the grid solved from the hop's wet-mass solution at that t_f (positions, velocities
        and the mass profile scaled by m_start / m_wet); a t_f the hop lacks starts from the previous
        solution of this sweep, time-rescaled (as :func:`hoplib.mission.sweep.sweep` does), or the selected
        one."""
        sols: list = []
        n1 = int(self.settings.scp.n_intervals) + 1
        for tf_h in self.settings.tf_grid_h:
            p = e.points.get(tf_tag(tf_h))
            if p is not None:
                ref = self._point_reference(p, m_start_kg, f"{e.source}@tf")
            elif sols and sols[-1].converged:
                ref = Reference(*rescale_reference(sols[-1], tf_h * 3600.0), f"{e.source}+sweep")
            else:
                r, v = e.reference.reference(n1)
                ref = Reference(r, v * (e.reference.tf_s / (tf_h * 3600.0)), None, f"{e.source}@selected")
            sol = self._solve(e.origin, e.target, m_start_kg, tf_h, ref)
            log.info("%s->%s from %.4f kg: t_f %.2f h %s after %d iterations, fuel %.4f kg", e.origin,
                     e.target, m_start_kg, tf_h, sol.status, sol.iterations, sol.fuel_kg)
            sols.append(sol)
        return sols

    def resolve(self, origin: str, target: str, m_start_kg: float, tf_h: float, start: Any) -> Any:
        r, v, z = rescale_reference(start, float(tf_h) * 3600.0)
        ref = Reference(r, v, z - z[0] + math.log(m_start_kg), "tour+budget")  # mass profile from m_start
        return self._solve(origin, target, m_start_kg, tf_h, ref)
