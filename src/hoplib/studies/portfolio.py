"""Multi-start portfolio: warm starts that explore, corridor bookkeeping across seeds and candidates, and
the best-of-portfolio catalog (beyond the paper; the paper's protocol, one BO warm start per seed and the
sweep from 1.5 h, stays the catalog of Table III).

Per (mission, seed), at the flight time t* the seed's own sweep selected (utopia point), SCP is started
from the candidates of ``portfolio.candidates``:

- ``line``: the straight chord (timing uniform);
- ``bo_at_selected``: a new physics-informed BO warm start at t* itself (the paper's BO runs at the first
  grid time, 1.5 h, and the sweep carries its corridor along the grid);
- ``gp_minima``: the ``gp_minima`` best trials of the seed's own BO history whose control points lie at
  least ``min_separation_km`` from the best trial's and from each other (distinct minima of the sampled
  objective, one per corridor candidate, not the single best);
- ``reverse``: the reverse mission's selected hop of the same seed (the same two sites the other way
  round), its path flown backwards in t* as the reference: the reverse mission's sweep chain and BO
  explore a different part of the shape, and its corridor is one the forward mission can use;
- ``sobol``: a seed-scrambled Sobol design of ``sobol_points`` control points over the BO box, J_BO
  evaluated at t*, its ``sobol_minima`` distinct best points (the best one and ones at least
  ``min_separation_km`` from it and each other) solved: a space-filling start-up design that depends on
  the seed by construction;

and ``primary`` is the seed's selected hop itself.  At one flight time a lower fuel is also a lower
utopia distance, so a candidate that converges cheaper improves the catalog on the catalog's own metric.

A candidate counts ("found") only when it converged and its audit passed: dense flown cruise clearance on
the audit shape >= d_safe - audit margin and open-loop replay on exact gravity within the replay
tolerance.  Corridors: the mid-arc points (:func:`hoplib.studies.seeds.mid_arc`) of every found candidate of
a mission, over all seeds, grouped by single-linkage clustering at ``corridor_km``.  The best-of-portfolio
hop of a mission is its cheapest found candidate.  Units: km, h, kg.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["CANDIDATES", "RUN_UNITS", "PORTFOLIO_UNITS", "CORRIDOR_UNITS", "distinct_minima", "candidate_row",
           "primary_row", "PathStart", "reverse_start", "sobol_points", "run_candidates", "reverse_mission",
           "corridors", "best_of_portfolio", "run_files", "aggregate_files"]

CANDIDATES = ("line", "bo_at_selected", "gp_minima", "reverse", "sobol")
#: kg: a candidate must beat the seed's own selected hop by more than this to replace it (solver noise)
TIE_KG = 1e-4

RUN_UNITS = {
    "mission": "", "seed": "", "candidate": "", "tf_h": "h", "fuel_kg": "kg", "status": "", "converged": "",
    "iterations": "1", "audit_cruise_km": "km (dense flown, audit shape)", "replay_miss_km": "km",
    "found": "", "mid_x": "km", "mid_y": "km", "mid_z": "km", "p1_x": "km", "p1_y": "km", "p1_z": "km",
    "wall_s": "s", "formulation": "", "shared_from_seed": "",
}
CORRIDOR_UNITS = {
    "mission": "", "corridor": "", "found": "1", "seeds": "", "candidates": "", "fuel_kg": "kg",
    "tf_h": "h", "min_clearance_km": "km (dense flown, audit shape)", "mid_km": "km",
}
PORTFOLIO_UNITS = {
    "mission": "", "fuel_kg": "kg", "tf_h": "h", "converged": "", "corridor": "", "seed": "", "candidate": "",
    "min_clearance_km": "km (dense flown, audit shape)", "n_corridors": "1", "catalog_fuel_kg": "kg",
    "saving_kg": "kg", "formulation": "",
}


def distinct_minima(trials: np.ndarray, k: int, min_separation_km: float) -> np.ndarray:
    """(<=k, 3) km control points: the trials (rows P1x, P1y, P1z km, J) in increasing J, skipping the
    best one and any closer than ``min_separation_km`` to the best or to one already taken."""
    T = np.asarray(trials, float).reshape(-1, 4)
    if k < 0 or not (min_separation_km > 0):
        raise ValueError(f"gp_minima must be >= 0 and min_separation_km > 0, got {k}, {min_separation_km}")
    if len(T) == 0 or k == 0:
        return np.zeros((0, 3))
    order = np.argsort(T[:, 3], kind="stable")
    taken = [T[order[0], :3]]
    out = []
    for i in order[1:]:
        p = T[i, :3]
        if all(np.linalg.norm(p - q) >= min_separation_km for q in taken):
            taken.append(p)
            out.append(p)
            if len(out) == k:
                break
    return np.array(out).reshape(-1, 3)


def candidate_row(sol: Any, mission_id: str, seed: int, candidate: str, p1: Sequence[float] | None,
                  f_floor_km: float, replay_tol_km: float, wall_s: float) -> dict:
    """One row of :data:`RUN_UNITS` from a solve (``HopSolution`` or a trajectory's metadata mapping with
    the same keys).  ``f_floor_km``: the audit's cruise floor (d_safe - margin), km."""
    from hoplib.studies.seeds import mid_arc

    get = (lambda k, d=math.nan: sol.get(k, d)) if isinstance(sol, Mapping) else (
        lambda k, d=math.nan: getattr(sol, k, d))
    audit = (sol.get("audit") or sol) if isinstance(sol, Mapping) else (sol.audit or {})
    clr = float(audit.get("audit_min_flown_cruise_km", math.nan))
    miss = float(get("replay_miss_km"))
    converged = bool(get("converged", False))
    found = bool(converged and clr >= f_floor_km and miss <= replay_tol_km)
    mid = mid_arc(np.asarray(get("r")))
    p = np.full(3, math.nan) if p1 is None else np.asarray(p1, float)
    return {"mission": mission_id, "seed": int(seed), "candidate": candidate,
            "tf_h": float(get("tf_s")) / 3600.0,
            "fuel_kg": float(get("fuel_kg")), "status": str(get("status", "")), "converged": converged,
            "iterations": int(get("iterations", 0)), "audit_cruise_km": clr, "replay_miss_km": miss,
            "found": found, "mid_x": mid[0], "mid_y": mid[1], "mid_z": mid[2], "p1_x": p[0], "p1_y": p[1],
            "p1_z": p[2], "wall_s": float(wall_s), "formulation": str(get("formulation", "")),
            "shared_from_seed": -1}


