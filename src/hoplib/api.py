"""The public front door: a body from a mesh file, one hop, a flight-time sweep.

    from hoplib import Body, design_hop
    body = Body.from_file("bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
    hop = design_hop(body, 120, (0.75, 0.0, 0.9), tf_h=1.0)
    hop.fuel_kg, hop.status, hop.to_parquet("hop.parquet")

Units: km, s, kg throughout (thrust kN = kg km/s^2, accelerations km/s^2); flight times in hours where a
name says ``_h``.  Every default (spacecraft, SCP, warm start, t_f grid) comes from the packaged config
schema (``hoplib/schemas/config.schema.yaml``); ``settings`` overrides keys section by section.  A body
read from one file is one mesh: its exact polyhedral gravity (uniform density) linearizes and replays the
dynamics, and the clearance constraints and the audit are measured on it.  A body may also carry a finer
clearance mesh and audit mesh (:meth:`Body.with_shapes`) and a gravity grid (:meth:`Body.with_gravity_grid`,
used when ``scp.gravity_source`` is ``grid``); :meth:`Body.from_config` is the study's Eros as the pipeline
flies it (gravity on ``eros001708.tab``, clearance and audit on ``eros022540.tab``).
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
    GravityGridSettings,
    MeshSettings,
    SCPSettings,
    Spacecraft,
    WarmStartSettings,
    load_schema,
    schema_defaults,
)
from hoplib.io import CONTROL_INTERPOLATION, TRAJECTORY_UNITS, Trajectory, trajectory_frame, write_parquet
from hoplib.models.body import (
    Mission,
    Shape,
    ShapeError,
    Site,
    ballistic_dv,
    read_mesh,
    snap_site,
    tangent_basis,
)

__all__ = ["Body", "Hop", "HopSweep", "Tour", "design_hop", "sweep_hop", "design_tour", "SiteLike",
           "ShapeError", "resolve_settings", "mesh_checks", "data_path", "schema_defaults_top"]

#: a site: a vertex id (int), body-fixed coordinates (x, y, z) km, or a mapping: {"lat": deg, "lon": deg},
#: {"vertex": id} or {"xyz": (x, y, z) km}, each with an optional "name"
SiteLike = int | Sequence[float] | Mapping[str, Any]


# ------------------------------------------------------------------------------------------------ body
@dataclasses.dataclass(frozen=True, eq=False)
class Body:
    """A small body: a closed triangle mesh in km (body-fixed, spinning about +z), its uniform bulk
    density (kg/m^3) and spin rate ``omega_rad_s`` (rad/s).

    shape: the gravity mesh (its exact polyhedral gravity linearizes and replays the dynamics).
    clearance_shape: the mesh the clearance constraints and the sites are built on (safe formulation;
    None: ``shape``); audit_shape: the mesh every audit measures clearance on (None: the clearance
    shape), e.g. a finer plate model, as the pipeline audits on ``eros022540.tab``.  gravity_grid: a
    :class:`hoplib.models.gravity.grid.field.GravityGrid` of ``shape`` used by the linearization when
    ``scp.gravity_source`` is ``grid`` (None: exact gravity only).  baseline: (mu km^3/s^2, mean radius
    km) of the flat-body ballistic baseline (None: the polyhedron's).  mesh: the site checks
    (:class:`hoplib.config.MeshSettings`; None: the schema's ``mesh`` defaults)."""

    shape: Shape
    density_kg_m3: float
    omega_rad_s: float
    name: str = ""
    clearance_shape: Shape | None = None
    audit_shape: Shape | None = None
    gravity_grid: Any = None
    baseline: tuple[float, float] | None = None
    mesh: MeshSettings | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.density_kg_m3) and self.density_kg_m3 > 0):
            raise ValueError(f"density_kg_m3 must be a positive density, kg/m^3, got {self.density_kg_m3!r}")
        if not (np.isfinite(self.omega_rad_s) and self.omega_rad_s >= 0):
            raise ValueError(f"omega_rad_s must be a non-negative spin rate, rad/s, got {self.omega_rad_s!r}")

    @classmethod
    def from_file(cls, path: str | Path, density_kg_m3: float, spin_period_h: float | None = None,
                  omega_rad_s: float | None = None, scale: float = 1.0, name: str = "",
                  mesh: MeshSettings | Mapping[str, Any] | None = None) -> Body:
        """Read a body from a mesh file.

        path: ``.tab`` (PDS plate model, ``v``/``f`` records; facets 0- or 1-based, detected and checked),
        ``.icq`` (ICQ), or a file trimesh loads (``.obj``, ``.ply``, ``.stl``, ``.off``); coordinates in km
        (``scale`` multiplies them: 1e-3 for a mesh in metres).  density_kg_m3: bulk density, kg/m^3.
        Spin about +z: ``spin_period_h`` (h) or ``omega_rad_s`` (rad/s), exactly one of them.
        The mesh must be closed, consistently outward-oriented, of positive volume; a mean radius above
        ``mesh.metre_radius_km`` (km; schema default 1000 km) without ``scale`` is taken as a metre mesh.
        mesh: :class:`hoplib.config.MeshSettings` or a mapping overriding keys of the schema's ``mesh``
        section.  Every problem raises one :class:`hoplib.models.body.ShapeError` (a ``ValueError``)
        naming it.  One mesh serves gravity, clearance and audit; :meth:`with_shapes` and
        :meth:`with_gravity_grid` add others.
        """
        if (spin_period_h is None) == (omega_rad_s is None):
            raise ValueError("give exactly one of spin_period_h (h) and omega_rad_s (rad/s)")
        if spin_period_h is not None:
            if not (np.isfinite(spin_period_h) and spin_period_h > 0):
                raise ValueError(f"spin_period_h must be a positive number of hours, got {spin_period_h!r}")
            omega_rad_s = 2.0 * math.pi / (float(spin_period_h) * 3600.0)
        checks = mesh_checks(mesh)
        shape = read_mesh(path, scale=scale, mesh=checks)
        return cls(shape, float(density_kg_m3), float(omega_rad_s), name or Path(path).stem, mesh=checks)

    @classmethod
    def from_config(cls, config: str | Path | Mapping[str, Any] | None = None,
                    gravity_grid: str | Path | None = None) -> Body:
        """The study's body from a project config (a YAML path, a config mapping, or None: the default
        ``config/config.yaml``; validated, the packaged schema filling every default): gravity on
        ``data.shape`` (the paper's 1708-plate Eros), clearance constraints and sites on
        ``data.clearance_shape`` and audits on ``data.audit_shape`` (both ``eros022540.tab`` by default),
        density (kg/m^3), spin (rad/s) and the ballistic baseline's mu (km^3/s^2) and mean radius (km) from
        ``body``.  The PDS files are found as the pipeline finds them (``resources/``, the folders of
        ``data.search_path_env``, else downloaded and sha256-checked).  gravity_grid: a grid Parquet file
        the pipeline built (``resources/gravity_grid.parquet``) for :attr:`gravity_grid` (None: none)."""
        from hoplib.config import load_config, validate_config

        if isinstance(config, Mapping):
            cfg = validate_config(json_copy(config))
        else:
            cfg = load_config(config)
        data, bp = cfg["data"], cfg["body"]
        shapes: dict[str, Shape] = {}
        for key in ("shape", "clearance_shape", "audit_shape"):
            if data[key] not in shapes:
                shapes[data[key]] = read_mesh(data_path(cfg, key))
        body = cls(shapes[data["shape"]], float(bp["density_kg_m3"]), float(bp["omega_rad_s"]),
                   Path(data["shape"]).stem, shapes[data["clearance_shape"]], shapes[data["audit_shape"]],
                   baseline=(float(bp["mu_km3_s2"]), float(bp["mean_radius_km"])))
        return body if gravity_grid is None else body.with_gravity_grid(gravity_grid)

    def with_shapes(self, clearance: str | Path | Shape | None = None,
                    audit: str | Path | Shape | None = None) -> Body:
        """This body with another clearance mesh (constraints and sites, safe formulation) and/or audit
        mesh: a :class:`hoplib.models.body.Shape` or a mesh file :func:`hoplib.models.body.read_mesh`
        reads (km).  Both must describe the same body as :attr:`shape`: their volumes (km^3) must agree
        within ``mesh.volume_rel_tol`` (schema default 0.05)."""
        tol = float((self.mesh or mesh_checks(None)).volume_rel_tol)

        def read(v: str | Path | Shape | None, current: Shape | None) -> Shape | None:
            if v is None:
                return current
            sh = v if isinstance(v, Shape) else read_mesh(v, mesh=self.mesh)
            if abs(sh.volume / self.shape.volume - 1.0) > tol:
                raise ShapeError(f"{sh.source}: volume {sh.volume:.4g} km^3 is not that of "
                                 f"{self.name or 'the body'} ({self.shape.volume:.4g} km^3): another body?")
            return sh

        return dataclasses.replace(self, clearance_shape=read(clearance, self.clearance_shape),
                                   audit_shape=read(audit, self.audit_shape))

    def with_gravity_grid(self, grid: str | Path | GravityGridSettings | Mapping[str, Any] | None = None
                          ) -> Body:
        """This body with a gravity grid of :attr:`shape` (used when ``scp.gravity_source`` is ``grid``):
        a grid Parquet file (built by the pipeline for this mesh and density; a mismatch raises
        :class:`hoplib.models.gravity.grid.store.GridMismatchError`), or built now from
        :class:`hoplib.config.GravityGridSettings` / a mapping overriding the schema's ``gravity_grid``
        section (spacing km, box half extents km; None: the schema's defaults, 0.1 km: minutes)."""
        if isinstance(grid, (str, Path)):
            from hoplib.models.gravity.grid.store import load_grid

            return dataclasses.replace(self, gravity_grid=load_grid(grid, self.gravity))
        from hoplib.models.gravity.grid.field import GravityGrid
        from hoplib.models.gravity.grid.layout import OuterLevel

        gs = grid if isinstance(grid, GravityGridSettings) else GravityGridSettings.from_config(
            _section("gravity_grid", grid))
        outer = None if gs.outer_half_extent_km is None else OuterLevel(gs.outer_half_extent_km,
                                                                       gs.outer_factor, None)
        field = GravityGrid.build(self.gravity, float(gs.spacing_km), list(gs.half_extent_km), outer=outer)
        return dataclasses.replace(self, gravity_grid=field)

    @property
    def clearance(self) -> Shape:
        """The mesh the clearance constraints and the sites are built on (safe formulation), km."""
        return self.clearance_shape if self.clearance_shape is not None else self.shape

    @property
    def audit(self) -> Shape:
        """The mesh every audit measures clearance on, km: :attr:`audit_shape`, else :attr:`clearance`."""
        return self.audit_shape if self.audit_shape is not None else self.clearance

    def constraint_shape(self, formulation: str) -> Shape:
        """The mesh of the clearance constraints (km): :attr:`clearance` in the ``safe`` formulation, the
        gravity mesh :attr:`shape` in the ``paper`` one (as the published method)."""
        return self.shape if formulation == "paper" else self.clearance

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
        """How far off the surface a requested site may lie, km: ``mesh.site_tolerance_edges`` (schema
        default 1) times the gravity mesh's mean edge length."""
        e, v = self.shape.edges, self.shape.vertices
        edge = float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())
        return float((self.mesh or mesh_checks(None)).site_tolerance_edges) * edge

    @property
    def gravity(self) -> Any:
        """The exact polyhedral gravity (:class:`hoplib.models.gravity.polyhedron.PolyhedralGravity`)."""
        return _gravity(self)

    def site(self, where: SiteLike, name: str = "", normal_radius_km: float | None = None) -> Site:
        """A surface site: ``where`` is a vertex id (int) of :attr:`shape`, body-fixed ``(x, y, z)`` km,
        ``{"lat": deg, "lon": deg}`` (planetocentric: the outermost surface point along that direction
        from the origin), ``{"vertex": id}`` or ``{"xyz": (x, y, z)}`` (km); a mapping may add ``"name"``.
        The point is projected onto the clearance surface (the closest point of :attr:`clearance`) with
        its local normal, the area-weighted mean normal of the facets within ``normal_radius_km`` (km;
        default ``scp.site_normal_radius_km`` of the schema), as the safe formulation does.  A point
        farther than :attr:`surface_tol_km` from the surface is refused (ValueError with the distance)."""
        radius = float(schema_defaults("scp")["site_normal_radius_km"] if normal_radius_km is None
                       else normal_radius_km)
        return self._sites(where, name, radius, "safe")[1]

    def _sites(self, where: SiteLike, name: str, radius: float, formulation: str) -> tuple[Site, Site]:
        """(the site on the gravity mesh, the site the constraints use): ``paper``: both the nearest
        vertex of :attr:`shape` with its normal; ``safe``: projected onto :attr:`shape` (a vertex id
        stays that vertex) and then onto :attr:`clearance` with its local normal."""
        from hoplib.models.geometry import project_site, signed_clearance

        label = name or _site_name(where) or _site_text(where)
        p = self._point(where, label)
        d = float(signed_clearance(self.shape, p[None])[0])
        if abs(d) > self.surface_tol_km:
            where_ = "outside" if d > 0 else "inside"
            edges = (self.mesh or mesh_checks(None)).site_tolerance_edges
            raise ValueError(f"site {label}: {abs(d):.3f} km {where_} the surface of "
                             f"{self.name or 'the body'} "
                             f"(more than {self.surface_tol_km:.3f} km: {edges:g} x its mean edge length)")
        if formulation == "paper":
            s = snap_site(self.shape, label, p)
            return s, s
        n0 = np.array([0.0, 0.0, 1.0])
        on = project_site(self.shape, Site(label, -1, p, p.copy(), 0.0, n0, tangent_basis(n0)), radius)
        vertex = _vertex_of(where)
        if vertex is not None:  # exactly the vertex asked for
            on = dataclasses.replace(on, vertex=vertex, position=p.copy(), snap_km=0.0)
        return on, (on if self.clearance is self.shape else project_site(self.clearance, on, radius))

    def _point(self, where: SiteLike, label: str) -> np.ndarray:
        vertex = _vertex_of(where)
        if vertex is not None:
            if not 0 <= vertex < len(self.shape.vertices):
                n = len(self.shape.vertices)
                raise ValueError(f"site {label}: vertex id {vertex} out of range 0..{n - 1}")
            return self.shape.vertices[vertex].astype(float).copy()
        if isinstance(where, Mapping):
            keys = set(where) - {"name"}
            if keys == {"xyz"}:
                return self._point(where["xyz"], label)
            if keys != {"lat", "lon"}:
                raise ValueError(f"site {label}: a mapping site needs the keys 'lat' and 'lon' (deg), "
                                 "'vertex' or 'xyz' (km), and may add 'name'")
            return _surface_along(self.shape, float(where["lat"]), float(where["lon"]), label)
        p = np.asarray(where, float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"site {label}: give a vertex id, finite (x, y, z) km "
                             "or {'lat': deg, 'lon': deg}")
        return p


