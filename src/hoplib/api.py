"""The public front door: a body from a mesh file, one hop, a flight-time sweep.

    from hoplib import Body, design_hop
    body = Body.from_file("bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
    hop = design_hop(body, 120, (0.75, 0.0, 0.9), tf_h=1.0)
    hop.fuel_kg, hop.status, hop.to_parquet("hop.parquet")

Units: km, s, kg throughout (thrust kN = kg km/s^2, accelerations km/s^2); flight times in hours where a
name says ``_h``.  Every default (spacecraft, SCP, warm start, t_f grid) comes from the packaged config
schema (``hoplib/schemas/config.schema.yaml``); ``settings`` overrides keys section by section.  The body
is one mesh: its exact polyhedral gravity (uniform density) linearizes and replays the dynamics, and the
clearance constraints and the audit are measured on it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hoplib.config import (
    BodyParams,
    ConfigError,
    SCPSettings,
    Spacecraft,
    WarmStartSettings,
    load_schema,
    schema_defaults,
)
from hoplib.io import CONTROL_INTERPOLATION, TRAJECTORY_UNITS, Trajectory, trajectory_frame, write_parquet
from hoplib.models.body import Mission, Shape, ShapeError, Site, ballistic_dv, read_mesh, tangent_basis

__all__ = ["Body", "Hop", "HopSweep", "design_hop", "sweep_hop", "SiteLike", "ShapeError",
           "resolve_settings"]

#: a site: a vertex id (int), body-fixed coordinates (x, y, z) km, or {"lat": deg, "lon": deg}
SiteLike = int | Sequence[float] | Mapping[str, float]


# ------------------------------------------------------------------------------------------------ body
@dataclasses.dataclass(frozen=True, eq=False)
class Body:
    """A small body: a closed triangle mesh in km (body-fixed, spinning about +z), its uniform bulk
    density (kg/m^3) and spin rate ``omega_rad_s`` (rad/s)."""

    shape: Shape
    density_kg_m3: float
    omega_rad_s: float
    name: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.density_kg_m3) and self.density_kg_m3 > 0):
            raise ValueError(f"density_kg_m3 must be a positive density, kg/m^3, got {self.density_kg_m3!r}")
        if not (np.isfinite(self.omega_rad_s) and self.omega_rad_s >= 0):
            raise ValueError(f"omega_rad_s must be a non-negative spin rate, rad/s, got {self.omega_rad_s!r}")

    @classmethod
    def from_file(cls, path: str | Path, density_kg_m3: float, spin_period_h: float | None = None,
                  omega_rad_s: float | None = None, scale: float = 1.0, name: str = "") -> Body:
        """Read a body from a mesh file.

        path: ``.tab`` (PDS plate model, ``v``/``f`` records; facets 0- or 1-based, detected and checked),
        ``.icq`` (ICQ), or a file trimesh loads (``.obj``, ``.ply``, ``.stl``, ``.off``); coordinates in km
        (``scale`` multiplies them: 1e-3 for a mesh in metres).  density_kg_m3: bulk density, kg/m^3.
        Spin about +z: ``spin_period_h`` (h) or ``omega_rad_s`` (rad/s), exactly one of them.
        The mesh must be closed, consistently outward-oriented, of positive volume; a mean radius above
        1000 km without ``scale`` is taken as a metre mesh.  Every problem raises one
        :class:`hoplib.models.body.ShapeError` (a ``ValueError``) naming it.
        """
        if (spin_period_h is None) == (omega_rad_s is None):
            raise ValueError("give exactly one of spin_period_h (h) and omega_rad_s (rad/s)")
        if spin_period_h is not None:
            if not (np.isfinite(spin_period_h) and spin_period_h > 0):
                raise ValueError(f"spin_period_h must be a positive number of hours, got {spin_period_h!r}")
            omega_rad_s = 2.0 * math.pi / (float(spin_period_h) * 3600.0)
        shape = read_mesh(path, scale=scale)
        return cls(shape, float(density_kg_m3), float(omega_rad_s), name or Path(path).stem)

    @property
    def volume_km3(self) -> float:
        """Enclosed volume, km^3."""
        return float(self.shape.volume)

    @property
    def mu_km3_s2(self) -> float:
        """Gravitational parameter G rho V of the uniform polyhedron, km^3/s^2."""
        return float(self.shape.mu(self.density_kg_m3))

    @property
    def mean_radius_km(self) -> float:
        """Radius of the sphere of the same volume, km."""
        return float((3.0 * self.volume_km3 / (4.0 * math.pi)) ** (1.0 / 3.0))

    @property
    def surface_tol_km(self) -> float:
        """How far off the surface a requested site may lie: the mesh's mean edge length, km."""
        e, v = self.shape.edges, self.shape.vertices
        return float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())

    @property
    def gravity(self) -> Any:
        """The exact polyhedral gravity (:class:`hoplib.models.gravity.polyhedron.PolyhedralGravity`)."""
        return _gravity(self)

    def site(self, where: SiteLike, name: str = "", normal_radius_km: float | None = None) -> Site:
        """A surface site: ``where`` is a vertex id (int), body-fixed ``(x, y, z)`` km, or
        ``{"lat": deg, "lon": deg}`` (planetocentric: the outermost surface point along that direction
        from the origin).  The point is projected onto the surface (the closest surface point) with its
        local normal, the area-weighted mean normal of the facets within ``normal_radius_km`` (km;
        default ``scp.site_normal_radius_km`` of the schema), as the safe formulation does.  A point
        farther than :attr:`surface_tol_km` from the surface is refused (ValueError with the distance)."""
        from hoplib.models.geometry import project_site, signed_clearance

        radius = float(schema_defaults("scp")["site_normal_radius_km"] if normal_radius_km is None
                       else normal_radius_km)
        label = name or _site_text(where)
        p = self._point(where, label)
        d = float(signed_clearance(self.shape, p[None])[0])
        if abs(d) > self.surface_tol_km:
            where_ = "outside" if d > 0 else "inside"
            raise ValueError(f"site {label}: {abs(d):.3f} km {where_} the surface of "
                             f"{self.name or 'the body'} "
                             f"(more than {self.surface_tol_km:.3f} km, its mean edge length)")
        n0 = np.array([0.0, 0.0, 1.0])
        raw = Site(label, -1, p, p.copy(), 0.0, n0, tangent_basis(n0))
        return project_site(self.shape, raw, radius)

    def _point(self, where: SiteLike, label: str) -> np.ndarray:
        if isinstance(where, (int, np.integer)) and not isinstance(where, bool):
            i = int(where)
            if not 0 <= i < len(self.shape.vertices):
                n = len(self.shape.vertices)
                raise ValueError(f"site {label}: vertex id {i} out of range 0..{n - 1}")
            return self.shape.vertices[i].astype(float).copy()
        if isinstance(where, Mapping):
            if set(where) != {"lat", "lon"}:
                raise ValueError(f"site {label}: a mapping site needs exactly the keys 'lat' and 'lon' (deg)")
            return _surface_along(self.shape, float(where["lat"]), float(where["lon"]), label)
        p = np.asarray(where, float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"site {label}: give a vertex id, finite (x, y, z) km "
                             "or {'lat': deg, 'lon': deg}")
        return p


