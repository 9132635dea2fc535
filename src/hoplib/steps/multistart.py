"""File steps of the multi-start portfolio: rules portfolio_run (:func:`run_files`), corridor_sweep
(:func:`sweep_files`) and portfolio (:func:`aggregate_files`).  Units: km, h, kg."""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hoplib.config import WarmStartSettings
from hoplib.io import read_parquet, read_trajectory, write_parquet
from hoplib.mission.timegrid import TimeGrid
from hoplib.multistart.corridors import corridors, paper_start_rows, sweep_corridor
from hoplib.multistart.front import at_selected_times, best_of_portfolio, envelope, repair_front, utopia_best
from hoplib.multistart.rows import (
    CORRIDOR_UNITS,
    ENVELOPE_UNITS,
    PORTFOLIO_UNITS,
    RUN_UNITS,
    SOLVED,
    SWEEP_UNITS,
    candidate_row,
    primary_row,
)
from hoplib.multistart.screen import SCREEN_UNITS, SCREENED, screen_totals
from hoplib.multistart.settings import CorridorSweepSettings, PortfolioSettings
from hoplib.multistart.starts import SeedStarts, rebuild_solution, run_candidates
from hoplib.studies import concat_tables, write_table
from hoplib.warmstart import read_warmstart

__all__ = ["SeedFiles", "SweepSolves", "seed_files", "read_seed", "run_files", "sweep_files",
           "aggregate_files"]

PathLike = str | os.PathLike


@dataclasses.dataclass(frozen=True)
class SeedFiles:
    """One portfolio seed's input files: its selected hop, its BO warm start, the reverse mission's
    selected hop of the same seed (None: no ``reverse`` candidate) and its catalog sweep (one file per grid
    t_f; rule corridor_sweep only)."""

    selected: PathLike
    warmstart: PathLike
    reverse: PathLike | None
    sweeps: tuple[PathLike, ...]


@dataclasses.dataclass(frozen=True)
class SweepSolves:
    """The corridor-sweep job's extra solves: paper_sweep_files, the paper formulation's sweep of the
    mission (one file per grid t_f; empty: no paper starts), and repair_rounds (config
    ``corridor_sweep.repair_rounds``; 0: no front repair)."""

    paper_sweep_files: tuple[PathLike, ...]
    repair_rounds: int


def seed_files(selected: Sequence[PathLike], warmstart: Sequence[PathLike], reverse: Sequence[PathLike] = (),
               sweeps: Sequence[Sequence[PathLike]] = ()) -> list[SeedFiles]:
    """Per seed, its :class:`SeedFiles`, from lists in the same seed order (reverse, sweeps: empty for
    none); ValueError when their lengths disagree."""
    n = len(selected)
    reverse, sweeps = list(reverse), [tuple(s) for s in sweeps]
    if len(warmstart) != n:
        raise ValueError(f"{n} selected files for {len(warmstart)} warm starts")
    if reverse and len(reverse) != n:
        raise ValueError(f"{len(reverse)} reverse-mission hops for {n} seeds")
    if sweeps and len(sweeps) != n:
        raise ValueError(f"{n} selected files and {len(sweeps)} sweeps: one of each per seed")
    return [SeedFiles(selected[i], warmstart[i], reverse[i] if reverse else None, sweeps[i] if sweeps else ())
            for i in range(n)]


def read_seed(files: SeedFiles) -> SeedStarts:
    """The :class:`hoplib.multistart.starts.SeedStarts` of one seed's files; ValueError when the warm start
    or the reverse hop is another seed's."""
    primary = read_trajectory(files.selected)
    seed = int(primary.meta["seed"])
    rev = read_trajectory(files.reverse) if files.reverse is not None else None
    if rev is not None and int(rev.meta["seed"]) != seed:
        raise ValueError(f"{files.reverse} is seed {rev.meta['seed']}'s hop, {files.selected} is seed "
                         f"{seed}'s")
    ws = read_warmstart(files.warmstart)
    if int(ws.seed if ws.seed is not None else seed) != seed:
        raise ValueError(f"{files.warmstart} is seed {ws.seed}'s warm start, {files.selected} is seed "
                         f"{seed}'s hop")
    _, md = read_parquet(files.warmstart)
    trials = np.asarray(md.get("trials") or np.zeros((0, 4)), float).reshape(-1, 4)
    return SeedStarts(primary, ws, trials, rev)


