"""Corridors of the multi-start portfolio and their fronts over the t_f grid (config ``corridor_sweep``).

Corridors: the mid-arc points (:func:`hoplib.mission.basins.mid_arc`) of every found candidate of a
mission, over all seeds, grouped by single-linkage clustering at ``corridor_km``.

A corridor that is dear at t* can be cheap at other flight times (M02: the corridor of M19's hop flown
backwards costs 1.59 kg at 1.5 h and 1.28-1.32 kg from 1.75 h on), so a corridor is only known once its
front is.  Per mission and corridor, the cheapest found hop of the corridor is the start of a sweep over the
grid, as the paper's Sec. III-C: chained from t* to the longer flight times, and from t* to the shorter
ones, each solve warm-started from the last converged one (:func:`hoplib.mission.sweep.rescale_reference`),
every solve audited as the portfolio's are.  With ``paper_starts``, the job also solves once at every grid t_f
from the paper formulation's hop at that t_f (:func:`paper_start_rows`, a formulation continuation).
Units: km, h, kg.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from hoplib.mission.basins import cluster_basins
from hoplib.mission.solve import solve_single
from hoplib.mission.sweep import chain_solves
from hoplib.mission.timegrid import TimeGrid
from hoplib.multistart.rows import CORRIDOR_UNITS, PAPER_START_CORRIDOR, candidate_row
from hoplib.multistart.starts import PathStart

__all__ = ["corridors", "sweep_corridor", "paper_start_rows"]


def corridors(df: Any, corridor_km: float) -> Any:
    """Per mission, the corridors of its found candidates (:data:`CORRIDOR_UNITS`, one row each, in order
    of first appearance by seed and candidate), and ``df`` with a ``corridor`` column (-1: not found)."""
    df = df.sort_values(["mission", "seed", "candidate"], kind="stable").reset_index(drop=True)
    df["corridor"] = -1
    rows = []
    for m, g in df[df["found"]].groupby("mission", sort=True):
        mids = g[["mid_x", "mid_y", "mid_z"]].to_numpy(float)
        lab = cluster_basins(mids, corridor_km)
        df.loc[g.index, "corridor"] = lab
        for c in range(int(lab.max()) + 1):
            gc = g[lab == c]
            best = gc.loc[gc["fuel_kg"].idxmin()]
            ctr = gc[["mid_x", "mid_y", "mid_z"]].to_numpy(float).mean(axis=0)
            rows.append({"mission": m, "corridor": int(c), "found": int(len(gc)),
                         "seeds": ",".join(str(s) for s in sorted(set(gc["seed"]))),
                         "candidates": ",".join(sorted(set(gc["candidate"]))),
                         "fuel_kg": float(best["fuel_kg"]), "tf_h": float(best["tf_h"]),
                         "min_clearance_km": float(gc["audit_cruise_km"].min()),
                         "mid_km": f"({ctr[0]:.2f},{ctr[1]:.2f},{ctr[2]:.2f})"})
    return pd.DataFrame(rows, columns=list(CORRIDOR_UNITS)), df


def sweep_corridor(setup: Any, job: Any, sol: Any, tf_grid_h: Sequence[float], seed: int, corridor: int,
                   start_candidate: str, trace: list | None = None) -> list[dict]:
    """Rows (:data:`hoplib.multistart.rows.SWEEP_UNITS`, candidate ``corridor_sweep``) of the corridor of
    ``sol`` (a converged ``HopSolution`` at a grid flight time) at every other t_f of ``tf_grid_h`` (h):
    chained upward from sol's t_f, then downward from it, each solve from the last converged one (rescaled
    in time, :func:`hoplib.mission.sweep.chain_solves`), each audited.  job:
    :class:`hoplib.studies.job.StudyJob` (its settings); setup: its ``setup()``.  trace: filled with
    (solution, the solution it was chained from) per row when given."""
    scp, sc, body = job.scp, job.spacecraft, job.body
    grid = TimeGrid.of(tf_grid_h)
    t0_h = float(sol.tf_s) / 3600.0
    if grid.match(t0_h) is None:
        raise ValueError(f"the corridor's hop flies {t0_h} h, not a time of tf_grid_h {list(grid)}")
    i0 = grid.index(t0_h)
    times = list(grid)
    problem = setup.problem(t0_h, int(scp.n_intervals), sc, float(body.omega_rad_s), int(seed))
    rows: list[dict] = []
    for leg in (times[i0 + 1:], times[i0 - 1::-1] if i0 > 0 else []):
        last = sol
        for tf_h in leg:  # one time per call, to time each solve
            t_start = time.perf_counter()
            (s,) = chain_solves(problem, [tf_h], setup.models, scp, "corridor", last=last)
            row = candidate_row(s, setup.mission.id, seed, "corridor_sweep", None,
                                time.perf_counter() - t_start)
            rows.append({**row, "corridor": int(corridor), "start_candidate": start_candidate,
                         "start_tf_h": t0_h})
            if trace is not None:
                trace.append((s, last))
            if s.converged:
                last = s
    return rows


def paper_start_rows(setup: Any, job: Any, paper_hops: Sequence[Any], mission: str,
                     tf_grid_h: Sequence[float], trace: list | None = None) -> list[dict]:
    """Rows (:data:`hoplib.multistart.rows.SWEEP_UNITS`, candidate ``paper_start``, corridor
    :data:`PAPER_START_CORRIDOR`) of a formulation continuation: each hop of ``paper_hops``
    (:class:`hoplib.io.Trajectory`, the paper formulation's sweep of ``mission``, rule paper_optimize) is
    the start of one solve at its own t_f, its flown path the reference
    (:class:`hoplib.multistart.starts.PathStart`), in the job's formulation and audited as every solve.  The
    paper formulation (vertex normals of the solve mesh, clearance on it alone) lands in basins that the
    chains of the job's formulation can miss; a paper hop that passes inside the finest shape is pushed out
    by the solve, or the solve fails its audit and is reported.  Every hop must be ``mission``'s, of the
    paper formulation, at a time of tf_grid_h (h), once each: else ValueError.  trace: filled with
    (solution, None) per row when given."""
    grid = TimeGrid(tuple(float(t) for t in tf_grid_h))
    rows: list[dict] = []
    seen: set[float] = set()
    for tr in paper_hops:
        meta = tr.meta
        where = f"paper hop of {meta.get('mission')} seed {meta.get('seed')} at {meta.get('tf_h')} h"
        if str(meta.get("mission")) != mission:
            raise ValueError(f"{where}: not a hop of {mission}")
        if str(meta.get("formulation")) != "paper":
            raise ValueError(f"{where}: formulation {meta.get('formulation')!r}, the paper starts need the "
                             "paper formulation's sweep")
        t = grid.match(float(meta["tf_h"]))
        if t is None:
            raise ValueError(f"{where}: not a time of tf_grid_h {list(grid)}")
        if t in seen:
            raise ValueError(f"{where}: a second hop at that time")
        seen.add(t)
        seed = int(meta["seed"])
        t0 = time.perf_counter()
        w = PathStart(np.asarray(tr.r, float), t * 3600.0, "paper_start")
        sol = solve_single(setup, w, t, job.scp, job.spacecraft, job.body, seed)
        row = candidate_row(sol, mission, seed, "paper_start", None, time.perf_counter() - t0)
        rows.append({**row, "corridor": PAPER_START_CORRIDOR, "start_candidate": "paper_formulation",
                     "start_tf_h": t})
        if trace is not None:
            trace.append((sol, None))
    return rows