@dataclasses.dataclass(frozen=True)
class PortfolioSettings:
    """Config ``portfolio``: enabled, candidates (subset of :data:`CANDIDATES`), gp_minima (count),
    sobol_points (design size, 1), sobol_minima (count), min_separation_km (control points, km),
    corridor_km (mid-arc clustering threshold, km), seeds (the seeds whose (mission, seed) runs the
    candidates; None = every seed; every seed's selected hop counts as its ``primary`` candidate
    regardless)."""

    enabled: bool
    candidates: tuple[str, ...]
    gp_minima: int
    min_separation_km: float
    corridor_km: float
    seeds: tuple[int, ...] | None
    sobol_points: int = 128
    sobol_minima: int = 3

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> PortfolioSettings:
        keys = {"enabled", "candidates", "gp_minima", "sobol_points", "sobol_minima", "min_separation_km",
                "corridor_km", "seeds"}
        if set(section) != keys:
            raise ValueError(f"portfolio: expected keys {sorted(keys)}, got {sorted(section)}")
        bad = [c for c in section["candidates"] if c not in CANDIDATES]
        if bad:
            raise ValueError(f"portfolio.candidates: unknown {bad}; choose from {list(CANDIDATES)}")
        n_pts, n_min = int(section["sobol_points"]), int(section["sobol_minima"])
        if n_pts < 1 or n_pts & (n_pts - 1) or not 0 <= n_min <= n_pts:
            raise ValueError(f"portfolio.sobol_points must be a power of 2 and 0 <= sobol_minima <= it, got "
                             f"{n_pts}, {n_min}")
        seeds = None if section["seeds"] is None else tuple(int(s) for s in section["seeds"])
        return cls(bool(section["enabled"]), tuple(section["candidates"]), int(section["gp_minima"]),
                   float(section["min_separation_km"]), float(section["corridor_km"]), seeds, n_pts, n_min)