def run_files(job: Any, seeds: Sequence[SeedFiles], warmstart: WarmStartSettings, st: PortfolioSettings,
              out: PathLike) -> list[dict]:
    """Rule portfolio_run: the candidates of every seed of one mission (``seeds``, :func:`seed_files`) in
    one process, a start already solved for another seed at the same t_f reused
    (:func:`hoplib.multistart.starts.run_candidates`); writes their rows
    (:data:`hoplib.multistart.rows.RUN_UNITS`).  warmstart, st: the settings of config ``warmstart`` and
    ``portfolio``."""
    setup = job.setup()
    rows: list[dict] = []
    memo: dict = {}
    done = []
    for files in seeds:
        seed_in = read_seed(files)
        rows += run_candidates(setup, job, seed_in, st, warmstart, memo)
        done.append(seed_in.seed)
    units = dict(RUN_UNITS)
    meta = {"mission": setup.mission.id, "seeds": done, "solves": len(memo)}
    if st.screen_intervals is not None:  # the screen's own columns and its cost at each N
        units.update(SCREEN_UNITS)
        meta["solves"] = sum(1 for k in memo if k[0] != "finished")
        meta["screen"] = {**screen_totals(rows), "screen_intervals": int(st.screen_intervals),
                          "n_intervals": int(job.scp.n_intervals)}
    write_parquet(pd.DataFrame(rows, columns=list(units)), out, meta, units)
    return rows


def _catalog_sweep_rows(files: SeedFiles, best: Any, corridor: int, pool_entry: list,
                        done: set) -> tuple[list[dict], list[tuple[dict, Any]]]:
    """Rows (candidate ``catalog_sweep``) of a corridor whose cheapest hop is the seed's selected one: that
    seed's own sweep, read from its files; ``pool_entry`` gets the selected hop's trajectory and ``done``
    the (parent, t_f key) pairs the catalog's chain solved.  Returns (rows, (row, trajectory) pairs)."""
    trs = sorted((read_trajectory(f) for f in files.sweeps), key=lambda tr: tr.tf_s)
    rows: list[dict] = []
    extra: list[tuple[dict, Any]] = []
    last = None
    seed, start_tf = int(best["seed"]), float(best["tf_h"])
    for tr in trs:  # the catalog's chain: each from the last converged one before it
        if last is not None:
            done.add((id(last), TimeGrid.key(tr.tf_s / 3600.0)))
        if bool(tr.meta.get("converged")):
            last = tr
        if TimeGrid.key(float(tr.meta["tf_h"])) == TimeGrid.key(start_tf):
            pool_entry[1] = tr  # the selected hop itself: already a portfolio row
            continue
        row = candidate_row(dict(tr.meta, r=tr.r), str(best["mission"]), seed, "catalog_sweep", None,
                            0.0)
        rows.append({**row, "corridor": int(corridor), "start_candidate": "primary", "start_tf_h": start_tf})
        extra.append((rows[-1], tr))
    return rows, extra


def _mission_runs(job: Any, run_file: PathLike, primaries: list, st: PortfolioSettings) -> tuple[Any, str]:
    """The mission's candidate rows with its primaries, clustered into corridors as the aggregate does."""
    cand, _ = read_parquet(run_file)
    prim = pd.DataFrame([primary_row(p) for p in primaries], columns=list(RUN_UNITS))
    _, runs = corridors(pd.concat([prim, cand], ignore_index=True), st.corridor_km)
    mission = str(primaries[0].meta["mission"])
    if set(runs["mission"]) != {mission}:
        raise ValueError(f"{run_file}: rows of {sorted(set(runs['mission']))}, the selected hops are "
                         f"{mission}'s")
    return runs, mission


