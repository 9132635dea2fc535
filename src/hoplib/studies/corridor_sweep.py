"""Corridor sweeps: every corridor of the multi-start portfolio flown over the whole t_f grid, and the
paper's utopia-point selection over the mission's multi-start front (beyond the paper; config
``corridor_sweep``).

The portfolio (:mod:`hoplib.studies.portfolio`) solves its candidates at the flight time t* that each seed's
own sweep selected.  A corridor that is dear at t* can be cheap at other flight times (M02: the
corridor of M19's hop flown backwards costs 1.59 kg at 1.5 h and 1.28-1.32 kg from 1.75 h on), so a
corridor is only known once its front is.  Per mission and corridor, the cheapest found hop of the corridor
is the start of a sweep over the grid, as the paper's Sec. III-C: chained from t* to the longer flight
times, and from t* to the shorter ones, each solve warm-started from the last converged one
(:func:`hoplib.sweep.rescale_reference`), every solve audited as the portfolio's are.  A corridor whose
cheapest hop is a seed's selected hop (``primary``) already has its front: that seed's own sweep, read
from the catalog's sweep files (candidate ``catalog_sweep``).  With ``paper_starts``, the job also solves
once at every grid t_f from the paper formulation's hop at that t_f (:func:`paper_start_rows`, a formulation
continuation), and with ``repair_rounds`` mends the mission's front from its neighbours
(:func:`repair_front`).

The mission's multi-start front is then, at each grid t_f, the cheapest found hop of any corridor (its
envelope), and the selection ``utopia`` applies the paper's rule (eq. utopia) to it, as the catalog does to
one seed's sweep.  ``selected_tf`` keeps the portfolio's own rule, the cheapest found hop at the seeds'
selected t* (the catalog's flight time), over the candidates and every corridor-sweep row that lands at a t*
(:func:`at_selected_times`).  Units: km, h, kg.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hoplib.studies.portfolio import RUN_UNITS, _floors, candidate_row, corridors, primary_row

__all__ = ["SELECTIONS", "PAPER_START_CORRIDOR", "SWEEP_UNITS", "ENVELOPE_UNITS", "CorridorSweepSettings",
           "solve_options", "rebuild_solution", "sweep_corridor", "sweep_files", "paper_start_rows",
           "repair_front", "envelope", "at_selected_times", "utopia_best"]

SELECTIONS = ("selected_tf", "utopia")
SOLVED = ("corridor_sweep", "paper_start", "front_repair")  # row candidates solved by the corridor-sweep job
PAPER_START_CORRIDOR = -1  # a paper start's corridor: none of the portfolio's (those are clustered at t*)
SWEEP_UNITS = {**RUN_UNITS, "corridor": "", "start_candidate": "", "start_tf_h": "h"}
ENVELOPE_UNITS = {
    "mission": "", "tf_h": "h", "fuel_kg": "kg", "seed": "", "candidate": "", "corridor": "",
    "audit_cruise_km": "km (dense flown, audit shape)", "replay_miss_km": "km", "utopia_d": "1",
    "selected": "",
}


def _on_grid(grid: Sequence[float], tf_h: float) -> float | None:
    """The time of ``grid`` (h) equal to tf_h (h) to 1e-9 h, or None."""
    return next((g for g in grid if math.isclose(g, tf_h, abs_tol=1e-9)), None)


def solve_options(section: Mapping[str, Any]) -> tuple[bool, int]:
    """(paper_starts, repair_rounds) of config ``corridor_sweep``: the keys that change the sweeps' solves
    (rule corridor_sweep takes only these), defaults False and 0; ValueError names a bad value."""
    rounds = section.get("repair_rounds", 0)
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
        raise ValueError(f"corridor_sweep.repair_rounds must be an integer >= 0, got {rounds!r}")
    return bool(section.get("paper_starts", False)), int(rounds)


@dataclasses.dataclass(frozen=True)
class CorridorSweepSettings:
    """Config ``corridor_sweep``: enabled (sweep every corridor over the grid), selection (the
    best-of-portfolio rule: ``selected_tf`` | ``utopia``; ``utopia`` needs enabled), paper_starts (also
    solve, at every grid t_f, from the paper formulation's hop of the ablation seed at that t_f: rows
    ``paper_start``; needs enabled), repair_rounds (rounds of :func:`repair_front`; 0: none)."""

    enabled: bool
    selection: str
    paper_starts: bool = False
    repair_rounds: int = 0

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> CorridorSweepSettings:
        keys, optional = {"enabled", "selection"}, {"paper_starts", "repair_rounds"}
        if not keys <= set(section) <= keys | optional:
            raise ValueError(f"corridor_sweep: expected keys {sorted(keys)} (and optionally "
                             f"{sorted(optional)}), got {sorted(section)}")
        sel = str(section["selection"])
        if sel not in SELECTIONS:
            raise ValueError(f"corridor_sweep.selection must be one of {list(SELECTIONS)}, got {sel!r}")
        if sel == "utopia" and not section["enabled"]:
            raise ValueError("corridor_sweep.selection utopia needs corridor_sweep.enabled: true (the "
                             "corridors' fronts)")
        paper, rounds = solve_options(section)
        if paper and not section["enabled"]:
            raise ValueError("corridor_sweep.paper_starts needs corridor_sweep.enabled: true (the paper "
                             "starts are rows of the corridor sweeps)")
        if rounds and not section["enabled"]:
            raise ValueError("corridor_sweep.repair_rounds needs corridor_sweep.enabled: true (the repair "
                             "solves are rows of the corridor sweeps)")
        return cls(bool(section["enabled"]), sel, paper, rounds)


def rebuild_solution(setup: Any, job: Any, row: Mapping[str, Any], primary: Any, ws: Any, trials: np.ndarray,
                     st: Any, warmstart_cfg: Mapping[str, Any], reverse_hop: Any = None) -> Any:
    """The ``HopSolution`` of one portfolio row (:data:`hoplib.studies.portfolio.RUN_UNITS`), solved again
    from the same start (the solves are deterministic).  Arguments as
    :func:`hoplib.studies.portfolio.run_candidates` for the row's seed; st: the portfolio settings that
    produced the row.  ValueError when the candidate is not one of them or the solve does not give the
    row's fuel (to 1e-9 kg): the run file and the config disagree."""
    from hoplib.studies.portfolio import run_candidates

    name = str(row["candidate"])
    sols: dict = {}
    run_candidates(setup, job, primary, ws, trials, st, warmstart_cfg, {}, reverse_hop, only=name,
                   solutions=sols)
    where = f"{row['mission']} seed {int(row['seed'])} candidate {name}"
    if name not in sols:
        raise ValueError(f"{where}: not a candidate of portfolio.candidates {list(st.candidates)}")
    sol = sols[name]
    if not abs(sol.fuel_kg - float(row["fuel_kg"])) <= 1e-9:
        raise ValueError(f"{where}: solved again it takes {sol.fuel_kg:.9f} kg, the run file says "
                         f"{float(row['fuel_kg']):.9f} kg (was the file written with another config?)")
    return sol