def mesh_checks(mesh: MeshSettings | Mapping[str, Any] | None) -> MeshSettings:
    """The mesh and site checks (:class:`hoplib.config.MeshSettings`: metre-mesh radius km, site tolerance in
    mean edge lengths) from settings, a mapping overriding the schema's ``mesh`` section, or None (the
    schema's defaults); a bad key raises ConfigError naming it."""
    if isinstance(mesh, MeshSettings):
        return mesh
    return MeshSettings.from_config(_section("mesh", mesh))


def data_path(cfg: Mapping[str, Any], key: str = "shape") -> Path:
    """The file of ``data.<key>`` of a validated config (``shape``, ``clearance_shape``, ``audit_shape``:
    plate models, vertices in km): ``resources/<name>`` when its sha256 matches, else found in the folders
    of ``data.search_path_env`` or downloaded (:func:`hoplib.data.locate`)."""
    from hoplib.data import locate, sha256_file

    name = cfg["data"][key]
    local = Path("resources") / name
    if local.is_file() and sha256_file(local) == cfg["data"]["files"][name]["sha256"]:
        return local
    return locate(name, cfg["data"]["files"],
                  search_path_env=cfg["data"].get("search_path_env", "HOPLIB_DATA_DIR"))


def json_copy(obj: Any) -> Any:
    """A deep copy of a config mapping (plain dicts and lists)."""
    import json

    return json.loads(json.dumps(obj, default=lambda o: list(o) if isinstance(o, tuple) else str(o)))


