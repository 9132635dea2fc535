"""One hop and a flight-time sweep of it: :func:`design_hop` (-> :class:`Hop`) and :func:`sweep_hop`
(-> :class:`HopSweep`), with the helpers that set a hop up (sites, models, warm start).

Units: km, s, kg throughout (thrust kN = kg km/s^2, accelerations km/s^2); flight times in hours where a
name says ``_h``.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hoplib.api.body import Body, SiteLike, body_params, body_section, solve_gravity
from hoplib.api.settings import resolve_settings, schema_defaults_top
from hoplib.config import SCPSettings, Spacecraft, WarmStartSettings
from hoplib.io import CONTROL_INTERPOLATION, TRAJECTORY_UNITS, Trajectory, trajectory_frame, write_parquet
from hoplib.models.body import Mission, ballistic_dv


@dataclasses.dataclass(eq=False)
class Hop:
    """One designed hop.

    body: the :class:`Body`; mission: its sites (:class:`hoplib.models.body.Mission`, positions km);
    solution: the SCP's :class:`hoplib.scp.solution.HopSolution` (node histories t s, r km, v km/s,
    m kg, T kN, u = T/m km/s^2); settings: the config sections used; warmstart: how it started
    (init, J_BO, P1 km, whether the warm start cleared the body).
    """

    body: Body
    mission: Mission
    solution: Any
    settings: dict
    warmstart: dict

    @property
    def status(self) -> str:
        """"converged", "solver_failed", "unsafe" (audit failed), "unflyable", or why the iterations ran out
        ("infeasible", "cycling", "stalled", "residual", "contracting": :mod:`hoplib.scp.stop`)."""
        return str(self.solution.status)

    @property
    def converged(self) -> bool:
        """True when the SCP converged and (safe formulation) the audit passed."""
        return bool(self.solution.converged)

    @property
    def fuel_kg(self) -> float:
        """Propellant used, kg (m_wet - m_N)."""
        return float(self.solution.fuel_kg)

    @property
    def iterations(self) -> int:
        """SCP iterations."""
        return int(self.solution.iterations)

    @property
    def tf_h(self) -> float:
        """Flight time, h."""
        return float(self.solution.tf_s) / 3600.0

    @property
    def audit(self) -> dict:
        """The final iterate's audit: dense clearance of the nominal and of the exact-gravity replay (km),
        replay misses (km, km/s), ``audit_ok`` and ``audit_reason``."""
        return dict(self.solution.audit or {})

    @property
    def min_clearance_km(self) -> float:
        """Smallest exact signed clearance of the cruise nodes (farther than the glide radius from both
        sites), km."""
        df = self._frame
        cl = df.loc[df["cruise"], "clearance"] if df["cruise"].any() else df["clearance"]
        return float(cl.min())

    @property
    def trajectory(self) -> pd.DataFrame:
        """Per-node table: t s, x y z km, vx vy vz km/s, m kg, Tx Ty Tz kN, ux uy uz km/s^2, sigma km/s^2,
        clearance km (exact signed distance to the constraint mesh, :meth:`Body.constraint_shape`), cruise
        (bool); units in :data:`TRAJECTORY_UNITS`.  A fresh copy each time."""
        return self._frame.copy()

    @functools.cached_property
    def _frame(self) -> pd.DataFrame:
        from hoplib.models.geometry import cruise_mask, signed_clearance

        r = np.asarray(self.solution.r, float)
        cl = signed_clearance(self.body.constraint_shape(str(self.settings["scp"]["formulation"])), r)
        cruise = cruise_mask(r, self.mission.origin.position, self.mission.target.position,
                             float(self.settings["scp"]["glide_radius_km"]))
        return trajectory_frame(self.solution, cl, cruise)

    def metadata(self) -> dict:
        """The run metadata written beside the table: sites (km), t_f, fuel (kg), status, iterations,
        audit, body, the control interpolation and the settings."""
        sol, m = self.solution, self.mission
        return {
            "mission": m.id, "pair": m.pair, "origin": m.origin.name, "target": m.target.name,
            "origin_km": m.origin.position, "target_km": m.target.position, "d_km": m.chord_km,
            "tf_s": float(sol.tf_s), "tf_h": self.tf_h, "seed": sol.seed, "init": sol.init,
            "fuel_kg": self.fuel_kg, "m_final_kg": float(np.asarray(sol.m)[-1]),
            "iterations": self.iterations, "converged": self.converged, "status": self.status,
            "min_clearance_km": self.min_clearance_km, "formulation": str(getattr(sol, "formulation", "")),
            "replay_miss_km": float(sol.replay_miss_km), "replay_vmiss_kms": float(sol.replay_vmiss_kms),
            **self.audit,
            "body": {"name": self.body.name, "source": self.body.shape.source,
                     "sha256": self.body.shape.sha256, "clearance_source": self.body.clearance.source,
                     "audit_source": self.body.audit.source, **body_section(self.body)},
            "control_interpolation": CONTROL_INTERPOLATION,
            "warmstart": self.warmstart, "settings": self.settings,
            "log": [dict(rec) for rec in (sol.log or [])],
        }

    def to_parquet(self, path: str | Path) -> Path:
        """Write the trajectory table (units in the schema) and :meth:`metadata` atomically; returns the
        path.  ``hoplib show`` and :func:`hoplib.io.read_trajectory` read it."""
        return write_parquet(self.trajectory, path, self.metadata(), TRAJECTORY_UNITS)

    def _as_trajectory(self) -> Trajectory:
        df = self.trajectory
        c = lambda *n: df[list(n)].to_numpy(float)  # noqa: E731
        return Trajectory(df["t"].to_numpy(float), c("x", "y", "z"), c("vx", "vy", "vz"),
                          df["m"].to_numpy(float), c("Tx", "Ty", "Tz"), c("ux", "uy", "uz"),
                          df["sigma"].to_numpy(float),
                          df["clearance"].to_numpy(float), df["cruise"].to_numpy(bool), self.metadata())

    def show(self, path: str | Path | None = None) -> Any:
        """The 3-D viewer of this hop on the body: written as a self-contained HTML file at ``path``
        (returns the path), or, without ``path``, returned as a plotly figure (shown inline in a notebook)."""
        from hoplib.report.viewer import viewer_figure, write_viewer

        sites = {self.mission.origin.name: self.mission.origin.position,
                 self.mission.target.name: self.mission.target.position}
        title = f"{self.body.name} {self.mission.pair}: t_f {self.tf_h:g} h, fuel {self.fuel_kg:.3f} kg (km)"
        if path is None:
            return viewer_figure(self.body.shape, [self._as_trajectory()], sites, title=title)[0]
        return write_viewer(path, self.body.shape, [self._as_trajectory()], sites, title=title)

    def control_at(self, t_s: float | np.ndarray) -> np.ndarray:
        """Thrust acceleration u = T/m (km/s^2) at time(s) ``t_s`` (s from departure), held first-order
        (linear) between nodes in u, as the optimizer does: (3,) or (n, 3).  A time outside [0, t_f] is
        refused."""
        sol = self.solution
        t = np.atleast_1d(np.asarray(t_s, float))
        t_nodes = np.asarray(sol.t, float)
        if np.any(t < t_nodes[0]) or np.any(t > t_nodes[-1]) or not np.all(np.isfinite(t)):
            raise ValueError(f"t_s must lie in [{t_nodes[0]:g}, {t_nodes[-1]:g}] s")
        u = np.stack([np.interp(t, t_nodes, np.asarray(sol.u, float)[:, i]) for i in range(3)], axis=1)
        return u[0] if np.ndim(t_s) == 0 else u

    def replay(self, substeps: int = 8) -> pd.DataFrame:
        """Fly the hop open loop on the body's exact gravity with u held first-order between nodes (the
        optimizer's control model; ``control_interpolation`` "acceleration_foh" in the file), RK4 with
        ``substeps`` steps per node interval.  Returns the dense path: t s, x y z km, vx vy vz km/s, m kg,
        ux uy uz km/s^2 (``attrs``: ``miss_km`` and ``vmiss_kms`` at the target)."""
        from hoplib.dynamics.propagation import Propagation, propagate

        sol = self.solution
        prop = Propagation(self.body.omega_rad_s, float(sol.v_ex_kms), substeps=int(substeps), hold="foh",
                           control="acceleration", dense=True)
        R, V, M = propagate(sol.r[0], sol.v[0], sol.m[0], sol.t, sol.u, self.body.gravity, prop)
        t_nodes = np.asarray(sol.t, float)
        t = np.concatenate([np.linspace(t_nodes[k], t_nodes[k + 1], substeps + 1)[:-1]
                            for k in range(len(t_nodes) - 1)] + [t_nodes[-1:]])
        U = self.control_at(t)
        df = pd.DataFrame({"t": t, "x": R[:, 0], "y": R[:, 1], "z": R[:, 2], "vx": V[:, 0], "vy": V[:, 1],
                           "vz": V[:, 2], "m": M, "ux": U[:, 0], "uy": U[:, 1], "uz": U[:, 2]})
        df.attrs["miss_km"] = float(np.linalg.norm(R[-1] - np.asarray(sol.r)[-1]))
        df.attrs["vmiss_kms"] = float(np.linalg.norm(V[-1] - np.asarray(sol.v)[-1]))
        return df


def _setup(body: Body, from_site: SiteLike, to_site: SiteLike, sections: dict) -> Any:
    """The :class:`hoplib.mission.setup.HopSetup` of a hop: the sites on the gravity mesh (warm start,
    chord, ballistic baseline) and on the constraint mesh (the solve), the models (gravity of the
    linearization, clearance and audit meshes, exact replay gravity)."""
    from hoplib.mission.setup import HopSetup

    scp = sections["scp"]
    formulation, radius = str(scp["formulation"]), float(scp["site_normal_radius_km"])
    (ca, fa), (cb, fb) = (body._sites(w, "", radius, formulation) for w in (from_site, to_site))
    d = float(np.linalg.norm(cb.position - ca.position))
    if d == 0.0 or np.array_equal(fa.position, fb.position):
        raise ValueError("from_site and to_site are the same surface point")
    base = body_section(body)
    coarse = Mission("hop", ca, cb, d, ballistic_dv(d, base["mu_km3_s2"], base["mean_radius_km"]))
    gravity, gdesc = solve_gravity(body, scp)
    models = hop_models(body, gravity, formulation)
    mission = dataclasses.replace(coarse, origin=fa, target=fb)
    return HopSetup(body.shape, models, mission, coarse, gdesc, formulation)


def hop_models(body: Body, gravity: Any, formulation: str) -> Any:
    """The :class:`hoplib.scp.HopModels` of a solve on ``body``: ``gravity`` linearizes, the constraint mesh
    of ``formulation`` (km) and the audit mesh (km) are checked, the exact polyhedron replays."""
    from hoplib.scp import HopModels

    return HopModels(gravity=gravity, clearance=body.constraint_shape(formulation), audit=body.audit,
                     replay_gravity=body.gravity)


def _warmstart(body: Body, setup: Any, seed: int, init: str, tf_h: float, sections: dict) -> Any:
    from hoplib.mission.solve import WarmStartInputs, compute_warmstart

    inputs = WarmStartInputs(WarmStartSettings.from_config(sections["warmstart"]),
                             Spacecraft.from_config(sections["spacecraft"]), body_params(body))
    return compute_warmstart(body.shape, setup.models.gravity, setup.coarse_mission, seed, init, tf_h, inputs)


def _ws_info(ws: Any) -> dict:
    return {"init": ws.init, "j_bo": float(ws.j_bo), "p1_km": np.asarray(ws.p1_km, float).tolist(),
            "clears": bool(ws.clears)}


def check_run(tf_h: float, seed: int, init: str) -> None:
    """Refuse (ValueError) a flight time ``tf_h`` (h) that is not positive, a negative or fractional
    ``seed``, or an ``init`` other than "bo" and "line"."""
    if not (np.isfinite(tf_h) and tf_h > 0):
        raise ValueError(f"tf_h must be a positive number of hours, got {tf_h!r}")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if init not in ("bo", "line"):
        raise ValueError(f"init must be 'bo' (Bayesian-optimized warm start) or 'line', got {init!r}")


def design_hop(body: Body, from_site: SiteLike, to_site: SiteLike, tf_h: float,
               spacecraft: Spacecraft | Mapping[str, Any] | None = None,
               settings: Mapping[str, Mapping[str, Any]] | None = None, seed: int = 0,
               init: str = "bo") -> Hop:
    """Design one fuel-optimal, collision-free hop of flight time ``tf_h`` (h) between two surface sites.

    from_site, to_site: vertex ids, body-fixed (x, y, z) km or {"lat": deg, "lon": deg} (see
    :meth:`Body.site`): in the safe formulation projected onto the clearance mesh with their local normals
    (the warm start flies between their points on the gravity mesh, as the pipeline does); in the paper
    formulation snapped to the nearest vertex of the gravity mesh with its vertex normal.  The
    linearization uses the body's gravity grid when ``scp.gravity_source`` is ``grid`` (else its exact
    polyhedron); clearance constraints and audit use :meth:`Body.constraint_shape` and :attr:`Body.audit`,
    and the audit replay flies the exact polyhedron.  spacecraft: a
    :class:`hoplib.config.Spacecraft` or a mapping of its keys (masses kg, thrust_max_kN kN, isp_s s,
    g0_m_s2 m/s^2) overriding the schema's defaults.  settings: overrides per config section
    (``{"scp": {...}, "warmstart": {...}}``; keys and defaults as in the packaged schema).  seed: of the
    BO warm start; init: "bo" (physics-informed Bayesian optimization of a Bezier reference) or "line".
    Returns a :class:`Hop` (status "converged" means the SCP converged and the audit passed).
    Bad input raises ValueError (ConfigError for settings) before any solve.
    """
    from hoplib.mission.solve import solve_single

    check_run(tf_h, seed, init)
    sections = resolve_settings(spacecraft, settings)
    setup = _setup(body, from_site, to_site, sections)
    ws = _warmstart(body, setup, int(seed), init, float(tf_h), sections)
    sol = solve_single(setup, ws, float(tf_h), SCPSettings.from_config(sections["scp"]),
                       Spacecraft.from_config(sections["spacecraft"]), body_params(body),
                       int(seed))
    return Hop(body, setup.mission, sol, sections, _ws_info(ws))


# ----------------------------------------------------------------------------------------------- sweep
@dataclasses.dataclass(eq=False)
class HopSweep:
    """A t_f sweep of one hop: ``hops`` (one :class:`Hop` per flight time, ascending in h), the utopia
    choice ``selected`` (index into ``hops``), ``distances`` (n,) the utopia distances (dimensionless: t_f
    and final mass each normalized), ``none_converged``, and the front table (:attr:`front`: t_f h,
    fuel kg)."""

    hops: list[Hop]
    selected: int
    distances: np.ndarray
    none_converged: bool

    @property
    def best(self) -> Hop:
        """The selected hop (the utopia point among the converged ones)."""
        return self.hops[self.selected]

    @property
    def front(self) -> pd.DataFrame:
        """tf_h h, fuel_kg kg, m_final_kg kg, converged, status, utopia_distance (dimensionless), selected."""
        return pd.DataFrame({
            "tf_h": [h.tf_h for h in self.hops], "fuel_kg": [h.fuel_kg for h in self.hops],
            "m_final_kg": [float(np.asarray(h.solution.m)[-1]) for h in self.hops],
            "converged": [h.converged for h in self.hops], "status": [h.status for h in self.hops],
            "utopia_distance": self.distances, "selected": np.arange(len(self.hops)) == self.selected})

    def plot(self, path: str | Path) -> Path:
        """The Pareto plot (fuel kg against t_f h, the selection marked) as PNG/PDF/SVG at ``path``."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        df = self.front
        fig, ax = plt.subplots(figsize=(5, 3.5))
        ok = df["converged"].to_numpy()
        ax.plot(df["tf_h"], df["fuel_kg"], "-", color="0.6", lw=1)
        ax.plot(df["tf_h"][ok], df["fuel_kg"][ok], "o", label="converged")
        if (~ok).any():
            ax.plot(df["tf_h"][~ok], df["fuel_kg"][~ok], "x", color="C3", label="not converged")
        b = self.best
        ax.plot([b.tf_h], [b.fuel_kg], "*", ms=14, color="C1", label=f"utopia choice {b.tf_h:g} h")
        ax.set_xlabel("flight time $t_f$ (h)")
        ax.set_ylabel("fuel (kg)")
        ax.legend()
        fig.tight_layout()
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=120)
        plt.close(fig)
        return out


