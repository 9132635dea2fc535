"""Body model: the polyhedral shape, surface sites and the mission catalog.

Units: km for every length, km^3/s^2 for mu, km/s^2 for accelerations, m/s for the
ballistic Delta-V that the paper prints.  Facet indices are 0-based, faces are
outward-oriented (counter-clockwise seen from outside).
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from hoplib.config import MeshSettings, schema_defaults

__all__ = [
    "ShapeError",
    "Shape",
    "load_shape",
    "read_mesh",
    "check_units",
    "mesh_settings",
    "MESH_SUFFIXES",
    "Site",
    "snap_site",
    "Mission",
    "mission_catalog",
    "ballistic_dv",
    "G_KM3_KG_S2",
]

#: Newtonian constant of gravitation, km^3 / (kg s^2)  (CODATA 2018: 6.67430e-11 m^3/(kg s^2)).
G_KM3_KG_S2 = 6.67430e-20


class ShapeError(ValueError):
    """A shape file that is truncated, corrupt or not a closed outward-oriented 2-manifold."""


@dataclass(frozen=True)
class Shape:
    """Closed triangulated surface.

    vertices: (n, 3) float64, km, body-fixed frame.
    faces:    (m, 3) int64, 0-based vertex indices, outward (counter-clockwise) orientation.
    sha256:   digest of the file the shape was read from ("" when built in memory).
    """

    vertices: np.ndarray
    faces: np.ndarray
    sha256: str = ""
    source: str = ""

    @cached_property
    def face_vertices(self) -> np.ndarray:
        """(m, 3, 3) corner coordinates of every face, km."""
        return self.vertices[self.faces]

    @cached_property
    def face_cross(self) -> np.ndarray:
        """(m, 3) (b - a) x (c - a): twice the area times the outward unit normal, km^2."""
        fv = self.face_vertices
        return np.cross(fv[:, 1] - fv[:, 0], fv[:, 2] - fv[:, 0])

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) face areas, km^2."""
        return 0.5 * np.linalg.norm(self.face_cross, axis=1)

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) outward unit normals."""
        c = self.face_cross
        return c / np.linalg.norm(c, axis=1)[:, None]

    @cached_property
    def face_centroids(self) -> np.ndarray:
        """(m, 3) face centroids, km."""
        return self.face_vertices.mean(axis=1)

    @cached_property
    def edges(self) -> np.ndarray:
        """(e, 2) unique undirected edges (sorted vertex pairs)."""
        f = self.faces
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        return np.unique(np.sort(e, axis=1), axis=0)

    @cached_property
    def volume(self) -> float:
        """Enclosed volume, km^3 (divergence theorem; positive for outward faces)."""
        fv = self.face_vertices
        return float(np.einsum("ij,ij->i", fv[:, 0], np.cross(fv[:, 1], fv[:, 2])).sum() / 6.0)

    @cached_property
    def centroid(self) -> np.ndarray:
        """Centre of volume (of a uniform-density body), km."""
        fv = self.face_vertices
        v6 = np.einsum("ij,ij->i", fv[:, 0], np.cross(fv[:, 1], fv[:, 2]))
        return (v6[:, None] * fv.sum(axis=1)).sum(axis=0) / (4.0 * v6.sum())

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted outward unit vertex normals."""
        acc = np.zeros_like(self.vertices)
        for k in range(3):
            np.add.at(acc, self.faces[:, k], self.face_cross)
        return acc / np.linalg.norm(acc, axis=1)[:, None]

    @property
    def extent(self) -> np.ndarray:
        """(3,) bounding-box dimensions, km."""
        return self.vertices.max(axis=0) - self.vertices.min(axis=0)

    def mu(self, density_kg_m3: float) -> float:
        """Gravitational parameter G*rho*V of the uniform polyhedron, km^3/s^2 (density in kg/m^3)."""
        return G_KM3_KG_S2 * density_kg_m3 * 1e9 * self.volume

    def validate(self) -> None:
        """Raise ShapeError unless the mesh is a closed, outward, non-degenerate 2-manifold."""
        v, f = self.vertices, self.faces
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise ShapeError(f"{self.source}: vertices must be n x 3 and faces m x 3")
        if not np.all(np.isfinite(v)):
            raise ShapeError(f"{self.source}: non-finite vertex coordinates")
        if f.min() < 0 or f.max() >= len(v):
            raise ShapeError(f"{self.source}: face index out of range 0..{len(v) - 1}")
        if np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])):
            raise ShapeError(f"{self.source}: a face repeats a vertex")
        scale = float(np.max(self.extent))
        small = self.face_areas < 1e-12 * scale**2
        if np.any(small):
            raise ShapeError(f"{self.source}: degenerate (zero-area) face {int(np.argmax(small))}")
        # every directed edge exactly once, and its reverse exactly once: closed, consistently oriented
        d = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        key = d[:, 0].astype(np.int64) * len(v) + d[:, 1]
        uniq, counts = np.unique(key, return_counts=True)
        if np.any(counts != 1):
            raise ShapeError(
                f"{self.source}: a directed edge is used twice (non-manifold or inconsistent orientation)"
            )
        rkey = d[:, 1].astype(np.int64) * len(v) + d[:, 0]
        if not np.all(np.isin(rkey, uniq)):
            raise ShapeError(f"{self.source}: the mesh is not closed (an edge borders only one face)")
        used = np.zeros(len(v), bool)
        used[f.ravel()] = True
        if not used.all():
            raise ShapeError(f"{self.source}: vertex {int(np.argmin(used))} is not used by any face")
        euler = len(v) - len(self.edges) + len(f)
        if euler != 2:
            raise ShapeError(
                f"{self.source}: Euler characteristic {euler}, expected 2 (genus-0 closed surface)"
            )
        if self.volume <= 0:
            raise ShapeError(f"{self.source}: negative volume: faces are inward-oriented")