def sweep_corridor(setup: Any, job: Any, sol: Any, tf_grid_h: Sequence[float], seed: int, corridor: int,
                   start_candidate: str, trace: list | None = None) -> list[dict]:
    """Rows (:data:`SWEEP_UNITS`, candidate ``corridor_sweep``) of the corridor of ``sol`` (a converged
    ``HopSolution`` at a grid flight time) at every other t_f of ``tf_grid_h`` (h): chained upward from
    sol's t_f, then downward from it, each solve from the last converged one (rescaled in time,
    :func:`hoplib.sweep.chain_solves`), each audited.  job: :class:`hoplib.studies.StudyJob` (config
    slices); setup: its ``setup()``.  trace: filled with (solution, the solution it was chained from) per
    row when given."""
    from hoplib.sweep import chain_solves

    scp, sc, body = dict(job.scp), dict(job.spacecraft), dict(job.body)
    floor, rtol = _floors(scp)
    grid = sorted(float(t) for t in tf_grid_h)
    t0_h = float(sol.tf_s) / 3600.0
    t0 = _on_grid(grid, t0_h)
    if t0 is None:
        raise ValueError(f"the corridor's hop flies {t0_h} h, not a time of tf_grid_h {grid}")
    i0 = grid.index(t0)
    problem = setup.problem(t0_h, int(scp["n_intervals"]), sc, float(body["omega_rad_s"]), int(seed))
    rows: list[dict] = []
    for times in (grid[i0 + 1:], grid[i0 - 1::-1] if i0 > 0 else []):
        last = sol
        for tf_h in times:  # one time per call, to time each solve
            t_start = time.perf_counter()
            (s,) = chain_solves(problem, [tf_h], setup.models, scp, "corridor", last=last)
            row = candidate_row(s, setup.mission.id, seed, "corridor_sweep", None, floor, rtol,
                                time.perf_counter() - t_start)
            rows.append({**row, "corridor": int(corridor), "start_candidate": start_candidate,
                         "start_tf_h": t0_h})
            if trace is not None:
                trace.append((s, last))
            if s.converged:
                last = s
    return rows


