"""Re-projection clearance audit: node and dense (Hermite) minima on the Eros mesh."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hoplib.studies.reprojection import clearance_profile


@pytest.fixture(scope="module")
def shape(core_shape):
    """The mesh under test: the paper's Eros model, or the committed stand-in without the PDS files."""
    return core_shape


def test_clearance_profile_matches_exact_distance(shape):
    """A constant-velocity pass 0.3 km above a vertex: the node minimum equals
    hoplib.models.geometry.signed_clearance at the cruise nodes; the dense samples contain the nodes, so the
    dense minimum is never above the node minimum; the glide radius excludes the end nodes."""
    from hoplib.models.geometry import signed_clearance

    k = int(np.argmax(shape.vertices[:, 2]))
    top, n = shape.vertices[k], shape.vertex_normals[k]
    side = np.cross(n, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    N, tf = 40, 4000.0
    t = np.linspace(0.0, tf, N + 1)
    a, b = top + 0.3 * n - 3.0 * side, top + 0.3 * n + 3.0 * side
    r = a + (b - a) * (t / tf)[:, None]
    sol = SimpleNamespace(t=t, r=r, v=np.tile((b - a) / tf, (N + 1, 1)), u=np.zeros((N + 1, 3)),
                          m=np.full(N + 1, 250.0))
    prof = clearance_profile(sol, shape, a, b, 0.8, samples=5)
    cr = (np.linalg.norm(r - a, axis=1) > 0.8) & (np.linalg.norm(r - b, axis=1) > 0.8)
    assert not cr[0] and not cr[-1]
    assert prof["node_km"] == signed_clearance(shape, r[cr]).min()
    assert prof["dense_km"] <= prof["node_km"] + 1e-15
    assert 0.0 < prof["dense_km"] < 0.3 + 1e-9