_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?"
_V_RE = re.compile(rf"^\s*v\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})\s*$")
_F_RE = re.compile(r"^\s*f\s+(\d+)\s+(\d+)\s+(\d+)\s*$")
_OBJ_V_RE = re.compile(rf"^v\s+({_FLOAT})\s+({_FLOAT})\s+({_FLOAT})(\s+{_FLOAT})*$")
_OBJ_F_RE = re.compile(r"^\s*f\s+(\S+)\s+(\S+)\s+(\S+)\s*$")


def _label_rows(lbl: Path) -> tuple[int, int] | None:
    text = lbl.read_text(errors="replace")
    rows = re.findall(r"^\s*OBJECT\s*=\s*(VERTEX_TABLE|FACET_TABLE)\s*$.*?^\s*ROWS\s*=\s*(\d+)", text,
                      flags=re.S | re.M)
    d = {k: int(n) for k, n in rows}
    if "VERTEX_TABLE" in d and "FACET_TABLE" in d:
        return d["VERTEX_TABLE"], d["FACET_TABLE"]
    return None


def load_shape(path: str | Path) -> Shape:
    """Read a PDS plate-model ``.tab`` (``v x y z`` / ``f i j k``; 0-based as the PDS files, or 1-based:
    told apart by the facet range) or a Wavefront ``.obj`` (1-based).

    Coordinates are taken as km.  A ``.lbl`` beside a ``.tab`` is used to check the vertex and
    facet row counts.  The mesh is validated (closed, consistently outward, Euler 2, no degenerate
    face); any problem raises :class:`ShapeError` naming the file and, for parse errors, the line.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"shape file not found: {path}")
    raw = path.read_bytes()
    digest = hashlib.sha256(raw).hexdigest()
    is_obj = path.suffix.lower() == ".obj"
    text = raw.decode("ascii", errors="replace")
    if not is_obj:
        v_arr, f_arr = _read_pds(path, text)
        verts, faces = list(v_arr), list(f_arr)
    else:
        verts, faces = [], []
    for lineno, line in enumerate(text.splitlines() if is_obj else [], start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        tag = s.split(None, 1)[0]
        if tag == "v":
            m = _V_RE.match(s) or _OBJ_V_RE.match(s)
            if not m:
                raise ShapeError(f"{path}:{lineno}: malformed vertex line: {line!r}")
            verts.append(tuple(float(m.group(i).replace("D", "E").replace("d", "e")) for i in (1, 2, 3)))
        elif tag == "f":
            m = _OBJ_F_RE.match(s)
            if not m:
                raise ShapeError(f"{path}:{lineno}: only triangular faces are supported: {line!r}")
            try:
                idx = [int(m.group(i).split("/")[0]) for i in (1, 2, 3)]
            except ValueError as exc:
                raise ShapeError(f"{path}:{lineno}: malformed face line: {line!r}") from exc
            faces.append(tuple(i - 1 if i > 0 else len(verts) + i for i in idx))
    if not verts or not faces:
        raise ShapeError(f"{path}: no vertices or no facets found")
    if not is_obj:
        lbl = path.with_suffix(".lbl")
        if not lbl.exists():
            lbl = path.with_suffix(".LBL")
        if lbl.exists():
            rows = _label_rows(lbl)
            if rows is not None and rows != (len(verts), len(faces)):
                raise ShapeError(
                    f"{path}: label {lbl.name} declares {rows[0]} vertices and {rows[1]} facets, "
                    f"the file holds {len(verts)} and {len(faces)} (truncated or corrupt?)"
                )
    shape = Shape(np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64), digest, str(path))
    shape.validate()
    return shape


#: file endings :func:`read_mesh` reads: PDS plate models, ICQ, and the formats trimesh loads
MESH_SUFFIXES = (".tab", ".icq", ".obj", ".ply", ".stl", ".off")

def mesh_settings() -> MeshSettings:
    """The mesh checks' settings with the packaged schema's defaults (config ``mesh``: the metre-mesh
    radius km, the site tolerance in mean edge lengths)."""
    return MeshSettings.from_config(schema_defaults("mesh"))


def _read_pds(path: Path, text: str) -> tuple[np.ndarray, np.ndarray]:
    """``v x y z`` / ``f i j k`` records; facets 0- or 1-based, told apart by their range."""
    verts: list[tuple[float, ...]] = []
    faces: list[tuple[int, int, int]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        m = _V_RE.match(s)
        if m:
            if faces:
                raise ShapeError(f"{path}:{lineno}: vertex after the facet table started")
            verts.append(tuple(float(m.group(i).replace("D", "E").replace("d", "e")) for i in (1, 2, 3)))
            continue
        m = _F_RE.match(s)
        if m:
            faces.append((int(m.group(1)), int(m.group(2)), int(m.group(3))))
            continue
        raise ShapeError(f"{path}:{lineno}: not a 'v x y z' or 'f i j k' record: {line!r}")
    if not verts or not faces:
        raise ShapeError(f"{path}: no vertices or no facets found")
    f = np.asarray(faces, np.int64)
    n = len(verts)
    lo, hi = int(f.min()), int(f.max())
    if lo == 0 and hi <= n - 1:
        pass
    elif lo >= 1 and hi == n:
        f = f - 1
    else:
        raise ShapeError(f"{path}: facet indices span {lo}..{hi}, neither 0..{n - 1} (0-based) nor "
                         f"1..{n} (1-based) for {n} vertices")
    return np.asarray(verts, np.float64), f


def _read_icq(path: Path, text: str) -> tuple[np.ndarray, np.ndarray]:
    """Implicitly connected quadrilateral (ICQ) model: first line q, then 6 (q+1)^2 vertex lines
    (faces 1..6 of the cube, each a (q+1) x (q+1) grid, index i fastest); each quad split in two."""
    lines = [ln.split() for ln in text.splitlines() if ln.strip()]
    try:
        q = int(lines[0][0])
        xyz = np.array([[float(x) for x in ln[:3]] for ln in lines[1:]], np.float64)
    except (ValueError, IndexError) as exc:
        raise ShapeError(f"{path}: not an ICQ model (first line q, then 'x y z' lines): {exc}") from exc
    want = 6 * (q + 1) ** 2
    if q < 1 or xyz.shape != (want, 3):
        raise ShapeError(f"{path}: ICQ with q = {q} needs {want} vertex lines, the file holds {len(xyz)}")
    grid = xyz.reshape(6, q + 1, q + 1, 3)  # face, j, i
    # the shared edges of the six grids hold the same points: merge equal coordinates
    _, inverse = np.unique(np.round(grid.reshape(-1, 3), 9), axis=0, return_inverse=True)
    idx = inverse.reshape(6, q + 1, q + 1)
    verts = grid.reshape(-1, 3)[np.unique(inverse, return_index=True)[1]]
    blocks = []
    for g in idx:  # each cube face's grid: two triangles per quad, wound outward (its volume share > 0)
        a, b, c, d = g[:-1, :-1].ravel(), g[:-1, 1:].ravel(), g[1:, 1:].ravel(), g[1:, :-1].ravel()
        tri = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
        six_vol = np.einsum("ij,ij->i", verts[tri[:, 0]], np.cross(verts[tri[:, 1]], verts[tri[:, 2]]))
        blocks.append(tri if six_vol.sum() > 0 else tri[:, ::-1])
    faces = np.concatenate(blocks)
    return verts, faces.astype(np.int64)


def _read_trimesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A mesh file trimesh loads (OBJ, PLY, STL, OFF, ...): coincident vertices merged, order kept."""
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on unreadable files
        raise ShapeError(f"{path}: trimesh could not read it: {exc}") from exc
    v, f = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    if len(v) == 0 or len(f) == 0:
        raise ShapeError(f"{path}: no vertices or no faces found")
    if f.shape[1] != 3:
        raise ShapeError(f"{path}: only triangular faces are supported")
    # STL stores every triangle's corners apart: merge identical coordinates, first occurrence first
    _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    if len(first) < len(v):
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        v, f = v[np.sort(first)], rank[inverse.reshape(-1)][f]
    return v, f