def sweep_files(job: Any, run_file: Any, selected_files: Sequence[Any], warmstart_files: Sequence[Any],
                catalog_sweep_files: Sequence[Sequence[Any]], warmstart_cfg: Mapping[str, Any],
                portfolio_cfg: Mapping[str, Any], tf_grid_h: Sequence[float], out: Any,
                reverse_files: Sequence[Any] = (), paper_sweep_files: Sequence[Any] = (),
                repair_rounds: int = 0) -> Any:
    """Workflow step (rule corridor_sweep): the fronts of every corridor of one mission; writes their rows
    (:data:`SWEEP_UNITS`) to ``out`` and returns them (DataFrame).

    run_file: the mission's portfolio candidates (rule portfolio_run); selected_files, warmstart_files,
    reverse_files: per portfolio seed, as :func:`hoplib.studies.portfolio.run_files`;
    catalog_sweep_files: per portfolio seed, its sweep files (one per grid t_f).  The corridors are those of
    the aggregate (same rows, same clustering).  A corridor whose cheapest found hop is a candidate is
    rebuilt (:func:`rebuild_solution`) and swept (:func:`sweep_corridor`); one whose cheapest is a seed's
    selected hop gets that seed's own sweep (``catalog_sweep`` rows).  paper_sweep_files: the paper
    formulation's sweep of the mission (rule paper_optimize, one file per grid t_f; empty: none), each hop
    the start of one solve at its own t_f (:func:`paper_start_rows`).  repair_rounds: then that many rounds
    of :func:`repair_front` over every hop of the mission (the portfolio's candidates among them)."""
    import pandas as pd

    from hoplib.io import read_parquet, read_trajectory, write_parquet
    from hoplib.studies.portfolio import PortfolioSettings
    from hoplib.warmstart import read_warmstart

    st = PortfolioSettings.from_config(portfolio_cfg)
    n_seeds = len(selected_files)
    if len(warmstart_files) != n_seeds or len(catalog_sweep_files) != n_seeds:
        raise ValueError(f"{n_seeds} selected files, {len(warmstart_files)} warm starts and "
                         f"{len(catalog_sweep_files)} sweeps: one of each per seed")
    reverse_files = list(reverse_files)
    cand, _ = read_parquet(run_file)
    primaries = [read_trajectory(f) for f in selected_files]
    seeds = [int(p.meta["seed"]) for p in primaries]
    prim = pd.DataFrame([primary_row(p, job.scp) for p in primaries], columns=list(RUN_UNITS))
    _, runs = corridors(pd.concat([prim, cand], ignore_index=True), st.corridor_km)
    mission = str(primaries[0].meta["mission"])
    if set(runs["mission"]) != {mission}:
        raise ValueError(f"{run_file}: rows of {sorted(set(runs['mission']))}, the selected hops are "
                         f"{mission}'s")
    floor, rtol = _floors(job.scp)
    setup = None
    rows: list[dict] = []
    # every hop of the mission with its solution where one is in memory (the repair's sources), and the
    # (solution, t_f) pairs a chain already solved
    pool: dict[Any, list] = {k: [dict(r), primaries[seeds.index(int(r["seed"]))]
                                 if r["candidate"] == "primary" else None] for k, r in runs.iterrows()}
    extra: list[tuple[dict, Any]] = []
    done: set[tuple[int, float]] = set()
    found = runs[runs["found"]]
    for c, g in found.groupby("corridor", sort=True):
        best = g.loc[g["fuel_kg"].idxmin()]
        i = seeds.index(int(best["seed"]))
        if best["candidate"] == "primary":
            trs = sorted((read_trajectory(f) for f in catalog_sweep_files[i]), key=lambda tr: tr.tf_s)
            last = None
            for tr in trs:  # the catalog's chain: each from the last converged one before it
                if last is not None:
                    done.add((id(last), round(tr.tf_s / 3600.0, 9)))
                if bool(tr.meta.get("converged")):
                    last = tr
                if math.isclose(float(tr.meta["tf_h"]), float(best["tf_h"]), abs_tol=1e-9):
                    pool[best.name][1] = tr  # the selected hop itself: already a portfolio row
                    continue
                meta = dict(tr.meta, r=tr.r)
                row = candidate_row(meta, mission, seeds[i], "catalog_sweep", None, floor, rtol, 0.0)
                rows.append({**row, "corridor": int(c), "start_candidate": "primary",
                             "start_tf_h": float(best["tf_h"])})
                extra.append((rows[-1], tr))
            continue
        if setup is None:
            setup = job.setup()
        ws = read_warmstart(warmstart_files[i])
        _, md = read_parquet(warmstart_files[i])
        trials = np.asarray(md.get("trials") or np.zeros((0, 4)), float).reshape(-1, 4)
        rev = read_trajectory(reverse_files[i]) if reverse_files else None
        sol = rebuild_solution(setup, job, best, primaries[i], ws, trials, st, warmstart_cfg, rev)
        pool[best.name][1] = sol
        trace: list = []
        rows += sweep_corridor(setup, job, sol, tf_grid_h, seeds[i], int(c), str(best["candidate"]), trace)
        extra += list(zip(rows[len(rows) - len(trace):], (s for s, _ in trace), strict=True))
        done.update((id(parent), round(s.tf_s / 3600.0, 9)) for s, parent in trace)
    if paper_sweep_files:
        setup = job.setup() if setup is None else setup
        trace = []
        rows += paper_start_rows(setup, job, [read_trajectory(f) for f in paper_sweep_files], mission,
                                 tf_grid_h, trace)
        extra += list(zip(rows[len(rows) - len(trace):], (s for s, _ in trace), strict=True))
    rounds = 0
    if repair_rounds:
        setup = job.setup() if setup is None else setup
        everything = [tuple(v) for v in pool.values()] + extra
        mended, rounds = repair_front(setup, job, everything, done, tf_grid_h, repair_rounds)
        rows += mended
    df = pd.DataFrame(rows, columns=list(SWEEP_UNITS))
    write_parquet(df, out, {"mission": mission, "seeds": seeds,
                            "corridors": int(found["corridor"].nunique()), "repair_rounds": rounds,
                            "solves": int(df["candidate"].isin(SOLVED).sum())},
                 SWEEP_UNITS)
    return df