def _floors(scp: Mapping[str, Any]) -> tuple[float, float]:
    return float(scp["d_safe_km"]) - float(scp["audit_margin_km"]), float(scp["replay_tol_km"])


def primary_row(selected: Any, scp: Mapping[str, Any], p1: Sequence[float] | None = None) -> dict:
    """The row (:data:`RUN_UNITS`) of a seed's selected hop (:class:`hoplib.io.Trajectory`), candidate
    ``primary``; scp: the config ``scp`` section (audit floors)."""
    floor, rtol = _floors(scp)
    meta = dict(selected.meta, r=selected.r)
    return candidate_row(meta, str(meta["mission"]), int(meta["seed"]), "primary", p1, floor, rtol, 0.0)


@dataclasses.dataclass(frozen=True)
class PathStart:
    """An SCP reference that is a flown path rather than a Bezier: r (n,3) km from the mission's origin to
    its target (any node count: resampled uniformly in time), flown in tf_s s; init: its label."""

    r: np.ndarray
    tf_s: float
    init: str
    p1_km = None

    def start_key(self) -> tuple:
        """(init, digest of the path): two equal paths give bit-identical references (one solve)."""
        import hashlib

        return (self.init, hashlib.sha1(np.ascontiguousarray(self.r, float).tobytes()).hexdigest())

    def reference(self, n_nodes: int) -> tuple[np.ndarray, None]:
        """r (n_nodes,3) km (:func:`hoplib.warmstart.resample_path`, as the tour's
        :class:`hoplib.tour.TrajectoryReference`); v None (the SCP's finite differences)."""
        from hoplib.warmstart import resample_path

        return resample_path(self.r, n_nodes), None


def reverse_start(reverse_hop: Any, origin_km: Sequence[float], target_km: Sequence[float], tf_h: float,
                  tol_km: float = 1e-6) -> PathStart:
    """The reverse mission's hop (:class:`hoplib.io.Trajectory` or anything with ``r`` (n,3) km) flown
    backwards in tf_h h, as a reference from origin_km to target_km ((3,) km; the mission's sites): its
    end points must be those sites the other way round (within tol_km), else ValueError."""
    r = np.asarray(reverse_hop.r, float)[::-1].copy()
    for name, got, want in (("origin", r[0], origin_km), ("target", r[-1], target_km)):
        if np.linalg.norm(got - np.asarray(want, float)) > tol_km:
            raise ValueError(f"the reverse hop does not end at this mission's {name}: {got} km against "
                             f"{np.asarray(want, float)} km (a hop of another pair of sites?)")
    return PathStart(r, float(tf_h) * 3600.0, "reverse")


def sobol_points(cost: Any, box_km: float, seed: int, n_points: int, k: int,
                 min_separation_km: float) -> np.ndarray:
    """(<=k, 3) km control points: a Sobol design of n_points in [-box_km, box_km]^3 scrambled by seed,
    J_BO (``cost(P1) -> float``) evaluated on each, and its best point followed by its distinct minima
    (:func:`distinct_minima`, at least min_separation_km apart)."""
    from scipy.stats import qmc

    if k == 0:
        return np.zeros((0, 3))
    pts = qmc.scale(qmc.Sobol(3, scramble=True, seed=int(seed)).random(int(n_points)), [-box_km] * 3,
                    [box_km] * 3)
    J = np.array([float(cost(p)) for p in pts])
    T = np.column_stack([pts, J])
    best = pts[int(np.argmin(J))]
    return np.vstack([best, distinct_minima(T, k - 1, min_separation_km)])