def _site_text(where: Any) -> str:
    if isinstance(where, Mapping):
        return f"lat {where.get('lat')} lon {where.get('lon')}"
    if isinstance(where, (int, np.integer)):
        return f"vertex {int(where)}"
    return "(" + ", ".join(f"{float(x):g}" for x in np.asarray(where, float).reshape(-1)) + ")"


def _surface_along(shape: Shape, lat_deg: float, lon_deg: float, label: str) -> np.ndarray:
    """The outermost intersection of the ray from the origin at (lat, lon) deg with the mesh, km."""
    if not (np.isfinite(lat_deg) and np.isfinite(lon_deg) and -90.0 <= lat_deg <= 90.0):
        raise ValueError(f"site {label}: latitude must be in [-90, 90] deg and longitude finite")
    la, lo = np.radians(lat_deg), np.radians(lon_deg)
    u = np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])
    fv = shape.face_vertices
    e1, e2 = fv[:, 1] - fv[:, 0], fv[:, 2] - fv[:, 0]
    h = np.cross(u, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-15
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = -fv[:, 0]
    a = inv * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    b = inv * (q @ u)
    t = inv * np.einsum("ij,ij->i", e2, q)
    hit = ok & (a >= 0) & (b >= 0) & (a + b <= 1) & (t > 0)
    if not hit.any():
        raise ValueError(f"site {label}: the ray from the origin does not meet the surface "
                         "(is the origin inside the body?)")
    return u * float(t[hit].max())


_GRAVITY: dict[int, tuple[Any, Any]] = {}


def _gravity(body: Body) -> Any:
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    ent = _GRAVITY.get(id(body))
    if ent is None or ent[0] is not body:
        ent = (body, PolyhedralGravity(body.shape, body.density_kg_m3))
        _GRAVITY.clear()
        _GRAVITY[id(body)] = ent
    return ent[1]


# -------------------------------------------------------------------------------------------- settings
def _section(name: str, overrides: Mapping[str, Any] | None) -> dict:
    """Config section ``name``: the schema's defaults with ``overrides``, validated against the schema."""
    import jsonschema

    sec = {**schema_defaults(name), **dict(overrides or {})}
    schema = load_schema()
    sub = {**schema["properties"][name], "definitions": schema.get("definitions", {})}
    err = next(iter(jsonschema.Draft202012Validator(sub).iter_errors(sec)), None)
    if err is not None:
        where = "/".join(str(p) for p in err.absolute_path)
        raise ConfigError(f"settings {name}{'/' + where if where else ''}: {err.message}")
    return sec


def resolve_settings(spacecraft: Spacecraft | Mapping[str, Any] | None,
             settings: Mapping[str, Mapping[str, Any]] | None) -> dict:
    """The config sections a hop uses (``spacecraft``, ``scp``, ``warmstart``, ``selection``): the packaged
    schema's defaults with the overrides, validated (ConfigError naming the key otherwise)."""
    settings = dict(settings or {})
    unknown = sorted(set(settings) - {"scp", "warmstart", "selection", "spacecraft"})
    if unknown:
        raise ConfigError(f"settings: unknown section(s) {unknown}; use scp, warmstart, selection")
    if isinstance(spacecraft, Spacecraft):
        spacecraft = dataclasses.asdict(spacecraft)
    sc = _section("spacecraft", {**dict(settings.get("spacecraft", {})), **dict(spacecraft or {})})
    if sc["m_dry_kg"] >= sc["m_wet_kg"]:
        raise ConfigError("spacecraft: m_dry_kg must be smaller than m_wet_kg")
    out = {"spacecraft": sc}
    for name in ("scp", "warmstart", "selection"):
        out[name] = _section(name, settings.get(name))
    if out["scp"]["gravity_source"] != "exact":
        raise ConfigError("settings scp/gravity_source: the API flies on the body's exact polyhedral "
                          "gravity; the grid is the pipeline's (set 'exact')")
    return out


def _body_section(body: Body) -> dict:
    return {"omega_rad_s": body.omega_rad_s, "density_kg_m3": body.density_kg_m3,
            "mu_km3_s2": body.mu_km3_s2, "mean_radius_km": body.mean_radius_km}


def _body_params(body: Body) -> BodyParams:
    """The body's settings (rotation rad/s, density kg/m^3, mu km^3/s^2, mean radius km)."""
    return BodyParams.from_config(_body_section(body))


# ------------------------------------------------------------------------------------------------- hop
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
        """"converged", "max_iterations", "solver_failed", "unsafe" (audit failed) or "unflyable"."""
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
        clearance km (exact signed distance to the body), cruise (bool); units in :data:`TRAJECTORY_UNITS`.
        A fresh copy each time."""
        return self._frame.copy()

    @functools.cached_property
    def _frame(self) -> pd.DataFrame:
        from hoplib.models.geometry import cruise_mask, signed_clearance

        r = np.asarray(self.solution.r, float)
        cl = signed_clearance(self.body.shape, r)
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
                     "sha256": self.body.shape.sha256, **_body_section(self.body)},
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
    from hoplib.mission.setup import HopSetup
    from hoplib.scp import HopModels

    radius = float(sections["scp"]["site_normal_radius_km"])
    a, b = body.site(from_site, normal_radius_km=radius), body.site(to_site, normal_radius_km=radius)
    d = float(np.linalg.norm(b.position - a.position))
    if d == 0.0:
        raise ValueError("from_site and to_site are the same surface point")
    mission = Mission("hop", a, b, d, ballistic_dv(d, body.mu_km3_s2, body.mean_radius_km))
    g = body.gravity
    models = HopModels(gravity=g, clearance=body.shape, audit=body.shape, replay_gravity=g)
    return HopSetup(body.shape, models, mission, mission, "exact polyhedron",
                    str(sections["scp"]["formulation"]))


def _warmstart(body: Body, setup: Any, seed: int, init: str, tf_h: float, sections: dict) -> Any:
    from hoplib.mission.solve import WarmStartInputs, compute_warmstart

    inputs = WarmStartInputs(WarmStartSettings.from_config(sections["warmstart"]),
                             Spacecraft.from_config(sections["spacecraft"]), _body_params(body))
    return compute_warmstart(body.shape, body.gravity, setup.mission, seed, init, tf_h, inputs)


def _ws_info(ws: Any) -> dict:
    return {"init": ws.init, "j_bo": float(ws.j_bo), "p1_km": np.asarray(ws.p1_km, float).tolist(),
            "clears": bool(ws.clears)}


def _check_run(tf_h: float, seed: int, init: str) -> None:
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
    :meth:`Body.site`; projected onto the surface with their local normals).  spacecraft: a
    :class:`hoplib.config.Spacecraft` or a mapping of its keys (masses kg, thrust_max_kN kN, isp_s s,
    g0_m_s2 m/s^2) overriding the schema's defaults.  settings: overrides per config section
    (``{"scp": {...}, "warmstart": {...}}``; keys and defaults as in the packaged schema).  seed: of the
    BO warm start; init: "bo" (physics-informed Bayesian optimization of a Bezier reference) or "line".
    Returns a :class:`Hop` (status "converged" means the SCP converged and the audit passed).
    Bad input raises ValueError (ConfigError for settings) before any solve.
    """
    from hoplib.mission.solve import solve_single

    _check_run(tf_h, seed, init)
    sections = resolve_settings(spacecraft, settings)
    setup = _setup(body, from_site, to_site, sections)
    ws = _warmstart(body, setup, int(seed), init, float(tf_h), sections)
    sol = solve_single(setup, ws, float(tf_h), SCPSettings.from_config(sections["scp"]),
                       Spacecraft.from_config(sections["spacecraft"]), _body_params(body),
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
        _check_run(t, seed, init)
    sections = resolve_settings(spacecraft, settings)
    setup = _setup(body, from_site, to_site, sections)
    ws = _warmstart(body, setup, int(seed), init, grid[0], sections)
    sols = compute_sweep(setup, ws, grid, SCPSettings.from_config(sections["scp"]),
                         Spacecraft.from_config(sections["spacecraft"]), _body_params(body),
                         int(seed))
    hops = [Hop(body, setup.mission, s, sections, _ws_info(ws)) for s in sols]
    sc = sections["spacecraft"]
    sel = select_utopia(grid, [float(np.asarray(s.m)[-1]) for s in sols], [s.converged for s in sols],
                        float(sc["m_wet_kg"]), float(sc["m_dry_kg"]))
    return HopSweep(hops, int(sel.index), np.asarray(sel.distances, float), bool(sel.none_converged))


def schema_defaults_top(key: str) -> Any:
    """The packaged schema's default of top-level key ``key`` (e.g. ``tf_grid_h``, hours)."""
    prop = load_schema()["properties"].get(key)
    if prop is None or "default" not in prop:
        raise ConfigError(f"the config schema has no default for {key!r}")
    return prop["default"]

