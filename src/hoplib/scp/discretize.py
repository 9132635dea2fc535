"""Exact first-order-hold discretization of the linearized rotating-frame dynamics (scaled units).

Per interval k the SCP models x' = A_k x + B (u(s) + f_k(s)), x = (r, v), with u linear between the
node values u_k and u_{k+1} (first-order hold) and f_k(s) = off_k + a1_k s + a2_k s^2 the known
gravity forcing (s: time since the interval start).  The response is affine in (x_k, u_k, u_{k+1}):

    x(tau h) = Phi(tau) x_k + Gm(tau) u_k + Gp(tau) u_{k+1} + c(tau),   0 < tau <= 1,

computed exactly from one matrix exponential of an 18-state augmented system.  tau = 1 gives the
node-to-node transition of the dynamics rows; interior tau give the in-interval states the
continuous-time clearance constraints act on.
"""

from __future__ import annotations

import math

import numpy as np

from hoplib.scp.foh_kernels import expm_rows, row_norm_max

__all__ = ["expm_batch", "foh_discretize", "foh_interior", "hermite_midpoints", "hermite_points"]


def expm_batch(M: np.ndarray, terms: int = 16) -> np.ndarray:
    """Matrix exponential of a stack (..., n, n): scaling and squaring with a Taylor series
    (the SCP matrices have norm < 1 after scaling, so a few squarings at most)."""
    nrm = float(np.abs(M).sum(axis=-1).max()) if M.size else 0.0
    sq = max(0, math.ceil(math.log2(nrm / 0.5))) if nrm > 0.5 else 0
    X = M / 2.0**sq
    n = M.shape[-1]
    E = np.broadcast_to(np.eye(n), M.shape).copy()
    T = E.copy()
    T2 = np.empty_like(E)
    for k in range(1, terms + 1):
        np.matmul(T, X, out=T2)  # T <- T X / k, E <- E + T, in place (the same arithmetic)
        np.divide(T2, k, out=T)
        E += T
    for _ in range(sq):
        np.matmul(E, E, out=T2)
        E, T2 = T2, E
    return E


def _augmented(J_hat: np.ndarray, off_hat: np.ndarray, omega_hat: float,
               a1_hat: np.ndarray | None, a2_hat: np.ndarray | None,
               higher: tuple | None = None) -> np.ndarray:
    """(N,n,n) generator of the augmented state (x, w = du s, u0, du, 1, s, s^2/2[, s^3/6, s^4/24]);
    n = 18, or 20 with the cubic and quartic forcing coefficients ``higher`` = (a3, a4)."""
    N = len(J_hat)
    w = omega_hat
    n = 18 if higher is None else 20
    M = np.zeros((N, n, n))
    M[:, 0:3, 3:6] = np.eye(3)
    M[:, 3:6, 0:3] = J_hat
    M[:, 3, 0] += w * w
    M[:, 4, 1] += w * w
    M[:, 3, 4] += 2 * w
    M[:, 4, 3] -= 2 * w
    M[:, 3:6, 6:9] = np.eye(3)  # B w   (w = du * s)
    M[:, 3:6, 9:12] = np.eye(3)  # B u0
    M[:, 6:9, 12:15] = np.eye(3)  # w' = du
    M[:, 3:6, 15] = off_hat  # constant forcing (state 15 = 1)
    M[:, 16, 15] = 1.0  # state 16 = s
    M[:, 17, 16] = 1.0  # state 17 = s^2 / 2
    if a1_hat is not None:
        M[:, 3:6, 16] = a1_hat
    if a2_hat is not None:
        M[:, 3:6, 17] = 2.0 * np.asarray(a2_hat)
    if higher is not None:
        M[:, 18, 17] = 1.0  # state 18 = s^3 / 6
        M[:, 19, 18] = 1.0  # state 19 = s^4 / 24
        M[:, 3:6, 18] = 6.0 * np.asarray(higher[0])
        M[:, 3:6, 19] = 24.0 * np.asarray(higher[1])
    return M


def _blocks(E: np.ndarray, h: float):
    """(Phi, Gm, Gp, c) of an augmented exponential; h is the whole interval (the hold's span)."""
    Edu = E[..., 0:6, 12:15] / h
    return E[..., 0:6, 0:6], E[..., 0:6, 9:12] - Edu, Edu, E[..., 0:6, 15]


def foh_discretize(J_hat: np.ndarray, off_hat: np.ndarray, omega_hat: float, h: float,
                   a1_hat: np.ndarray | None = None, a2_hat: np.ndarray | None = None):
    """Node-to-node FOH transition, scaled units.

    J_hat (N,3,3) gravity Jacobians, off_hat (N,3) forcing, omega_hat = omega T0, h = dt / T0;
    a1_hat, a2_hat (N,3) linear / quadratic forcing coefficients (None: 0).  Returns Phi (N,6,6),
    Gm (N,6,3), Gp (N,6,3), c (N,6) with x_{k+1} = Phi x_k + Gm u_k + Gp u_{k+1} + c (exact).
    """
    E = expm_batch(_augmented(J_hat, off_hat, omega_hat, a1_hat, a2_hat) * h)
    return _blocks(E, h)