def check_units(shape: Shape, scale: float, mesh: MeshSettings | None = None) -> None:
    """ShapeError when a mesh read without ``scale`` (1.0) is metre-sized: a mean radius above
    ``mesh.metre_radius_km`` km (default: the schema's, 1000 km)."""
    r = (3.0 * abs(shape.volume) / (4.0 * np.pi)) ** (1.0 / 3.0)
    if scale == 1.0 and r > (mesh or mesh_settings()).metre_radius_km:
        raise ShapeError(f"{shape.source}: mean radius {r:.4g} km: coordinates look like metres; "
                         f"pass scale=1e-3 (the library works in km)")


def read_mesh(path: str | Path, scale: float = 1.0, mesh: MeshSettings | None = None) -> Shape:
    """Read a closed triangle mesh in km from any supported file: ``.tab`` (PDS plate model, ``v``/``f``
    records, facets 0- or 1-based: detected from their range and checked), ``.icq`` (ICQ), or what trimesh
    loads (``.obj``, ``.ply``, ``.stl``, ``.off``).  Coordinates are multiplied by ``scale`` (1.0: the
    file is in km; 1e-3 for a file in metres).  The mesh is validated as :meth:`Shape.validate` (closed,
    consistently outward, Euler 2, no degenerate face) and refused when it looks metre-sized without
    ``scale`` (a mean radius above ``mesh.metre_radius_km`` km; default: the schema's ``mesh`` section);
    every problem is one :class:`ShapeError` naming the file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"shape file not found: {path}")
    if not (np.isfinite(scale) and scale > 0):
        raise ShapeError(f"{path}: scale must be a positive number, got {scale!r}")
    suffix = path.suffix.lower()
    raw = path.read_bytes()
    if suffix == ".tab":
        return _scaled(load_shape(path), scale, mesh)
    if suffix == ".icq":
        return _finish(path, raw, *_read_icq(path, raw.decode("ascii", errors="replace")), scale, mesh)
    if suffix in MESH_SUFFIXES:
        return _finish(path, raw, *_read_trimesh(path), scale, mesh)
    raise ShapeError(f"{path}: unknown mesh format {suffix or '(no suffix)'}; "
                     f"supported: {', '.join(MESH_SUFFIXES)}")


def _scaled(shape: Shape, scale: float, mesh: MeshSettings | None) -> Shape:
    check_units(shape, scale, mesh)
    if scale == 1.0:
        return shape
    out = Shape(shape.vertices * scale, shape.faces, shape.sha256, shape.source)
    out.validate()
    return out


def _finish(path: Path, raw: bytes, v: np.ndarray, f: np.ndarray, scale: float,
            mesh: MeshSettings | None) -> Shape:
    shape = Shape(np.ascontiguousarray(v * scale), np.ascontiguousarray(f, dtype=np.int64),
                  hashlib.sha256(raw).hexdigest(), str(path))
    shape.validate()
    check_units(shape, scale, mesh)
    return shape


@dataclass(frozen=True)
class Site:
    """A surface site snapped to a mesh vertex.

    requested: (3,) coordinates asked for, km.   position: (3,) the vertex, km.
    snap_km:   distance between the two, km.     normal: (3,) area-weighted outward unit vertex normal.
    basis:     (2, 3) orthonormal tangent-plane basis b1, b2 (b1 x b2 = normal).
    """

    name: str
    vertex: int
    requested: np.ndarray
    position: np.ndarray
    snap_km: float
    normal: np.ndarray
    basis: np.ndarray = field(repr=False)


def tangent_basis(normal: np.ndarray) -> np.ndarray:
    """(2, 3) orthonormal basis of the plane orthogonal to the unit vector ``normal``, right-handed."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = a - n * (a @ n)
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(n, b1)
    return np.stack([b1, b2])


