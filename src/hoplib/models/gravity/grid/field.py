"""Precomputed polyhedral gravity on a two- or three-level grid with a local, C1 tricubic Hermite interpolant.

Design
------
* Coarse level: nodes every ``coarse_factor * spacing_km`` over the whole box [-H, H]^3 (H per axis).
* Fine level: nodes every ``spacing_km`` in the coarse cells within ``band_cells`` coarse cells of the
  surface (cells holding surface samples, dilated).
* Every node stores, for each component g_i, the tricubic Hermite data g_i, dg_i/dx_j (= J_ij, exact),
  d^2 g_i/dx_j dx_k (j != k) and d^3 g_i/dx dy dz (central differences of the exact J between nodes).
  Inside a cell g is the tensor-product cubic Hermite interpolant of the 8 corners (local: a value depends
  only on its cell's corners), C1 across cells, and J is its exact derivative (continuous, consistent with g;
  symmetric to interpolation accuracy).
* The levels are blended with a C1 weight w (smoothstep of coarse-node weights; w = 1 deep in the fine band,
  0 outside it): g = w g_fine + (1 - w) g_coarse, J = its derivative.  The result is continuous everywhere.
* Nodes inside the body store the analytic continuation of the *exterior* field across the nearest face
  (w_f -> w_f - 4 pi: g - 4 pi G rho n (n.r_f), J + 4 pi G rho n n), so cells straddling the surface
  interpolate a smooth field: above the surface the grid approximates the exterior field down to 0 m; below
  the surface (within the fine band) it returns that continuation, not the interior field.
* Optional outer level: nodes every ``outer_factor * coarse spacing`` over a larger box, in the outer cells
  not deep inside the coarse box.  Within the last ``blend_km`` of the coarse box the coarse/fine field is
  blended into it with the C1 weight w = prod_a smoothstep(distance to the face a / blend_km)
  (g = w g_inner + (1 - w) g_outer, J its derivative); between the coarse and the outer box the outer level
  alone applies.  The result stays continuous everywhere inside the outer box.
* Points outside the outermost box, or in coarse cells entirely inside the body and outside the fine band,
  fall back to the exact polyhedral gravity (same kernel signature).

Units: km, s; g km/s^2, J 1/s^2.  Parquet files hold the exact nodal g and J (continuation inside);
the difference data are recomputed on load.
"""

from __future__ import annotations

import time

import numpy as np

from hoplib.models.gravity.grid.kernels import grid_many, grid_point, hermite_data
from hoplib.models.gravity.grid.layout import (
    FORMAT,
    Level,
    OuterLevel,
    coarse_box,
    evaluate_nodes,
    fine_band,
    fine_nodes,
    outer_layout,
    outer_level,
)
from hoplib.models.gravity.polyhedron import PolyhedralGravity

__all__ = ["GravityGrid"]