def sweep_files(job: Any, run_file: PathLike, seeds: Sequence[SeedFiles], warmstart: WarmStartSettings,
                st: PortfolioSettings, tf_grid_h: Sequence[float], out: PathLike,
                solves: SweepSolves) -> Any:
    """Rule corridor_sweep: the fronts of every corridor of one mission; writes their rows
    (:data:`hoplib.multistart.rows.SWEEP_UNITS`) to ``out`` and returns them (DataFrame).

    run_file: the mission's portfolio candidates (rule portfolio_run); warmstart, st: the settings of config
    ``warmstart`` and ``portfolio``; seeds: per portfolio seed its files
    with its catalog sweep (:func:`seed_files`).  The corridors are those of the aggregate (same rows, same
    clustering).  A corridor whose cheapest found hop is a candidate is rebuilt
    (:func:`hoplib.multistart.starts.rebuild_solution`) and swept
    (:func:`hoplib.multistart.corridors.sweep_corridor`); one whose cheapest is a seed's selected hop gets
    that seed's own sweep (``catalog_sweep`` rows).  solves (:class:`SweepSolves`): each hop of the paper
    formulation's sweep the start of one solve at its own t_f
    (:func:`hoplib.multistart.corridors.paper_start_rows`), then that many rounds of
    :func:`hoplib.multistart.front.repair_front` over every hop of the mission (the portfolio's candidates
    among them)."""
    paper_files, repair_rounds = list(solves.paper_sweep_files), solves.repair_rounds
    if any(not f.sweeps for f in seeds):
        raise ValueError("rule corridor_sweep needs every seed's catalog sweep files")
    primaries = [read_trajectory(f.selected) for f in seeds]
    ids = [int(p.meta["seed"]) for p in primaries]
    runs, mission = _mission_runs(job, run_file, primaries, st)
    setup = functools.lru_cache(maxsize=1)(job.setup)  # loaded on first use
    rows: list[dict] = []
    # every hop of the mission with its solution where one is in memory (the repair's sources), and the
    # (solution, t_f key) pairs a chain already solved
    pool: dict[Any, list] = {k: [dict(r), primaries[ids.index(int(r["seed"]))]
                                 if r["candidate"] == "primary" else None] for k, r in runs.iterrows()}
    extra: list[tuple[dict, Any]] = []
    done: set[tuple[int, float]] = set()
    found = runs[runs["found"]]
    for c, g in found.groupby("corridor", sort=True):
        best = g.loc[g["fuel_kg"].idxmin()]
        i = ids.index(int(best["seed"]))
        if best["candidate"] == "primary":
            more, pairs = _catalog_sweep_rows(seeds[i], best, int(c), pool[best.name], done)
            rows += more
            extra += pairs
            continue
        sol = rebuild_solution(setup(), job, best, read_seed(seeds[i]), st, warmstart)
        pool[best.name][1] = sol
        trace: list = []
        rows += sweep_corridor(setup(), job, sol, tf_grid_h, ids[i], int(c), str(best["candidate"]), trace)
        extra += list(zip(rows[len(rows) - len(trace):], (s for s, _ in trace), strict=True))
        done.update((id(parent), TimeGrid.key(s.tf_s / 3600.0)) for s, parent in trace)
    if paper_files:
        trace = []
        rows += paper_start_rows(setup(), job, [read_trajectory(f) for f in paper_files], mission, tf_grid_h,
                                 trace)
        extra += list(zip(rows[len(rows) - len(trace):], (s for s, _ in trace), strict=True))
    rounds = 0
    if repair_rounds:
        everything = [tuple(v) for v in pool.values()] + extra
        mended, rounds = repair_front(setup(), job, everything, done, tf_grid_h, repair_rounds)
        rows += mended
    df = pd.DataFrame(rows, columns=list(SWEEP_UNITS))
    write_parquet(df, out, {"mission": mission, "seeds": ids, "corridors": int(found["corridor"].nunique()),
                            "repair_rounds": rounds, "solves": int(df["candidate"].isin(SOLVED).sum())},
                  SWEEP_UNITS)
    return df


def _portfolio_summary(runs: Any, corr: Any, best: Any, selection: str,
                       at_selected: tuple[float, float]) -> dict:
    per_cand = runs.groupby("candidate").agg(solves=("found", "size"), found=("found", "sum"))
    wins = best["candidate"].value_counts()
    return {"portfolio_total_kg": float(best["fuel_kg"].sum()),
            "catalog_total_kg": float(best["catalog_fuel_kg"].sum()),
            "missions": int(len(best)), "all_converged": bool(best["converged"].all()),
            "corridors": int(len(corr)), "candidate_solves": int((runs["candidate"] != "primary").sum()
                                                                 - (runs["status"] == SCREENED).sum()),
            **({"screened": int((runs["status"] == SCREENED).sum())} if "screen_fuel_kg" in runs else {}),
            "candidate_wall_s": float(runs["wall_s"].sum()),
            "found_by_candidate": {str(k): int(v) for k, v in per_cand["found"].items()},
            "best_by_candidate": {str(k): int(v) for k, v in wins.items()},
            "formulation": ",".join(sorted(set(runs["formulation"]))),
            "selection": selection, "selected_tf_total_kg": at_selected[0],
            "selected_tf_tf_total_h": at_selected[1]}


def _sweep_summary(sw: Any, utopia: Any) -> dict:
    solved = sw["candidate"].isin(SOLVED)
    return {"corridor_sweep_solves": int(solved.sum()),
            "paper_start_solves": int((sw["candidate"] == "paper_start").sum()),
            "front_repair_solves": int((sw["candidate"] == "front_repair").sum()),
            "corridor_sweep_wall_s": float(sw["wall_s"].sum()),
            "utopia_total_kg": float(utopia["fuel_kg"].sum()) if utopia is not None else math.nan,
            "utopia_tf_total_h": float(utopia["tf_h"].sum()) if utopia is not None else math.nan}