def foh_interior(J_hat: np.ndarray, off_hat: np.ndarray, omega_hat: float, h: float, n_interior: int,
                 forcing: tuple = (None, None, None), extra_taus: np.ndarray | None = None):
    """FOH responses at the node and at ``n_interior`` equally spaced interior times of each interval.

    J_hat, off_hat, omega_hat, h as in :func:`foh_discretize` (scaled units); ``forcing`` =
    (a1_hat, a2_hat, higher): the linear and quadratic (N,3) forcing coefficients of
    :func:`foh_discretize` and ``higher`` = (a3, a4) (N,3) cubic and quartic ones (each None: 0).
    With m = n_interior and tau_j = j / (m + 1):
    returns (Phi, Gm, Gp, c) of the node transition (tau = 1; shapes as foh_discretize) and
    (Pi, Gmi, Gpi, ci) with shapes (N,m,6,6), (N,m,6,3), (N,m,6,3), (N,m,6): the state at tau_j h.
    One exponential per interval over h/(m+1), then its powers (the generator is constant over
    the interval).  ``extra_taus`` (N,) or (N, E) in (0, 1): one (E) more interior point(s) per interval
    at its own fraction(s), appended after the m uniform ones (one more exponential per point).
    """
    m = int(n_interior)
    if m < 0:
        raise ValueError(f"n_interior must be >= 0, got {n_interior}")
    if len(forcing) != 3:
        raise ValueError(f"forcing must be (a1_hat, a2_hat, higher), got {len(forcing)} entries")
    a1_hat, a2_hat, higher = forcing
    M = _augmented(J_hat, off_hat, omega_hat, a1_hat, a2_hat, higher)
    N = len(J_hat)
    inner = _exp_rows(M, np.full(N, h / (m + 1)), m + 1)  # (N, m+1, 6, n): E1^1 .. E1^(m+1)
    if extra_taus is not None:
        et = np.asarray(extra_taus, float)
        et = et[:, None] if et.ndim == 1 else et
        extra = [_exp_rows(M, et[:, e] * h, 1) for e in range(et.shape[1])]
        inner = np.concatenate([inner[:, :m]] + extra + [inner[:, m:]], axis=1)
    return _blocks(inner[:, -1], h), _blocks(inner[:, :-1], h)


def _exp_rows(M: np.ndarray, s: np.ndarray, powers: int, terms: int = 16) -> np.ndarray:
    """(N, powers, 6, n): the dynamics rows of exp(M[k] s[k])^p, p = 1..powers, of the generators M
    (N,n,n) of :func:`_augmented` (scaled units) with factors s (N,) (scaled time), formed by
    :func:`hoplib.scp.foh_kernels.expm_rows`: the Taylor series of :func:`expm_batch` with the scaling
    (one for the stack) set by the 6x6 dynamics block alone.  The generator is block upper triangular
    with that block first and a nilpotent rest (index <= 5), so term t of the coupling columns carries
    at most 5 factors outside the dynamics block: its series converges at the block's rate, whatever
    the size of the forcing columns."""
    nrm = row_norm_max(M, s, 6) if len(M) else 0.0
    sq = max(0, math.ceil(math.log2(nrm / 0.5))) if nrm > 0.5 else 0
    out = np.empty((len(M), powers, 6, M.shape[-1]))
    expm_rows(np.ascontiguousarray(M), np.ascontiguousarray(s, dtype=np.float64), sq, terms, powers, out)
    return out


def hermite_midpoints(r: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """(N,3) km: cubic-Hermite midpoints of the intervals of nodes r (N+1,3) km, v (N+1,3) km/s,
    step dt s: (r_k + r_{k+1})/2 + (v_k - v_{k+1}) dt/8."""
    return 0.5 * (r[:-1] + r[1:]) + (v[:-1] - v[1:]) * (dt / 8.0)


def hermite_points(r: np.ndarray, v: np.ndarray, dt: float, taus: np.ndarray) -> np.ndarray:
    """(N, len(taus), 3) km: cubic-Hermite positions at fractions ``taus`` ((m,) for every interval,
    or (N, m) per interval) of each interval of the nodes r (N+1,3) km with velocities v (N+1,3)
    km/s and step dt s."""
    t = np.asarray(taus, float)
    t = t[None, :, None] if t.ndim == 1 else t[:, :, None]
    h00 = 2 * t**3 - 3 * t**2 + 1
    h10 = t**3 - 2 * t**2 + t
    h01 = -2 * t**3 + 3 * t**2
    h11 = t**3 - t**2
    r0, r1 = r[:-1, None, :], r[1:, None, :]
    v0, v1 = v[:-1, None, :] * dt, v[1:, None, :] * dt
    return h00 * r0 + h10 * v0 + h01 * r1 + h11 * v1