def snap_site(shape: Shape, name: str, xyz_km) -> Site:
    """Snap the point ``xyz_km`` (km) to the nearest mesh vertex and return the :class:`Site`."""
    p = np.asarray(xyz_km, dtype=float).reshape(3)
    d = np.linalg.norm(shape.vertices - p, axis=1)
    i = int(np.argmin(d))
    n = shape.vertex_normals[i]
    return Site(name, i, p, shape.vertices[i].copy(), float(d[i]), n.copy(), tangent_basis(n))


def ballistic_dv(chord_km: float, mu_km3_s2: float, mean_radius_km: float) -> float:
    """Flat-body two-impulse ballistic Delta-V 2*sqrt(g_s d), g_s = mu / rbar^2; km/s."""
    return 2.0 * float(np.sqrt(mu_km3_s2 / mean_radius_km**2 * chord_km))


@dataclass(frozen=True)
class Mission:
    """An ordered transfer between two sites. chord_km: straight-line distance, km;
    dv_bal_kms: flat-body ballistic Delta-V, km/s."""

    id: str
    origin: Site
    target: Site
    chord_km: float
    dv_bal_kms: float

    @property
    def pair(self) -> str:
        return f"{self.origin.name}->{self.target.name}"


def mission_catalog(
    shape: Shape,
    sites_km: dict[str, list[float]],
    missions: dict[str, list[str]],
    mu_km3_s2: float,
    mean_radius_km: float,
) -> dict[str, Mission]:
    """Build the mission catalog, in the order given.

    sites_km: name -> [x, y, z] km (snapped to vertices); missions: id -> [origin, target].
    """
    sites = {k: snap_site(shape, k, v) for k, v in sites_km.items()}
    out: dict[str, Mission] = {}
    for mid, (a, b) in missions.items():
        if a not in sites or b not in sites:
            raise KeyError(f"mission {mid}: unknown site {a if a not in sites else b!r}")
        d = float(np.linalg.norm(sites[b].position - sites[a].position))
        out[mid] = Mission(mid, sites[a], sites[b], d, ballistic_dv(d, mu_km3_s2, mean_radius_km))
    return out