def _write_outputs(outputs: Mapping[str, Any], frames: dict, summ: dict, selection: str) -> None:
    """The aggregate's Parquet files and tables (frames: best, corr, runs and, with the sweeps, env)."""
    best, corr, runs, env = frames["best"], frames["corr"], frames["runs"], frames.get("env")
    write_parquet(best, outputs["best"], {"summary": summ}, PORTFOLIO_UNITS)
    write_parquet(corr, outputs["corridors"], {"summary": summ}, CORRIDOR_UNITS)
    write_parquet(runs, outputs["runs"], {"summary": summ},
                  {**RUN_UNITS, **{k: u for k, u in SCREEN_UNITS.items() if k in runs}, "corridor": ""})
    td = Path(outputs["tables_dir"])
    form = summ["formulation"]
    rule = {"selected_tf": "the cheapest found hop at the seeds' selected t_f",
            "utopia": "the utopia point of the multi-start front"}[selection]
    write_table(best, td / "portfolio", title=f"Best-of-portfolio catalog (formulation {form}; {rule}): "
                f"total {summ['portfolio_total_kg']:.3f} kg against the paper-protocol catalog's "
                f"{summ['catalog_total_kg']:.3f} kg (mean over seeds)")
    if env is not None:
        write_parquet(env, outputs["envelope"], {"summary": summ}, ENVELOPE_UNITS)
        tot = (f"total {summ['utopia_total_kg']:.3f} kg, {summ['utopia_tf_total_h']:.2f} h"
               if not math.isnan(summ["utopia_total_kg"])
               else "no total: a mission has no found hop at any t_f")
        write_table(env, td / "portfolio_envelope",
                    title=f"Multi-start front per mission (formulation {form}): the cheapest found hop at "
                    f"each t_f over every row (corridor sweeps, paper starts, front repairs); selected: its "
                    f"utopia point ({tot}; at the seeds' selected t_f: "
                    f"{summ['selected_tf_total_kg']:.3f} kg, {summ['selected_tf_tf_total_h']:.2f} h)")
    write_table(corr, td / "portfolio_corridors", title=f"Corridors per mission (formulation {form})")


def aggregate_files(files: Sequence[PathLike], selected_files: Sequence[PathLike],
                    st: PortfolioSettings, outputs: Mapping[str, Any], sweep_files: Sequence[PathLike],
                    cs: CorridorSweepSettings, masses_kg: tuple[float, float]) -> dict:
    """Rule portfolio: corridors and the best-of-portfolio catalog over the candidate run files and every
    seed's selected hop (``primary``); ``outputs``: best, corridors, runs (Parquet paths) and tables_dir
    (tables portfolio{,_corridors}.{csv,md}); with ``sweep_files`` (rule corridor_sweep, one per
    mission) also envelope (Parquet path; table portfolio_envelope): the corridors' fronts and the
    mission's multi-start front.  st, cs: the settings of config ``portfolio`` and ``corridor_sweep``;
    masses_kg: (m_wet, m_dry) for the utopia distances.  Returns the summary (totals, kg)."""
    cand, _ = concat_tables(files) if files else (pd.DataFrame(columns=list(RUN_UNITS)), {})
    prim = pd.DataFrame([primary_row(read_trajectory(f)) for f in selected_files],
                        columns=list(RUN_UNITS))
    runs = pd.concat([prim, cand], ignore_index=True)
    corr, runs = corridors(runs, st.corridor_km)
    best = best_of_portfolio(runs, corr)
    if cs.enabled != bool(sweep_files):
        raise ValueError(f"corridor_sweep.enabled is {cs.enabled} but {len(sweep_files)} corridor sweep "
                         "files were given")
    env = utopia = sw = None
    if cs.enabled:
        sw, _ = concat_tables(sweep_files)
        sw = sw[list(SWEEP_UNITS)] if len(sw) else pd.DataFrame(columns=list(SWEEP_UNITS))
        # selected_tf: the corridor-sweep rows at the seeds' selected t_f are hops at that t_f too
        best = best_of_portfolio(pd.concat([runs, at_selected_times(runs, sw)], ignore_index=True), corr)
        env = envelope(pd.concat([runs, sw], ignore_index=True), *masses_kg)
        # a mission with no found hop at any t_f has no utopia point: the utopia rule refuses it (by name),
        # the default rule keeps its primary and reports no utopia total
        complete = set(best["mission"]) <= set(env["mission"])
        utopia = utopia_best(env, best) if complete or cs.selection == "utopia" else None
    at_selected = (float(best["fuel_kg"].sum()), float(best["tf_h"].sum()))
    if cs.selection == "utopia":
        best = utopia
    summ = _portfolio_summary(runs, corr, best, cs.selection, at_selected)
    if env is not None:
        summ.update(_sweep_summary(sw, utopia))
    frames = {"best": best, "corr": corr, "runs": runs, **({"env": env} if env is not None else {})}
    _write_outputs(outputs, frames, summ, cs.selection)
    return summ
