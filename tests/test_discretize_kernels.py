"""The compiled FOH exponential and the path clearance against their references: scipy.linalg.expm and
the numpy series of :func:`hoplib.scp.discretize.expm_batch` on random generators of the augmented
structure, and :func:`hoplib.models.geometry.signed_clearance` point by point."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from hoplib.models.geometry import signed_clearance, surface_index
from hoplib.scp.discretize import expm_batch, foh_interior


def _generator(J, off, w, forcing) -> np.ndarray:
    """(N,20,20) augmented FOH generator, state (x, w = du s, u0, du, 1, s, s^2/2, s^3/6, s^4/24)."""
    N = len(J)
    M = np.zeros((N, 20, 20))
    M[:, 0:3, 3:6] = np.eye(3)
    M[:, 3:6, 0:3] = J + np.diag([w * w, w * w, 0.0])
    M[:, 3, 4] += 2 * w
    M[:, 4, 3] -= 2 * w
    M[:, 3:6, 6:9] = M[:, 3:6, 9:12] = M[:, 6:9, 12:15] = np.eye(3)
    M[:, 3:6, 15] = off
    for j, a in enumerate(forcing):
        M[:, 3:6, 16 + j] = math.factorial(j + 1) * a
    for j in range(4):
        M[:, 16 + j, 15 + j] = 1.0
    return M


def _blocks(E: np.ndarray, h: float) -> tuple:
    """(Phi, Gm, Gp, c) of augmented exponentials (..., 20, 20) over a hold of span h."""
    Edu = E[..., 0:6, 12:15] / h
    return E[..., 0:6, 0:6], E[..., 0:6, 9:12] - Edu, Edu, E[..., 0:6, 15]


def _case(rng, N: int, scale: float, quartic: bool) -> tuple:
    J = rng.normal(size=(N, 3, 3)) * 0.3
    J = 0.5 * (J + J.transpose(0, 2, 1))
    f = [rng.normal(size=(N, 3)) * scale * c for c in (1.0, 1.0, 1.0, 10.0, 100.0)[: 5 if quartic else 3]]
    return J, f[0], f[1:]


def _foh(J, off, w, h, m, coeffs, et) -> tuple:
    hi = (coeffs[2], coeffs[3]) if len(coeffs) > 2 else None
    return foh_interior(J, off, w, h, m, (coeffs[0], coeffs[1], hi), et)


@pytest.mark.parametrize("h", [0.05, 0.3, 2.0])
@pytest.mark.parametrize("quartic", [False, True])
def test_foh_interior_against_scipy_expm(h, quartic):
    """foh_interior's node and interior responses against blocks of scipy.linalg.expm (Pade) of the
    generator over tau h, to rounding, including steps that need squarings and forcing columns far
    larger than the dynamics block."""
    rng = np.random.default_rng(7)
    J, off, coeffs = _case(rng, 12, 5.0, quartic)
    et = rng.uniform(0.05, 0.95, size=len(J))
    node, inner = _foh(J, off, 0.4, h, 2, coeffs, et)
    M = _generator(J, off, 0.4, coeffs)
    for k in range(len(J)):
        taus = (1.0 / 3.0, 2.0 / 3.0, et[k])
        refs = [_blocks(scipy.linalg.expm(M[k] * (t * h)), h) for t in taus]
        ref_node = _blocks(scipy.linalg.expm(M[k] * h), h)
        for a, b in zip(node, ref_node, strict=True):
            assert np.abs(a[k] - b).max() <= 1e-11 * max(np.abs(b).max(), 1e-300)
        for j, ref in enumerate(refs):
            for a, b in zip(inner, ref, strict=True):
                assert np.abs(a[k, j] - b).max() <= 1e-11 * max(np.abs(b).max(), 1e-300)


@pytest.mark.parametrize("m", [0, 1, 3])
def test_foh_interior_equals_the_numpy_series(m):
    """foh_interior (compiled kernel) against the same responses from expm_batch and numpy matmul
    powers: equal to rounding; two extra interior points per interval included."""
    rng = np.random.default_rng(11)
    N, h = 20, 0.3
    J = rng.normal(size=(N, 3, 3)) * 0.5
    J = 0.5 * (J + J.transpose(0, 2, 1))
    off, a1, a2, a3, a4 = (rng.normal(size=(N, 3)) * c for c in (0.1, 0.3, 1.0, 3.0, 10.0))
    et = rng.uniform(0.05, 0.95, size=(N, 2))
    (Phi, Gm, Gp, c), inner = foh_interior(J, off, 0.2, h, m, (a1, a2, (a3, a4)), et)
    M = _generator(J, off, 0.2, (a1, a2, a3, a4))
    E1 = expm_batch(M * (h / (m + 1)))
    powers = [E1]
    for _ in range(m):
        powers.append(powers[-1] @ E1)
    ext = [expm_batch(M * (et[:, e] * h)[:, None, None]) for e in range(2)]
    ref_node = _blocks(powers[m], h)
    ref_inner = _blocks(np.stack(powers[:m] + ext, axis=1), h)
    for a, b in zip((Phi, Gm, Gp, c) + tuple(inner), ref_node + ref_inner, strict=True):
        assert a.shape == b.shape
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-300)
    # the node transition nearer scipy.linalg.expm than the numpy series (its squarings round)
    for k in range(N):
        ref = scipy.linalg.expm(M[k] * h)[:6, :6]
        assert np.abs(Phi[k] - ref).max() <= max(np.abs(ref_node[0][k] - ref).max(), 1e-15)


def test_path_clearance_is_signed_clearance(core_shape):
    """The path query (seeded with the previous point's facet) returns signed_clearance bit for bit
    on a dense path that dips inside the body and climbs away from it."""
    idx = surface_index(core_shape)
    rng = np.random.default_rng(5)
    ext = np.abs(core_shape.vertices).max()
    t = np.linspace(0.0, 1.0, 900)[:, None]
    a, b = rng.normal(size=3), rng.normal(size=3)
    a *= 0.9 * ext / np.linalg.norm(a)
    b *= 1.6 * ext / np.linalg.norm(b)
    P = (1 - t) * a + t * b + np.sin(7 * t) * 0.2 * ext
    phi = idx.path_clearance(P)
    assert (phi < 0).any() and (phi > 0).any()
    assert np.array_equal(phi, signed_clearance(core_shape, P))
    for a, b in zip(idx.path_facet_index(P), idx.nearest_facet_index(P), strict=True):
        assert np.array_equal(a, b)
