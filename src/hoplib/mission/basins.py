"""Corridors (basins) of hops, found from the paths themselves: the mid-arc point of a path (half its
length, independent of the timing) and single-linkage clustering of those points.  Units: km."""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_BASIN_KM", "mid_arc", "cluster_basins"]

#: corridor threshold, km: mid-arc points closer than this are the same basin
DEFAULT_BASIN_KM = 1.5


def mid_arc(r: np.ndarray) -> np.ndarray:
    """(3,) km point at half the polyline length of r (N+1,3) km (independent of the timing)."""
    r = np.asarray(r, float)
    if r.ndim != 2 or r.shape[1] != 3 or len(r) < 2:
        raise ValueError(f"r must be (N+1, 3) km with N >= 1, got {r.shape}")
    seg = np.linalg.norm(np.diff(r, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0:
        return r[0].copy()
    half = 0.5 * s[-1]
    k = int(np.clip(np.searchsorted(s, half) - 1, 0, len(seg) - 1))
    f = (half - s[k]) / seg[k] if seg[k] > 0 else 0.0
    return r[k] + f * (r[k + 1] - r[k])


def cluster_basins(points: np.ndarray, threshold_km: float = DEFAULT_BASIN_KM) -> np.ndarray:
    """(n,) basin labels 0, 1, ... (in order of first appearance) of the points (n,3) km by
    single-linkage clustering at threshold_km (connected components of the 'closer than' graph)."""
    P = np.asarray(points, float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"points must be (n, 3) km, got {P.shape}")
    if not (threshold_km > 0):
        raise ValueError(f"threshold_km must be > 0, got {threshold_km}")
    n = len(P)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    D = np.linalg.norm(P[:, None, :] - P[None, :, :], axis=2)
    for i in range(n):
        for j in range(i + 1, n):
            if D[i, j] <= threshold_km:
                parent[find(j)] = find(i)
    roots = [find(i) for i in range(n)]
    order: dict[int, int] = {}
    return np.array([order.setdefault(r, len(order)) for r in roots], dtype=np.int64)