def _vertex_of(where: Any) -> int | None:
    if isinstance(where, Mapping) and "vertex" in where:
        return int(where["vertex"])
    if isinstance(where, (int, np.integer)) and not isinstance(where, bool):
        return int(where)
    return None


def _site_name(where: Any) -> str:
    return str(where.get("name", "")) if isinstance(where, Mapping) else ""


def _site_text(where: Any) -> str:
    if _vertex_of(where) is not None:
        return f"vertex {_vertex_of(where)}"
    if isinstance(where, Mapping):
        if "xyz" in where:
            return _site_text(where["xyz"])
        return f"lat {where.get('lat')} lon {where.get('lon')}"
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
    return out


def _body_section(body: Body) -> dict:
    mu, rbar = body.baseline or (body.mu_km3_s2, body.mean_radius_km)
    return {"omega_rad_s": body.omega_rad_s, "density_kg_m3": body.density_kg_m3,
            "mu_km3_s2": float(mu), "mean_radius_km": float(rbar)}


def _solve_gravity(body: Body, scp: Mapping[str, Any]) -> tuple[Any, str]:
    """The gravity of the linearization (``scp.gravity_source``) and one line naming it."""
    if scp["gravity_source"] == "grid":
        if body.gravity_grid is None:
            raise ConfigError("settings scp/gravity_source: 'grid' needs a body with a gravity grid "
                              "(Body.with_gravity_grid, Body.from_config(gravity_grid=...)); or set 'exact'")
        return body.gravity_grid, "gravity grid"
    return body.gravity, "exact polyhedral gravity"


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
                     "audit_source": self.body.audit.source, **_body_section(self.body)},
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
    base = _body_section(body)
    coarse = Mission("hop", ca, cb, d, ballistic_dv(d, base["mu_km3_s2"], base["mean_radius_km"]))
    gravity, gdesc = _solve_gravity(body, scp)
    models = _models(body, gravity, formulation)
    mission = dataclasses.replace(coarse, origin=fa, target=fb)
    return HopSetup(body.shape, models, mission, coarse, gdesc, formulation)


