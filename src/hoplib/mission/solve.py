"""One mission's single solves from settings: a warm start (physics-informed BO or the straight line) and
one SCP solve from it.  Shared by :mod:`hoplib.steps` (and the CLI through it) and the ablation study.
Units: km, s, kg; flight times in hours where the argument says ``_h``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from hoplib.config import BodyParams, SCPSettings, Spacecraft, WarmStartSettings
from hoplib.mission.sweep import sweep
from hoplib.scp import Reference, solve_hop
from hoplib.warmstart import WarmStartLeg, bo_warmstart, line_warmstart

__all__ = ["WarmStartInputs", "compute_warmstart", "solve_single", "compute_sweep"]

log = logging.getLogger("hoplib.campaign")


@dataclass(frozen=True)
class WarmStartInputs:
    """The settings a warm start uses: ``warmstart`` (config ``warmstart``), ``spacecraft`` (its thrust kN
    and wet mass kg give the thrust-acceleration bound) and ``body`` (its rotation rate rad/s)."""

    warmstart: WarmStartSettings
    spacecraft: Spacecraft
    body: BodyParams


def compute_warmstart(
    shape: Any,
    gravity: Any,
    mission: Any,
    seed: int,
    init: str,
    tf_h: float,
    inputs: WarmStartInputs,
):
    """BO (``init="bo"``, seeded) or straight-line (``"line"``) warm start of ``mission`` at ``tf_h`` h
    with the settings ``inputs``."""
    if init not in ("bo", "line"):
        raise ValueError(f"init must be 'bo' or 'line', got {init!r}")
    leg = WarmStartLeg(
        mission.origin.position,
        mission.target.position,
        float(tf_h) * 3600.0,
        float(inputs.body.omega_rad_s),
    )
    args = (leg, gravity, shape, inputs.warmstart, inputs.spacecraft)
    ws = bo_warmstart(*args, seed=int(seed)) if init == "bo" else line_warmstart(*args)
    log.info(
        "%s seed %d: %s warm start J_BO %.4g, max penetration %.3f km, clears %s, %.1f s",
        mission.id,
        seed,
        init,
        ws.j_bo,
        ws.max_penetration_km,
        ws.clears,
        ws.wall_s,
    )
    return ws


def solve_single(setup: Any, ws: Any, tf_h: float, scp: SCPSettings, spacecraft: Spacecraft,
                 body: BodyParams, seed: int):
    """One SCP solve of ``setup.mission`` (a :class:`hoplib.mission.setup.HopSetup`) at ``tf_h`` hours from
    the warm start ``ws`` (its reference resampled on ``scp.n_intervals + 1`` nodes)."""
    n = int(scp.n_intervals)
    r_ref, v_ref = ws.reference(n + 1)
    problem = setup.problem(tf_h, n, spacecraft, float(body.omega_rad_s), int(seed))
    return solve_hop(problem, Reference(r_ref, v_ref, None, ws.init), setup.models, scp)


def compute_sweep(setup: Any, ws: Any, tf_grid_h: Sequence[float], scp: SCPSettings,
                  spacecraft: Spacecraft, body: BodyParams, seed: int) -> list:
    """The t_f sweep of :func:`hoplib.mission.sweep.sweep` over ``tf_grid_h`` (h, ascending) of
    ``setup.mission`` (a :class:`hoplib.mission.setup.HopSetup`) from the warm start (its reference resampled
    on ``scp.n_intervals + 1`` nodes): one HopSolution per flight time."""
    grid = [float(t) for t in tf_grid_h]
    if grid != sorted(grid):
        raise ValueError(f"tf_grid_h must be ascending, got {grid}")
    n = int(scp.n_intervals)
    r_ref, _ = ws.reference(n + 1)
    problem = setup.problem(grid[0], n, spacecraft, float(body.omega_rad_s), int(seed))
    res = sweep(problem, Reference(r_ref, None, None, ws.init), setup.models, scp, grid)
    return list(res.solutions)
