"""The node layout of the gravity grid: the coarse box, the fine band along the surface, the optional outer
level, and the nodal field on them (the exterior field continued inside the body).  Units: km, s; g km/s^2,
J 1/s^2.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hoplib.models.body import Shape
from hoplib.models.geometry import nearest_facet
from hoplib.models.gravity.grid.kernels import mark_cells
from hoplib.models.gravity.polyhedron import PolyhedralGravity

__all__ = ["FORMAT", "FORMAT_V1", "Level", "OuterLevel", "evaluate_nodes", "coarse_box", "outer_layout",
           "fine_band", "fine_nodes", "outer_level"]

FORMAT = "hoplib.gravity_grid/2"  # /2 adds the optional outer level (node level 2); /1 files still load
FORMAT_V1 = "hoplib.gravity_grid/1"


def _dilate(mask: np.ndarray, r: int) -> np.ndarray:
    out = mask.copy()
    for _ in range(r):
        d = out.copy()
        for ax in range(3):
            d |= np.roll(out, 1, axis=ax) & _shift_valid(out.shape, ax, 1)
            d |= np.roll(out, -1, axis=ax) & _shift_valid(out.shape, ax, -1)
        out = d
    return out


def _shift_valid(shape, ax, s):
    v = np.ones(shape, bool)
    sl = [slice(None)] * 3
    sl[ax] = 0 if s > 0 else -1
    v[tuple(sl)] = False
    return v


@dataclass
class Level:
    h: float
    ijk: np.ndarray  # (n, 3) int32
    gj: np.ndarray  # (n, 12) g, J row-major
    inside: np.ndarray  # (n,) bool
    dims: tuple[int, int, int]  # node counts per axis

    def index(self) -> np.ndarray:
        idx = np.full(self.dims, -1, dtype=np.int32)
        idx[self.ijk[:, 0], self.ijk[:, 1], self.ijk[:, 2]] = np.arange(len(self.ijk), dtype=np.int32)
        return idx


def exterior_continuation(gravity: PolyhedralGravity, P, W, g, J) -> None:
    """In place: replace the field at P (inside the body, or on its surface) by the exterior field continued
    across the nearest face f.  With W the solid-angle sum at P (4 pi inside, 2 pi on a face, where the face's
    own solid angle is taken as 0):  g - W G rho n_f (n_f . (c_f - p)),  J + W G rho n_f n_f^T."""
    if len(P) == 0:
        return
    idx = nearest_facet(gravity.shape, P)[0]
    n = gravity.shape.face_normals[idx]
    c = gravity.shape.face_centroids[idx]
    k = (W * gravity.grho)[:, None]
    g -= k * n * np.einsum("ij,ij->i", n, c - P)[:, None]
    J += k[:, :, None] * n[:, :, None] * n[:, None, :]


def evaluate_nodes(gravity, lo, h, ijk, chunk=200_000):
    n = len(ijk)
    gj = np.empty((n, 12))
    inside = np.empty(n, bool)
    for s in range(0, n, chunk):
        P = lo + h * ijk[s : s + chunk].astype(np.float64)
        _, g, J, W = gravity.evaluate(P)
        ins = W > 2.0 * np.pi
        cont = W > 1e-9  # inside, or on the surface
        gi, Ji = g[cont], J[cont]
        exterior_continuation(gravity, P[cont], W[cont], gi, Ji)
        g[cont], J[cont] = gi, Ji
        gj[s : s + chunk, :3] = g
        gj[s : s + chunk, 3:] = J.reshape(-1, 9)
        inside[s : s + chunk] = ins
    return gj, inside


@dataclass(frozen=True)
class OuterLevel:
    """The optional outer level of a grid: half_extent_km (3,) km half sizes of its box (rounded up to whole
    outer cells; at least the coarse box), factor: outer spacing / coarse spacing (integer >= 1), blend_km:
    width, km, of the blend into it inside the coarse box (None: one outer spacing)."""

    half_extent_km: Any
    factor: int
    blend_km: float | None

    @classmethod
    def from_config(cls, grid_cfg: Mapping[str, Any]) -> OuterLevel | None:
        """From the ``gravity_grid`` config slice (``outer_half_extent_km`` null: no outer level)."""
        if grid_cfg["outer_half_extent_km"] is None:
            return None
        return cls(grid_cfg["outer_half_extent_km"], grid_cfg["outer_factor"], None)


def _vec3(v: Any, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.size == 1:
        a = np.repeat(a, 3)
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 numbers (km), got {v!r}")
    return a


def coarse_box(shape: Shape, spacing_km: float, half_extent_km: Any, coarse_factor: int):
    """(coarse factor m, coarse spacing km, cells (3,), lower corner (3,) km) of the coarse box, checked."""
    H = np.asarray(half_extent_km, dtype=np.float64).reshape(-1)
    if H.size == 1:
        H = np.repeat(H, 3)
    if H.size != 3 or not np.all(np.isfinite(H)) or np.any(H <= 0):
        raise ValueError(f"half_extent_km must be 3 positive numbers (km), got {half_extent_km!r}")
    if not (np.isfinite(spacing_km) and spacing_km > 0):
        raise ValueError(f"spacing_km must be positive (km), got {spacing_km!r}")
    m = int(coarse_factor)
    if m < 2 or m != coarse_factor:
        raise ValueError(f"coarse_factor must be an integer >= 2, got {coarse_factor!r}")
    hc = spacing_km * m
    half_cells = np.ceil(H / hc).astype(np.int64)
    ncell = 2 * half_cells
    lo = -half_cells * hc
    if np.any(shape.vertices.min(0) <= lo) or np.any(shape.vertices.max(0) >= -lo):
        raise ValueError("the grid box must contain the whole body")
    return m, hc, ncell, lo


def outer_layout(shape: Shape, outer: OuterLevel, hc: float, lo: np.ndarray) -> tuple:
    """(outer spacing km, factor, blend km, outer lower corner (3,) km, outer cells (3,)), checked."""
    Ho = _vec3(outer.half_extent_km, "outer_half_extent_km")
    mo = int(outer.factor)
    if mo < 1 or mo != outer.factor:
        raise ValueError(f"outer_factor must be an integer >= 1, got {outer.factor!r}")
    ho = hc * mo
    blend = ho if outer.blend_km is None else float(outer.blend_km)
    if not (np.isfinite(blend) and 0 < blend):
        raise ValueError(f"outer_blend_km must be positive (km), got {outer.blend_km!r}")
    ohalf = np.ceil(Ho / ho - 1e-9).astype(np.int64)
    olo = -ohalf * ho
    if np.any(olo > lo) or np.any(-olo < -lo):
        raise ValueError(
            f"outer_half_extent_km {Ho.tolist()} must be at least the coarse box half extent "
            f"{(-lo).tolist()} km"
        )
    if np.any(shape.vertices.min(0) <= lo + blend) or np.any(shape.vertices.max(0) >= -lo - blend):
        raise ValueError(
            f"the body must lie more than outer_blend_km = {blend} km inside the coarse box "
            f"(half extent {(-lo).tolist()} km): enlarge half_extent_km or reduce the blend"
        )
    return ho, mo, blend, olo, 2 * ohalf


def fine_band(shape: Shape, cins_grid: np.ndarray, lo, hc: float, ncell, band_cells: int, fine_region_km):
    """(ncell) bool: the coarse cells the fine level covers: cells crossed by the surface (dense samples of
    every face), dilated by ``band_cells`` but kept shallow inside the body, within ``fine_region_km``."""
    surf = np.zeros(tuple(ncell), bool)
    edge = np.max(np.linalg.norm(shape.face_vertices - np.roll(shape.face_vertices, 1, axis=1), axis=2))
    nsub = max(2, int(np.ceil(2.0 * edge / hc)))
    uv = np.array([(a, b) for a in range(nsub + 1) for b in range(nsub + 1 - a)], float) / nsub
    bary = np.column_stack([1 - uv.sum(1), uv])
    samples = np.einsum("sk,fkj->fsj", bary, shape.face_vertices).reshape(-1, 3)
    mark_cells(samples, lo, hc, ncell, surf)
    band = _dilate(surf, int(band_cells))
    all_in = np.ones(tuple(ncell), bool)
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                all_in &= cins_grid[a : a + ncell[0], b : b + ncell[1], c : c + ncell[2]]
    band &= ~all_in | _dilate(surf, 1)  # keep the band shallow inside the body
    if fine_region_km is not None:
        rlo, rhi = (np.asarray(v, dtype=np.float64).reshape(3) for v in fine_region_km)
        cidx = np.indices(tuple(ncell)).reshape(3, -1).T
        clo = lo + hc * cidx
        inreg = np.all((clo >= rlo) & (clo + hc <= rhi), axis=1).reshape(tuple(ncell))
        band &= inreg
    return band


def fine_nodes(band: np.ndarray, m: int, ncell) -> tuple[np.ndarray, tuple]:
    """(fine node indices (n,3) int32, unique and sorted; fine node dims) of the cells in ``band``."""
    cells = np.argwhere(band).astype(np.int32)
    off = np.stack(np.meshgrid(*[np.arange(m + 1)] * 3, indexing="ij"), -1).reshape(-1, 3).astype(np.int32)
    fd = tuple(int(n * m + 1) for n in ncell)
    fijk = (cells[:, None, :] * m + off[None, :, :]).reshape(-1, 3)
    key = (fijk[:, 0].astype(np.int64) * fd[1] + fijk[:, 1]) * fd[2] + fijk[:, 2]
    key = np.unique(key)
    fijk = np.stack([key // (fd[1] * fd[2]), (key // fd[2]) % fd[1], key % fd[2]], 1).astype(np.int32)
    return fijk, fd


def outer_level(gravity: PolyhedralGravity, outer_cfg: tuple, lo: np.ndarray, meta: dict) -> dict:
    """The outer level's nodes evaluated (its layout recorded in ``meta``): the GravityGrid keyword
    arguments ``outer``, ``outer_lo``, ``outer_ncell``, ``blend_km``."""
    ho, mo, blend, olo, oncell = outer_cfg
    # outer cells needed: all but those (dilated by one cell, for the difference stencils) deep
    # enough inside the coarse box that the blend weight is 1 on them
    cidx = np.indices(tuple(int(v) for v in oncell)).reshape(3, -1).T
    clo = olo + ho * cidx
    core = np.all((clo - ho >= lo + blend) & (clo + 2 * ho <= -lo - blend), axis=1)
    cells_o = cidx[~core].astype(np.int32)
    od = tuple(int(v + 1) for v in oncell)
    offo = np.stack(np.meshgrid(*[np.arange(2)] * 3, indexing="ij"), -1).reshape(-1, 3)
    offo = offo.astype(np.int32)
    oijk = (cells_o[:, None, :] + offo[None, :, :]).reshape(-1, 3)
    okey = np.unique((oijk[:, 0].astype(np.int64) * od[1] + oijk[:, 1]) * od[2] + oijk[:, 2])
    oijk = np.stack([okey // (od[1] * od[2]), (okey // od[2]) % od[1], okey % od[2]], 1)
    oijk = oijk.astype(np.int32)
    ogj, oins = evaluate_nodes(gravity, olo, ho, oijk)
    meta.update(
        outer_spacing_km=float(ho),
        outer_factor=int(mo),
        outer_bounds_lo_km=[float(v) for v in olo],
        outer_bounds_hi_km=[float(v) for v in (olo + ho * oncell)],
        outer_ncell=[int(v) for v in oncell],
        outer_blend_km=float(blend),
    )
    level = Level(ho, oijk, ogj, oins, od)
    return {"outer": level, "outer_lo": olo, "outer_ncell": oncell, "blend_km": blend}