def paper_start_rows(setup: Any, job: Any, paper_hops: Sequence[Any], mission: str,
                     tf_grid_h: Sequence[float], trace: list | None = None) -> list[dict]:
    """Rows (:data:`SWEEP_UNITS`, candidate ``paper_start``, corridor :data:`PAPER_START_CORRIDOR`) of a
    formulation continuation: each hop of ``paper_hops`` (:class:`hoplib.io.Trajectory`, the paper
    formulation's sweep of ``mission``, rule paper_optimize) is the start of one solve at its own t_f, its
    flown path the reference (:class:`hoplib.studies.portfolio.PathStart`), in the job's formulation and
    audited as every solve.  The paper formulation (vertex normals of the solve mesh, clearance on it
    alone) lands in basins that the chains of the job's formulation can miss; a paper hop that passes
    inside the finest shape is pushed out by the solve, or the solve fails its audit and is reported.
    Every hop must be ``mission``'s, of the paper formulation, at a time of tf_grid_h (h), once each: else
    ValueError.  trace: filled with (solution, None) per row when given."""
    from hoplib.hops import solve_single
    from hoplib.studies.portfolio import PathStart

    grid = [float(t) for t in tf_grid_h]
    floor, rtol = _floors(job.scp)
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
        tf_h = float(meta["tf_h"])
        t = _on_grid(grid, tf_h)
        if t is None:
            raise ValueError(f"{where}: not a time of tf_grid_h {grid}")
        if t in seen:
            raise ValueError(f"{where}: a second hop at that time")
        seen.add(t)
        seed = int(meta["seed"])
        t0 = time.perf_counter()
        w = PathStart(np.asarray(tr.r, float), t * 3600.0, "paper_start")
        sol = solve_single(setup, w, t, job.scp, job.spacecraft, job.body, seed)
        row = candidate_row(sol, mission, seed, "paper_start", None, floor, rtol, time.perf_counter() - t0)
        rows.append({**row, "corridor": PAPER_START_CORRIDOR, "start_candidate": "paper_formulation",
                     "start_tf_h": t})
        if trace is not None:
            trace.append((sol, None))
    return rows