def sweep_hop(body: Body, from_site: SiteLike, to_site: SiteLike, tf_grid_h: Sequence[float] | None = None,
              spacecraft: Spacecraft | Mapping[str, Any] | None = None,
              settings: Mapping[str, Mapping[str, Any]] | None = None, seed: int = 0,
              init: str = "bo") -> HopSweep:
    """The hop solved over a flight-time grid ``tf_grid_h`` (h, ascending; default the schema's
    ``tf_grid_h``), each solve warm-started from the previous one (:func:`hoplib.mission.sweep.sweep`),
    and the utopia-point choice (:func:`hoplib.mission.selection.select_utopia`: nearest to the best
    t_f and the best final mass, both normalized).  Arguments as :func:`design_hop`."""
    from hoplib.mission.selection import select_utopia
    from hoplib.mission.solve import compute_sweep

    grid = [float(t) for t in (schema_defaults_top("tf_grid_h") if tf_grid_h is None else tf_grid_h)]
    if not grid or grid != sorted(grid) or len(set(grid)) != len(grid):
        raise ValueError(f"tf_grid_h must be distinct ascending hours, got {grid}")
    for t in grid:
        check_run(t, seed, init)
    sections = resolve_settings(spacecraft, settings)
    setup = _setup(body, from_site, to_site, sections)
    ws = _warmstart(body, setup, int(seed), init, grid[0], sections)
    sols = compute_sweep(setup, ws, grid, SCPSettings.from_config(sections["scp"]),
                         Spacecraft.from_config(sections["spacecraft"]), body_params(body),
                         int(seed))
    hops = [Hop(body, setup.mission, s, sections, _ws_info(ws)) for s in sols]
    sc = sections["spacecraft"]
    sel = select_utopia(grid, [float(np.asarray(s.m)[-1]) for s in sols], [s.converged for s in sols],
                        float(sc["m_wet_kg"]), float(sc["m_dry_kg"]))
    return HopSweep(hops, int(sel.index), np.asarray(sel.distances, float), bool(sel.none_converged))