def run_candidates(setup: Any, job: Any, primary: Any, ws: Any, trials: np.ndarray, st: PortfolioSettings,
                   warmstart_cfg: Mapping[str, Any], memo: dict | None = None,
                   reverse_hop: Any = None, only: str | None = None,
                   solutions: dict | None = None) -> list[dict]:
    """Rows (:data:`RUN_UNITS`) of every candidate of ``st`` for one (mission, seed).

    setup: :class:`hoplib.hopsetup.HopSetup`; job: :class:`hoplib.studies.StudyJob` (config slices);
    primary: the seed's selected trajectory (:class:`hoplib.io.Trajectory`); ws: the seed's BO warm start
    (:class:`hoplib.warmstart.WarmStart`, at the first grid time); trials: its BO history (n, 4).
    memo: solves of earlier seeds of the same mission in this process, by (warm-start key, t_f); a
    candidate whose start another seed already solved reuses that solve (``shared_from_seed`` names the
    seed; ``wall_s`` is then this seed's own cost, its BO only).  reverse_hop: the reverse mission's
    selected hop of this seed (:class:`hoplib.io.Trajectory`; needed by ``reverse``, else ignored; None
    skips ``reverse`` when the mission has no reverse in the config).  only: solve just the candidate of
    that name (e.g. ``sobol_2``; the others are not started); solutions: filled with candidate name ->
    its ``HopSolution`` when given."""
    from hoplib.hops import compute_warmstart, solve_single
    from hoplib.warmstart import snap_to_box

    box = float(warmstart_cfg["control_box_km"])

    scp, sc, body = dict(job.scp), dict(job.spacecraft), dict(job.body)
    seed, tf_h, mid = int(primary.meta["seed"]), float(primary.meta["tf_h"]), setup.mission.id
    floor, rtol = _floors(scp)
    rows: list[dict] = []
    sections = {"warmstart": dict(warmstart_cfg), "spacecraft": sc, "body": body}
    starts: list[tuple[str, Any]] = []
    if "line" in st.candidates:
        starts.append(("line", lambda: compute_warmstart(
            setup.shape, setup.models.gravity, setup.coarse_mission, seed, "line", tf_h, sections)))
    if "bo_at_selected" in st.candidates:
        starts.append(("bo_at_selected", lambda: compute_warmstart(
            setup.shape, setup.models.gravity, setup.coarse_mission, seed, "bo", tf_h, sections)))
    if "gp_minima" in st.candidates:
        for j, p1 in enumerate(distinct_minima(trials, st.gp_minima, st.min_separation_km)):
            starts.append((f"gp_minimum_{j + 1}", lambda p1=p1: dataclasses.replace(
                ws, p1_km=snap_to_box(p1, box), tf_s=tf_h * 3600.0, init="bo")))
    if "reverse" in st.candidates and reverse_hop is not None:
        starts.append(("reverse", lambda: reverse_start(reverse_hop, setup.mission.origin.position,
                                                        setup.mission.target.position, tf_h)))
    if "sobol" in st.candidates and st.sobol_minima > 0:
        from hoplib.warmstart import WarmStartLeg

        cm = setup.coarse_mission
        leg = WarmStartLeg(cm.origin.position, cm.target.position, tf_h * 3600.0, float(body["omega_rad_s"]))
        cost = leg.cost(setup.models.gravity, setup.shape, dict(warmstart_cfg), sc)
        for j, p1 in enumerate(sobol_points(cost, box, seed, st.sobol_points, st.sobol_minima,
                                            st.min_separation_km)):
            starts.append((f"sobol_{j + 1}", lambda p1=p1: dataclasses.replace(
                ws, p1_km=snap_to_box(p1, box), tf_s=tf_h * 3600.0, init="bo")))
    memo = {} if memo is None else memo
    for name, make in starts:
        if only is not None and name != only:
            continue
        t0 = time.perf_counter()
        w = make()
        key = (w.start_key(), round(tf_h, 9))
        src = memo.get(key)
        if src is None:
            sol = solve_single(setup, w, tf_h, scp, sc, body, seed)
            memo[key] = (seed, sol)
        else:
            sol = src[1]
        row = candidate_row(sol, mid, seed, name, None if w.init == "line" else w.p1_km, floor, rtol,
                            time.perf_counter() - t0)
        row["shared_from_seed"] = -1 if src is None else int(src[0])
        rows.append(row)
        if solutions is not None:
            solutions[name] = sol
    return rows


