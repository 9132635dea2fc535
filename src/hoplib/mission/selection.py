"""The flight-time selection policy (paper Sec. III-C, eq. utopia): one home for the campaign's selection
step, the t_f sweep and the tour's legs (each decides what a flagged choice means to it: the sweep names
no hop, the catalog and the tour keep the flagged one).

Among the sweep points that converged, both objectives (t_f and final mass) are normalized to [0, 1] over
those candidates and the point nearest the utopia point (shortest flight, heaviest final mass) is chosen:

    d_k = sqrt(tbar_k^2 + w_m (1 - mbar_k)^2),   w_m = m_wet / (m_wet - m_dry).

When no point converged, the same distance is taken over all points and the choice is flagged
(``Selection.none_converged``): the workflow must still name one trajectory per (mission, seed), and the
flag (with each point's ``converged`` column) says it is not a converged solution.  Units: h, kg.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Selection", "utopia_distances", "select_utopia"]


@dataclass(frozen=True)
class Selection:
    """index: the chosen point; distances (n,): utopia distances (NaN where not a candidate);
    candidates (n,) bool: the points the distance was taken over; none_converged: no point converged, so
    every point was a candidate."""

    index: int
    distances: np.ndarray
    candidates: np.ndarray
    none_converged: bool


def utopia_distances(tf_h: Any, m_final_kg: Any, m_wet: float, m_dry: float) -> np.ndarray:
    """Weighted utopia distances (paper eq. utopia) of candidates (t_f h, final mass kg).

    Both objectives are normalized to [0,1] over the given candidates; a degenerate axis (all
    equal) normalizes to 0.  m_wet, m_dry in kg.  Returns (n,) distances (dimensionless)."""
    t = np.asarray(tf_h, float).reshape(-1)
    m = np.asarray(m_final_kg, float).reshape(-1)
    if t.shape != m.shape or t.size == 0:
        raise ValueError(f"tf_h and m_final_kg must be equal-length non-empty, got {t.shape}, {m.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(m))):
        raise ValueError("tf_h and m_final_kg must be finite (pass converged candidates only)")
    if not m_wet > m_dry > 0:
        raise ValueError(f"need m_wet > m_dry > 0, got {m_wet}, {m_dry}")
    w_m = m_wet / (m_wet - m_dry)
    span_t = t.max() - t.min()
    span_m = m.max() - m.min()
    tb = (t - t.min()) / span_t if span_t > 0 else np.zeros_like(t)
    mb = (m - m.min()) / span_m if span_m > 0 else np.ones_like(m)
    return np.sqrt(tb**2 + w_m * (1.0 - mb) ** 2)


def select_utopia(tf_h: Any, m_final_kg: Any, converged: Any, m_wet: float, m_dry: float) -> Selection:
    """The selection policy over a sweep: t_f (n,) h, final masses (n,) kg, converged (n,) bool,
    spacecraft masses kg.  The utopia point among the converged points (first on ties); among all points,
    flagged ``none_converged``, when none converged."""
    t = np.asarray(tf_h, float).reshape(-1)
    m = np.asarray(m_final_kg, float).reshape(-1)
    ok = np.asarray(converged, bool).reshape(-1)
    if m.shape != t.shape:
        raise ValueError(f"tf_h and m_final_kg must be equal-length non-empty, got {t.shape}, {m.shape}")
    if ok.shape != t.shape:
        raise ValueError(f"converged must have one flag per point: {ok.shape} flags for {t.shape} points")
    none = not ok.any()
    cand = np.ones(len(t), bool) if none else ok
    d = np.full(len(t), np.nan)
    d[cand] = utopia_distances(t[cand], m[cand], m_wet, m_dry)
    return Selection(int(np.nanargmin(d)), d, cand, none)
