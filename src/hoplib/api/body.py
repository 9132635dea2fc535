"""The body of the front door: :class:`Body` (a mesh file with a density and a spin, or the study's Eros from
a config), its sites (:data:`SiteLike`), and the helpers that read the mesh checks and the data files.

Units: km, s, kg throughout; densities kg/m^3, spin rad/s.  A body read from one file is one mesh: its exact
polyhedral gravity (uniform density) linearizes and replays the dynamics, and the clearance constraints and
the audit are measured on it.  A body may also carry a finer clearance mesh and audit mesh
(:meth:`Body.with_shapes`) and a gravity grid (:meth:`Body.with_gravity_grid`, used when
``scp.gravity_source`` is ``grid``); :meth:`Body.from_config` is the study's Eros as the pipeline flies it
(gravity on ``eros001708.tab``, clearance and audit on ``eros022540.tab``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.api.settings import settings_section
from hoplib.config import (
    BodyParams,
    ConfigError,
    GravityGridSettings,
    MeshSettings,
    schema_defaults,
)
from hoplib.models.body import (
    Shape,
    ShapeError,
    Site,
    read_mesh,
    snap_site,
    tangent_basis,
)

#: a site: a vertex id (int), body-fixed coordinates (x, y, z) km, or a mapping: {"lat": deg, "lon": deg},
#: {"vertex": id} or {"xyz": (x, y, z) km}, each with an optional "name"
SiteLike = int | Sequence[float] | Mapping[str, Any]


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
            settings_section("gravity_grid", grid))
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
    return MeshSettings.from_config(settings_section("mesh", mesh))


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


def body_section(body: Body) -> dict:
    """The config ``body`` section of ``body``: spin ``omega_rad_s`` (rad/s), ``density_kg_m3`` (kg/m^3), and
    the ballistic baseline's ``mu_km3_s2`` (km^3/s^2) and ``mean_radius_km`` (km)."""
    mu, rbar = body.baseline or (body.mu_km3_s2, body.mean_radius_km)
    return {"omega_rad_s": body.omega_rad_s, "density_kg_m3": body.density_kg_m3,
            "mu_km3_s2": float(mu), "mean_radius_km": float(rbar)}


def solve_gravity(body: Body, scp: Mapping[str, Any]) -> tuple[Any, str]:
    """The gravity of the linearization (``scp.gravity_source``) and one line naming it."""
    if scp["gravity_source"] == "grid":
        if body.gravity_grid is None:
            raise ConfigError("settings scp/gravity_source: 'grid' needs a body with a gravity grid "
                              "(Body.with_gravity_grid, Body.from_config(gravity_grid=...)); or set 'exact'")
        return body.gravity_grid, "gravity grid"
    return body.gravity, "exact polyhedral gravity"


def body_params(body: Body) -> BodyParams:
    """The body's settings (rotation rad/s, density kg/m^3, mu km^3/s^2, mean radius km)."""
    return BodyParams.from_config(body_section(body))