def repair_front(setup: Any, job: Any, pool: list, done: set, tf_grid_h: Sequence[float],
                 rounds: int) -> tuple[list[dict], int]:
    """Rows (:data:`SWEEP_UNITS`, candidate ``front_repair``) that mend a mission's multi-start front from
    its neighbours: in each round, the front (per grid t_f the cheapest found hop of ``pool``, a seed's
    selected hop winning ties within :data:`hoplib.studies.portfolio.TIE_KG`, as :func:`envelope`; a hop
    displaces one before it in ``pool`` only when cheaper by more than TIE_KG, so that solver noise starts no
    new round) is taken, and every front hop is solved again at the next shorter and the next longer grid
    time, time-rescaled (:func:`hoplib.sweep.chain_solves`) and audited as every solve.  A chained sweep
    carries one hop to the next time and then goes on from whatever that solve found, so where it fell into
    a dearer basin the front's better hop beside it was never carried over; this does.

    pool: (row, solution) of every hop of the mission (solution: a ``HopSolution`` or a trajectory, None when
    not in memory: not a source); it gains the new rows.  done: (id of a solution, t_f h) pairs already
    solved (by a chain or an earlier round): not solved again.  A round with nothing left to solve ends the
    repair.  Returns (rows, rounds run)."""
    from hoplib.studies.portfolio import TIE_KG
    from hoplib.sweep import chain_solves

    scp, sc, body = dict(job.scp), dict(job.spacecraft), dict(job.body)
    floor, rtol = _floors(scp)
    grid = sorted(float(t) for t in tf_grid_h)
    rows: list[dict] = []
    ran = 0
    for _ in range(int(rounds)):
        front: dict[float, tuple[float, dict, Any]] = {}
        for row, sol in pool:
            t = _on_grid(grid, float(row["tf_h"]))
            if not row["found"] or t is None:
                continue
            key = float(row["fuel_kg"]) - (TIE_KG if row["candidate"] == "primary" else 0.0)
            if t not in front or key < front[t][0] - TIE_KG:  # solver noise does not move the front
                front[t] = (key, row, sol)
        work = [(t, grid[j], *front[grid[j]][1:]) for i, t in enumerate(grid) for j in (i - 1, i + 1)
                if 0 <= j < len(grid) and grid[j] in front and front[grid[j]][2] is not None
                and (id(front[grid[j]][2]), round(t, 9)) not in done]
        if not work:
            break
        ran += 1
        for t, t_src, src_row, src in work:
            done.add((id(src), round(t, 9)))
            t0 = time.perf_counter()
            seed = int(src_row["seed"])
            problem = setup.problem(t, int(scp["n_intervals"]), sc, float(body["omega_rad_s"]), seed)
            (s,) = chain_solves(problem, [t], setup.models, scp, "repair", last=src)
            row = candidate_row(s, setup.mission.id, seed, "front_repair", None, floor, rtol,
                                time.perf_counter() - t0)
            row.update(corridor=int(src_row["corridor"]), start_candidate=str(src_row["candidate"]),
                       start_tf_h=t_src)
            rows.append(row)
            pool.append((row, s))
    return rows, ran