def _models(body: Body, gravity: Any, formulation: str) -> Any:
    from hoplib.scp import HopModels

    return HopModels(gravity=gravity, clearance=body.constraint_shape(formulation), audit=body.audit,
                     replay_gravity=body.gravity)


def _warmstart(body: Body, setup: Any, seed: int, init: str, tf_h: float, sections: dict) -> Any:
    from hoplib.mission.solve import WarmStartInputs, compute_warmstart

    inputs = WarmStartInputs(WarmStartSettings.from_config(sections["warmstart"]),
                             Spacecraft.from_config(sections["spacecraft"]), _body_params(body))
    return compute_warmstart(body.shape, setup.models.gravity, setup.coarse_mission, seed, init, tf_h, inputs)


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



# ------------------------------------------------------------------------------------------------ tour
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
        _check_run(t, seed, init)
    sections = resolve_settings(spacecraft, {k: v for k, v in (settings or {}).items() if k != "tour"})
    options = TourOptions.from_config({**_section("tour", (settings or {}).get("tour")), "start": start,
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
    gravity, gdesc = _solve_gravity(body, scp)
    models = _models(body, gravity, formulation)
    ts = TourSettings(Spacecraft.from_config(sections["spacecraft"]), _body_params(body),
                      SCPSettings.from_config(scp), WarmStartSettings.from_config(sections["warmstart"]),
                      tuple(grid), int(seed), init, {}, str(options.warm_start))
    legs = HopLegs(body.shape, models, gdesc, on_gravity, ts)
    plan = plan_tour(names, start, legs.cost_matrix(names), legs, float(sections["spacecraft"]["m_wet_kg"]),
                     options)
    return Tour(body, plan, legs, {**sections, "tour": dataclasses.asdict(options)})