def corridors(df: Any, corridor_km: float) -> Any:
    """Per mission, the corridors of its found candidates (:data:`CORRIDOR_UNITS`, one row each, in order
    of first appearance by seed and candidate), and ``df`` with a ``corridor`` column (-1: not found)."""
    import pandas as pd

    from hoplib.studies.seeds import cluster_basins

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


def best_of_portfolio(df: Any, corr: Any) -> Any:
    """One row per mission (:data:`PORTFOLIO_UNITS`): its cheapest found candidate, a primary winning
    ties within :data:`TIE_KG` (else the cheapest primary, ``converged`` False and corridor -1),
    beside the paper-protocol catalog's fuel (the mean over seeds of the primary hops) and the saving."""
    import pandas as pd

    out = []
    for m, g in df.groupby("mission", sort=True):
        prim = g[g["candidate"] == "primary"]
        found = g[g["found"]]
        pool = found if len(found) else prim
        key = pool["fuel_kg"] - np.where(pool["candidate"] == "primary", TIE_KG, 0.0)
        best = pool.loc[key.idxmin()]
        cat = float(prim["fuel_kg"].mean())
        out.append({"mission": m, "fuel_kg": float(best["fuel_kg"]), "tf_h": float(best["tf_h"]),
                    "converged": bool(len(found) > 0), "corridor": int(best["corridor"]),
                    "seed": int(best["seed"]), "candidate": str(best["candidate"]),
                    "min_clearance_km": float(best["audit_cruise_km"]),
                    "n_corridors": int((corr["mission"] == m).sum()), "catalog_fuel_kg": cat,
                    "saving_kg": cat - float(best["fuel_kg"]), "formulation": str(best["formulation"])})
    return pd.DataFrame(out, columns=list(PORTFOLIO_UNITS))


def reverse_mission(missions: Mapping[str, Sequence[str]], mission_id: str) -> str | None:
    """The id of the mission that flies ``mission_id``'s two sites the other way round (config
    ``missions``: id -> [origin, target]), or None when the config has none."""
    a, b = missions[mission_id]
    return next((m for m, (o, t) in missions.items() if (o, t) == (b, a) and m != mission_id), None)


def run_files(job: Any, selected_files: Sequence[Any], warmstart_files: Sequence[Any],
              warmstart_cfg: Mapping[str, Any], portfolio_cfg: Mapping[str, Any], out: Any,
              reverse_files: Sequence[Any] = ()) -> list[dict]:
    """Workflow step: the candidates of every seed of one mission (``selected_files``,
    ``warmstart_files`` and, for ``reverse``, the reverse mission's ``reverse_files`` in the same seed
    order; empty when the mission has no reverse), in one process, a start already solved for another
    seed at the same t_f reused (:func:`run_candidates`); writes their rows (:data:`RUN_UNITS`)."""
    import pandas as pd

    from hoplib.io import read_parquet, read_trajectory, write_parquet
    from hoplib.warmstart import read_warmstart

    if len(selected_files) != len(warmstart_files):
        raise ValueError(f"{len(selected_files)} selected files for {len(warmstart_files)} warm starts")
    st = PortfolioSettings.from_config(portfolio_cfg)
    reverse_files = list(reverse_files)
    if reverse_files and len(reverse_files) != len(selected_files):
        raise ValueError(f"{len(reverse_files)} reverse-mission hops for {len(selected_files)} seeds")
    setup = job.setup()
    rows: list[dict] = []
    memo: dict = {}
    seeds = []
    for i, (sel_f, ws_f) in enumerate(zip(selected_files, warmstart_files, strict=True)):
        primary = read_trajectory(sel_f)
        rev = read_trajectory(reverse_files[i]) if reverse_files else None
        if rev is not None and int(rev.meta["seed"]) != int(primary.meta["seed"]):
            raise ValueError(f"{reverse_files[i]} is seed {rev.meta['seed']}'s hop, {sel_f} is seed "
                             f"{primary.meta['seed']}'s")
        ws = read_warmstart(ws_f)
        if int(ws.seed if ws.seed is not None else primary.meta["seed"]) != int(primary.meta["seed"]):
            raise ValueError(f"{ws_f} is seed {ws.seed}'s warm start, {sel_f} is seed "
                             f"{primary.meta['seed']}'s hop")
        _, md = read_parquet(ws_f)
        trials = np.asarray(md.get("trials") or np.zeros((0, 4)), float).reshape(-1, 4)
        rows += run_candidates(setup, job, primary, ws, trials, st, warmstart_cfg, memo, rev)
        seeds.append(int(primary.meta["seed"]))
    write_parquet(pd.DataFrame(rows, columns=list(RUN_UNITS)), out,
                  {"mission": setup.mission.id, "seeds": seeds, "solves": len(memo)}, RUN_UNITS)
    return rows