def envelope(pool: Any, m_wet_kg: float, m_dry_kg: float) -> Any:
    """Per mission and t_f, the cheapest found hop of ``pool`` (rows with :data:`SWEEP_UNITS` columns or
    :data:`hoplib.studies.portfolio.RUN_UNITS` plus ``corridor``): the mission's multi-start front
    (:data:`ENVELOPE_UNITS`), with the utopia distance of every point (paper eq. utopia, normalized over
    the mission's envelope) and ``selected`` at its minimum (first on ties).  At a t_f a seed's selected
    hop (``primary``) wins ties within :data:`hoplib.studies.portfolio.TIE_KG`, as in the
    best-of-portfolio catalog.  Masses kg."""
    import pandas as pd

    from hoplib.selection import utopia_distances
    from hoplib.studies.portfolio import TIE_KG

    f = pool[pool["found"]].copy()
    f["_key"] = f["fuel_kg"] - np.where(f["candidate"] == "primary", TIE_KG, 0.0)
    f = f.sort_values(["mission", "tf_h", "_key", "seed", "candidate"], kind="stable")
    env = f.groupby(["mission", "tf_h"], sort=True).head(1).reset_index(drop=True)
    out = []
    for _, g in env.groupby("mission", sort=True):
        m_final = m_wet_kg - g["fuel_kg"].to_numpy(float)
        d = utopia_distances(g["tf_h"].to_numpy(float), m_final, m_wet_kg, m_dry_kg)
        k = int(np.argmin(d))
        for j, (_, r) in enumerate(g.iterrows()):
            out.append({"mission": r["mission"], "tf_h": float(r["tf_h"]), "fuel_kg": float(r["fuel_kg"]),
                        "seed": int(r["seed"]), "candidate": str(r["candidate"]),
                        "corridor": int(r["corridor"]),
                        "audit_cruise_km": float(r["audit_cruise_km"]),
                        "replay_miss_km": float(r["replay_miss_km"]), "utopia_d": float(d[j]),
                        "selected": j == k})
    return pd.DataFrame(out, columns=list(ENVELOPE_UNITS))


def at_selected_times(runs: Any, sweeps: Any) -> Any:
    """The rows of ``sweeps`` (:data:`SWEEP_UNITS`) at a flight time that one of their mission's seeds
    selected (a ``primary`` row of ``runs`` at that t_f, h): what the ``selected_tf`` rule adds to the
    portfolio's candidates, since a corridor sweep, paper start or front repair that lands there is one more
    hop at the catalog's flight time."""
    prim = runs[runs["candidate"] == "primary"]
    sel = {(m, round(float(t), 9)) for m, t in zip(prim["mission"], prim["tf_h"], strict=True)}
    keep = [(m, round(float(t), 9)) in sel for m, t in zip(sweeps["mission"], sweeps["tf_h"], strict=True)]
    return sweeps[np.asarray(keep, bool)] if len(sweeps) else sweeps


def utopia_best(env: Any, best_at_selected: Any) -> Any:
    """The best-of-portfolio rows (:data:`hoplib.studies.portfolio.PORTFOLIO_UNITS`) of the ``utopia``
    selection: each mission's selected envelope point, beside the paper-protocol catalog's fuel and
    corridor count of ``best_at_selected`` (the ``selected_tf`` rows of the same missions)."""
    out = best_at_selected.set_index("mission").copy()
    sel = env[env["selected"]].set_index("mission")
    missing = sorted(set(out.index) - set(sel.index))
    if missing:
        raise ValueError(f"no found hop at any t_f for {missing}: the utopia selection needs one")
    for col in ("fuel_kg", "tf_h", "seed", "candidate", "corridor"):
        out[col] = sel.loc[out.index, col]
    out["min_clearance_km"] = sel.loc[out.index, "audit_cruise_km"]
    out["converged"] = True
    out["saving_kg"] = out["catalog_fuel_kg"] - out["fuel_kg"]
    return out.reset_index()[list(best_at_selected.columns)]