class GravityGrid:
    """Multi-level (fine, coarse, optional outer) tricubic Hermite gravity grid (see module docstring).

    Use :meth:`build` or :func:`hoplib.models.gravity.grid.store.load_grid`; then :meth:`field` (P (n,3) km
    -> g (n,3) km/s^2, J (n,3,3) 1/s^2) or
    the njit kernel ``kernel(*kernel_args, x, y, z, g_out, J_out)``.
    """

    def __init__(
        self,
        gravity: PolyhedralGravity,
        lo,
        hc: float,
        ncell,
        m: int,
        coarse: Level,
        fine: Level,
        meta: dict,
        outer: Level | None = None,
        outer_lo=None,
        outer_ncell=None,
        blend_km: float = 0.0,
    ):
        self.gravity = gravity
        self.lo = np.asarray(lo, dtype=np.float64)
        self.hc = float(hc)
        self.ncell = np.asarray(ncell, dtype=np.int64)
        self.m = int(m)
        self.coarse = coarse
        self.fine = fine
        self.meta = meta
        self.outer = outer
        self.outer_lo = np.zeros(3) if outer is None else np.asarray(outer_lo, dtype=np.float64)
        self.outer_ncell = np.zeros(3, np.int64) if outer is None else np.asarray(outer_ncell, np.int64)
        self.blend_km = float(blend_km)
        self._assemble()

    # --- construction -----------------------------------------------------------------------------
    @classmethod
    def build(
        cls,
        gravity: PolyhedralGravity,
        spacing_km: float,
        half_extent_km,
        coarse_factor: int = 4,
        band_cells: int = 2,
        fine_region_km=None,
        outer: OuterLevel | None = None,
        verbose: bool = False,
    ) -> GravityGrid:
        """Build the grid.

        gravity: exact :class:`PolyhedralGravity` (its shape's sha256 and density are recorded).
        spacing_km: fine node spacing near the surface, km.  coarse_factor: coarse spacing / fine spacing
        (integer >= 2).  half_extent_km: (3,) box half sizes, km (rounded up to whole coarse cells).
        band_cells: the fine level covers coarse cells within this many cells of a surface-crossing cell.
        fine_region_km: optional ((3,), (3,)) lower/upper corners, km: the fine level only in cells inside
        this box (for quick partial grids; elsewhere the coarse level, and its accuracy, applies).
        outer: optional :class:`OuterLevel` (None: no outer level): a box covered by an outer level of
        spacing ``outer.factor`` times the coarse spacing, into which the coarse/fine field is blended (C1
        smoothstep weight) over the last ``outer.blend_km`` km inside the coarse box; the body must lie deeper
        than that inside the coarse box.  Points beyond the outer box fall back to exact gravity.
        """
        t0 = time.perf_counter()
        m, hc, ncell, lo = coarse_box(gravity.shape, spacing_km, half_extent_km, coarse_factor)
        outer_cfg = None if outer is None else outer_layout(gravity.shape, outer, hc, lo)
        # coarse nodes: the whole box
        cd = tuple(int(n + 1) for n in ncell)
        cijk = np.stack(np.meshgrid(*[np.arange(n, dtype=np.int32) for n in cd], indexing="ij"), -1).reshape(
            -1, 3
        )
        cgj, cins = evaluate_nodes(gravity, lo, hc, cijk)
        t1 = time.perf_counter()
        band = fine_band(gravity.shape, cins.reshape(cd), lo, hc, ncell, int(band_cells), fine_region_km)
        fijk, fd = fine_nodes(band, m, ncell)
        fgj, fins = evaluate_nodes(gravity, lo, spacing_km, fijk)
        t2 = time.perf_counter()
        meta = cls._meta(gravity, lo, hc, ncell, m, spacing_km, band_cells)
        meta["build_s"] = {"coarse_nodes": t1 - t0, "fine_nodes": t2 - t1}
        okw = {} if outer_cfg is None else outer_level(gravity, outer_cfg, lo, meta)
        t3 = time.perf_counter()
        meta["build_s"]["outer_nodes"] = t3 - t2
        grid = cls(
            gravity,
            lo,
            hc,
            ncell,
            m,
            Level(hc, cijk, cgj, cins, cd),
            Level(spacing_km, fijk, fgj, fins, fd),
            meta,
            **okw,
        )
        grid.meta["build_s"]["total"] = time.perf_counter() - t0
        if verbose:
            no = 0 if not okw else len(okw["outer"].ijk)
            print(f"grid: {len(cijk)} coarse + {len(fijk)} fine + {no} outer nodes, {grid.meta['build_s']}")
        return grid

    @staticmethod
    def _meta(gravity, lo, hc, ncell, m, spacing, band_cells) -> dict:
        return {
            "format": FORMAT,
            "mesh_sha256": gravity.shape.sha256,
            "density_kg_m3": gravity.density_kg_m3,
            "G_km3_kg_s2": gravity.grho / (gravity.density_kg_m3 * 1e9),
            "bounds_lo_km": [float(v) for v in lo],
            "bounds_hi_km": [float(v) for v in (lo + hc * np.asarray(ncell))],
            "coarse_spacing_km": float(hc),
            "fine_spacing_km": float(spacing),
            "coarse_factor": int(m),
            "ncell": [int(v) for v in ncell],
            "band_cells": int(band_cells),
            "units": {"position": "km", "g": "km/s^2", "J": "1/s^2"},
            "columns": "level (0 coarse, 1 fine, 2 outer), i, j, k node indices; inside; g_x..g_z; "
            "J_xx..J_zz row-major",
        }

    def _assemble(self) -> None:
        c, f = self.coarse, self.fine
        self._cindex = c.index()
        self._findex = f.index()
        self._cdata = hermite_data(c.ijk, self._cindex, c.gj, c.h)
        self._fdata = hermite_data(f.ijk, self._findex, f.gj, f.h)
        if self.outer is None:
            self._oindex = np.full((1, 1, 1), -1, np.int32)
            self._odata = np.zeros((0, 24))
            ho = 1.0
        else:
            self._oindex = self.outer.index()
            self._odata = hermite_data(self.outer.ijk, self._oindex, self.outer.gj, self.outer.h)
            ho = self.outer.h
        n = tuple(int(v) for v in self.ncell)
        m = self.m
        # fine cells present: the coarse cells whose centre-most fine node exists (m >= 2)
        mid = m // 2
        fine_cell = np.zeros(n, bool)
        cc = np.argwhere(np.ones(n, bool))
        probe = self._findex[cc[:, 0] * m + mid, cc[:, 1] * m + mid, cc[:, 2] * m + mid]
        fine_cell[cc[:, 0], cc[:, 1], cc[:, 2]] = probe >= 0
        # node weight 1 where all 8 adjacent cells are fine cells
        pad = np.zeros(tuple(v + 2 for v in n), bool)
        pad[1:-1, 1:-1, 1:-1] = fine_cell
        wn = np.ones(tuple(v + 1 for v in n), bool)
        for a in (0, 1):
            for b in (0, 1):
                for cz in (0, 1):
                    wn &= pad[a : a + n[0] + 1, b : b + n[1] + 1, cz : cz + n[2] + 1]
        ins = c.inside.reshape(c.dims)
        all_in = np.ones(n, bool)
        for a in (0, 1):
            for b in (0, 1):
                for cz in (0, 1):
                    all_in &= ins[a : a + n[0], b : b + n[1], cz : cz + n[2]]
        flag = np.zeros(n, np.int8)
        flag[fine_cell] = 1
        flag[~fine_cell & all_in] = 2
        self._wnode = wn.astype(np.float64)
        self._cellflag = flag
        gv = self.gravity
        self.kernel = grid_point
        self.kernel_args = (
            self.lo,
            self.hc,
            self.ncell,
            self._cdata,
            self._cindex,
            self._wnode,
            self._cellflag,
            self.m,
            self._fdata,
            self._findex,
            self.outer_lo,
            float(ho),
            self.outer_ncell,
            self._odata,
            self._oindex,
            self.blend_km,
            *gv.kernel_args,
        )

    # --- evaluation -------------------------------------------------------------------------------
    def field_info(self, P) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(g (n,3) km/s^2, J (n,3,3) 1/s^2, fallback (n,) bool: exact gravity used) at P (n,3) km."""
        P = PolyhedralGravity._points(P)
        n = len(P)
        g = np.empty((n, 3))
        J = np.empty((n, 3, 3))
        fb = np.empty(n, np.int64)
        grid_many(*self.kernel_args, P, g, J, fb)
        return g, J, fb.astype(bool)

    def field(self, P) -> tuple[np.ndarray, np.ndarray]:
        """(g (n,3) km/s^2, J = dg/dr (n,3,3) 1/s^2) at P (n,3) km."""
        g, J, _ = self.field_info(P)
        return g, J

    def acceleration(self, P) -> np.ndarray:
        """g (n,3) km/s^2 at P (n,3) km."""
        return self.field(P)[0]

    def gradient(self, P) -> np.ndarray:
        """dg/dr (n,3,3) 1/s^2 at P (n,3) km."""
        return self.field(P)[1]

    @property
    def nbytes(self) -> int:
        """Memory held by the interpolation arrays, bytes."""
        arrs = (self._cdata, self._cindex, self._fdata, self._findex, self._wnode, self._cellflag,
                self._odata, self._oindex)
        return int(sum(a.nbytes for a in arrs))

    @property
    def n_nodes(self) -> tuple[int, int]:
        """(coarse, fine) node counts; the outer level's is :attr:`n_outer_nodes`."""
        return len(self.coarse.ijk), len(self.fine.ijk)

    @property
    def n_outer_nodes(self) -> int:
        return 0 if self.outer is None else len(self.outer.ijk)