def aggregate_files(files: Sequence[Any], selected_files: Sequence[Any], portfolio_cfg: Mapping[str, Any],
                    scp: Mapping[str, Any], outputs: Mapping[str, Any], sweep_files: Sequence[Any] = (),
                    corridor_sweep_cfg: Mapping[str, Any] | None = None,
                    masses_kg: tuple[float, float] | None = None) -> dict:
    """Workflow step: corridors and the best-of-portfolio catalog over the candidate run files and every
    seed's selected hop (``primary``); ``outputs``: best, corridors, runs (Parquet paths) and tables_dir
    (tables portfolio{,_corridors}.{csv,md}); with ``sweep_files`` (rule corridor_sweep, one per
    mission) also envelope (Parquet path; table portfolio_envelope): the corridors' fronts and the
    mission's multi-start front (:mod:`hoplib.studies.corridor_sweep`).  corridor_sweep_cfg: config
    ``corridor_sweep`` (None: disabled, selection ``selected_tf``); masses_kg: (m_wet, m_dry) for the
    utopia distances.  Returns the summary (totals, kg)."""
    from pathlib import Path

    import pandas as pd

    from hoplib.io import read_trajectory, write_parquet
    from hoplib.studies import concat_tables, write_table
    from hoplib.studies.corridor_sweep import (
        ENVELOPE_UNITS,
        SOLVED,
        SWEEP_UNITS,
        CorridorSweepSettings,
        at_selected_times,
        envelope,
        utopia_best,
    )

    st = PortfolioSettings.from_config(portfolio_cfg)
    cand, _ = concat_tables(files) if files else (pd.DataFrame(columns=list(RUN_UNITS)), {})
    prim = pd.DataFrame([primary_row(read_trajectory(f), scp) for f in selected_files],
                        columns=list(RUN_UNITS))
    runs = pd.concat([prim, cand], ignore_index=True)
    corr, runs = corridors(runs, st.corridor_km)
    best = best_of_portfolio(runs, corr)
    cs = CorridorSweepSettings.from_config(corridor_sweep_cfg or {"enabled": False,
                                                                  "selection": "selected_tf"})
    if cs.enabled != bool(sweep_files):
        raise ValueError(f"corridor_sweep.enabled is {cs.enabled} but {len(sweep_files)} corridor sweep "
                         "files were given")
    env = None
    if cs.enabled:
        if masses_kg is None:
            raise ValueError("the corridor sweep needs masses_kg = (m_wet, m_dry) for the utopia distances")
        sw, _ = concat_tables(sweep_files)
        sw = sw[list(SWEEP_UNITS)] if len(sw) else pd.DataFrame(columns=list(SWEEP_UNITS))
        # selected_tf: the corridor-sweep rows at the seeds' selected t_f are hops at that t_f too
        best = best_of_portfolio(pd.concat([runs, at_selected_times(runs, sw)], ignore_index=True), corr)
        env = envelope(pd.concat([runs, sw], ignore_index=True), *masses_kg)
        # a mission with no found hop at any t_f has no utopia point: the utopia rule refuses it (by name),
        # the default rule keeps its primary and reports no utopia total
        complete = set(best["mission"]) <= set(env["mission"])
        utopia = utopia_best(env, best) if complete or cs.selection == "utopia" else None
    at_selected_total, at_selected_h = float(best["fuel_kg"].sum()), float(best["tf_h"].sum())
    if cs.selection == "utopia":
        best = utopia
    per_cand = runs.groupby("candidate").agg(solves=("found", "size"), found=("found", "sum"))
    wins = best["candidate"].value_counts()
    summ = {"portfolio_total_kg": float(best["fuel_kg"].sum()),
            "catalog_total_kg": float(best["catalog_fuel_kg"].sum()),
            "missions": int(len(best)), "all_converged": bool(best["converged"].all()),
            "corridors": int(len(corr)), "candidate_solves": int((runs["candidate"] != "primary").sum()),
            "candidate_wall_s": float(runs["wall_s"].sum()),
            "found_by_candidate": {str(k): int(v) for k, v in per_cand["found"].items()},
            "best_by_candidate": {str(k): int(v) for k, v in wins.items()},
            "formulation": ",".join(sorted(set(runs["formulation"]))),
            "selection": cs.selection, "selected_tf_total_kg": at_selected_total,
            "selected_tf_tf_total_h": at_selected_h}
    if env is not None:
        solved = sw["candidate"].isin(SOLVED)
        summ.update({"corridor_sweep_solves": int(solved.sum()),
                     "paper_start_solves": int((sw["candidate"] == "paper_start").sum()),
                     "front_repair_solves": int((sw["candidate"] == "front_repair").sum()),
                     "corridor_sweep_wall_s": float(sw["wall_s"].sum()),
                     "utopia_total_kg": float(utopia["fuel_kg"].sum()) if utopia is not None else math.nan,
                     "utopia_tf_total_h": float(utopia["tf_h"].sum()) if utopia is not None else math.nan})
    write_parquet(best, outputs["best"], {"summary": summ}, PORTFOLIO_UNITS)
    write_parquet(corr, outputs["corridors"], {"summary": summ}, CORRIDOR_UNITS)
    write_parquet(runs, outputs["runs"], {"summary": summ}, {**RUN_UNITS, "corridor": ""})
    td = Path(outputs["tables_dir"])
    form = summ["formulation"]
    rule = {"selected_tf": "the cheapest found hop at the seeds' selected t_f",
            "utopia": "the utopia point of the multi-start front"}[cs.selection]
    write_table(best, td / "portfolio", title=f"Best-of-portfolio catalog (formulation {form}; {rule}): "
                f"total {summ['portfolio_total_kg']:.3f} kg against the paper-protocol catalog's "
                f"{summ['catalog_total_kg']:.3f} kg (mean over seeds)")
    if env is not None:
        write_parquet(env, outputs["envelope"], {"summary": summ}, ENVELOPE_UNITS)
        tot = (f"total {summ['utopia_total_kg']:.3f} kg, {summ['utopia_tf_total_h']:.2f} h"
               if utopia is not None else "no total: a mission has no found hop at any t_f")
        write_table(env, td / "portfolio_envelope",
                    title=f"Multi-start front per mission (formulation {form}): the cheapest found hop at "
                    f"each t_f over every row (corridor sweeps, paper starts, front repairs); selected: its "
                    f"utopia point ({tot}; at the seeds' selected t_f: {at_selected_total:.3f} kg, "
                    f"{at_selected_h:.2f} h)")
    write_table(corr, td / "portfolio_corridors", title=f"Corridors per mission (formulation {form})")
    return summ
