"""The coarse screen of the multi-start portfolio (config ``portfolio.screen_intervals``).

With the screen on, every candidate of a (mission, seed) is first solved at the coarse N (same formulation
and settings, the warm start resampled on the coarse grid).  The coarse solutions, converged or not, are
grouped into corridors by their mid-arc points (single linkage at ``portfolio.corridor_km``, as
:func:`hoplib.multistart.corridors.corridors`) together with the hops already finished at N at this t_f:
the seed's selected hop (``primary``) and, in the same job, every hop finished before at the same t_f.

A corridor that holds a finished hop is not solved again.  Of every other corridor, its cheapest converged
coarse candidate (the SCP's convergence tests passed, the coarse audit aside: :data:`COARSE_CONVERGED`) is
finished at N, from (``portfolio.screen_finish``):

- ``start``: the candidate's own warm start, the very solve the protocol without a screen makes;
- ``coarse``: its coarse solution interpolated onto the N grid (:func:`refine_reference`): fewer
  iterations at N, but on the paper config's M02 it settled 16 g above the direct solve, same corridor.

When that finish is not found (converged and passed by its audit), the next cheapest converged coarse
candidate of the corridor is finished.  Every other candidate keeps a row of status ``screened`` (no fuel,
not found) with its coarse fuel in ``screen_fuel_kg``.  Units: km, s, kg.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from hoplib.mission.basins import cluster_basins, mid_arc
from hoplib.mission.floors import found
from hoplib.mission.solve import solve_single
from hoplib.mission.timegrid import TimeGrid
from hoplib.multistart.rows import candidate_row, primary_row
from hoplib.scp import Reference, solve_hop

__all__ = ["SCREEN_UNITS", "SCREENED", "COARSE_CONVERGED", "Screened", "refine_reference", "coarse_scp",
           "solve_coarse", "finish", "screen_plan", "run_screened", "screen_columns", "screened_row",
           "screen_totals"]

#: the columns a screened run file has beside :data:`hoplib.multistart.rows.RUN_UNITS`
SCREEN_UNITS = {"screen_fuel_kg": "kg", "screen_status": "", "screen_iterations": "1", "screen_s": "s",
                "screen_corridor": "", "screen_by": "", "finish_s": "s"}
#: the status of a candidate the screen did not finish at N (never a number downstream)
SCREENED = "screened"
#: coarse statuses that passed the SCP's convergence tests: the audit at the coarse N (its clearance and
#: replay) may fail where the solve at N passes it (paper config M19: most coarse solves "unsafe", and the
#: line's corridor had no other), so a coarse solve needs to have converged, not to have passed its audit
COARSE_CONVERGED = ("converged", "unsafe", "unflyable")


@dataclasses.dataclass
class Screened:
    """One candidate at the coarse N: name, its warm start w, coarse (``HopSolution``), coarse_s (s, its
    coarse solve; 0 when shared), shared_from (the seed whose solve it reuses, -1: none)."""

    name: str
    w: Any
    coarse: Any
    coarse_s: float
    shared_from: int


def refine_reference(sol: Any, n_intervals: int, init: str = "") -> Reference:
    """The SCP reference on n_intervals + 1 nodes uniform in time of a solution ``sol`` (``HopSolution``: t
    (M,) s, r (M,3) km, v (M,3) km/s, m (M,) kg, at any node count): positions by the cubic Hermite
    interpolant of (r, v), velocities its derivative, log-mass ln(m/kg) linear in time.  Where a node of
    the new grid falls on one of ``sol`` (e.g. coarse N = 100, N = 300), r, v and m are reproduced there."""
    t = np.asarray(sol.t, float)
    n = int(n_intervals)
    if n < 2:
        raise ValueError(f"n_intervals must be >= 2, got {n}")
    tt = np.linspace(t[0], t[-1], n + 1)
    spline = CubicHermiteSpline(t, np.asarray(sol.r, float), np.asarray(sol.v, float), axis=0)
    r, v = spline(tt), spline.derivative()(tt)
    k = np.clip(np.searchsorted(t, tt), 0, len(t) - 1)
    hit = np.isclose(t[k], tt, rtol=0.0, atol=1e-9 * max(1.0, float(t[-1])))
    r[hit], v[hit] = np.asarray(sol.r, float)[k[hit]], np.asarray(sol.v, float)[k[hit]]
    z = np.interp(tt, t, np.log(np.asarray(sol.m, float)))
    return Reference(r, v, z, init)


def coarse_scp(scp: Any, screen_intervals: int) -> Any:
    """``scp`` (:class:`hoplib.config.SCPSettings`) at the coarse N; ValueError unless 2 <= screen_intervals
    < scp.n_intervals."""
    n = int(screen_intervals)
    if not 2 <= n < int(scp.n_intervals):
        raise ValueError(f"portfolio.screen_intervals must be in [2, scp.n_intervals = {scp.n_intervals}), "
                         f"got {n}")
    return dataclasses.replace(scp, n_intervals=n)


def solve_coarse(setup: Any, job: Any, w: Any, tf_h: float, seed: int, screen_intervals: int) -> Any:
    """The ``HopSolution`` of warm start w at tf_h h on the coarse grid (:func:`coarse_scp`); setup, job as
    :func:`hoplib.multistart.starts.run_candidates`."""
    return solve_single(setup, w, tf_h, coarse_scp(job.scp, screen_intervals), job.spacecraft, job.body, seed)


def finish(setup: Any, job: Any, coarse: Any, tf_h: float, seed: int, init: str) -> Any:
    """The ``HopSolution`` at the job's N (``job.scp.n_intervals``) and tf_h h from a coarse solution
    (:func:`refine_reference`; reference label ``init``), audited as every solve."""
    n = int(job.scp.n_intervals)
    problem = setup.problem(tf_h, n, job.spacecraft, float(job.body.omega_rad_s), int(seed))
    return solve_hop(problem, refine_reference(coarse, n, init), setup.models, job.scp)


def screen_plan(coarse: Sequence[Any], anchors: Sequence[tuple[str, np.ndarray]],
                corridor_km: float) -> tuple[np.ndarray, list[list[int]], dict[int, str]]:
    """The screen's decision for one (mission, seed, t_f).

    coarse: the coarse solutions (``r`` (n,3) km, ``fuel_kg`` kg, ``status``) of the candidates, a
    candidate counting as converged when its status is one of :data:`COARSE_CONVERGED`;
    anchors: (label, mid-arc point (3,) km) of every hop already finished at N at this t_f.  Returns
    (labels (len(coarse),) the candidates' corridors, per corridor with no anchor the indices of its
    converged candidates in increasing coarse fuel (the order they are finished in), and per anchored
    corridor the label of its first anchor)."""
    mids = [mid_arc(np.asarray(s.r)) for s in coarse] + [np.asarray(a, float) for _, a in anchors]
    if not mids:
        return np.zeros(0, int), [], {}
    lab = cluster_basins(np.array(mids).reshape(-1, 3), corridor_km)
    n = len(coarse)
    held: dict[int, str] = {}
    for (name, _), c in zip(anchors, lab[n:], strict=True):
        held.setdefault(int(c), name)
    queues = []
    for c in sorted(set(int(x) for x in lab[:n]) - set(held)):
        idx = [i for i in range(n) if lab[i] == c and str(coarse[i].status) in COARSE_CONVERGED]
        if idx:
            queues.append(sorted(idx, key=lambda i: (float(coarse[i].fuel_kg), i)))
    return lab[:n], queues, held


def screen_columns(cand: Screened, corridor: int, by: str, finish_s: float) -> dict:
    """The :data:`SCREEN_UNITS` columns of one candidate (corridor: its screen corridor; by: what finished
    its corridor: ``primary``, a candidate's name, ``seed <k> <candidate>`` for another seed's, "" for
    nothing; finish_s: s, its solve at N here, 0 when none or shared)."""
    s = cand.coarse
    return {"screen_fuel_kg": float(s.fuel_kg), "screen_status": str(s.status),
            "screen_iterations": int(s.iterations), "screen_s": float(cand.coarse_s),
            "screen_corridor": int(corridor), "screen_by": by, "finish_s": float(finish_s)}


def screened_row(row: dict) -> dict:
    """A candidate row (:data:`hoplib.multistart.rows.RUN_UNITS`, from its coarse solve) as the screen
    keeps it: status ``screened``, not converged, not found, no fuel, iterations and audit figures unset
    (its mid-arc point stays the coarse one)."""
    return {**row, "fuel_kg": math.nan, "status": SCREENED, "converged": False, "found": False,
            "iterations": 0, "audit_cruise_km": math.nan, "replay_miss_km": math.nan}


def is_found(sol: Any) -> bool:
    """Whether a solve counts as found (:func:`hoplib.mission.floors.found`)."""
    return found(bool(sol.converged), sol.audit)


def screen_totals(rows: Sequence[dict]) -> dict:
    """Per job: the SCP iterations and seconds at the coarse N and at N (solves of this job only: a solve
    another seed's row already holds is not counted twice), and the counts of finished and screened
    candidates."""
    own_c = [r for r in rows if float(r["screen_s"]) > 0]
    own_f = [r for r in rows if float(r["finish_s"]) > 0]
    return {"screen_intervals": None, "coarse_solves": len(own_c),
            "coarse_iterations": int(sum(int(r["screen_iterations"]) for r in own_c)),
            "coarse_s": float(sum(float(r["screen_s"]) for r in own_c)), "fine_solves": len(own_f),
            "fine_iterations": int(sum(int(r["iterations"]) for r in own_f)),
            "fine_s": float(sum(float(r["finish_s"]) for r in own_f)),
            "finished": int(sum(r["status"] != SCREENED for r in rows)),
            "screened": int(sum(r["status"] == SCREENED for r in rows))}


def _coarse_phase(setup: Any, job: Any, seed_in: Any, starts: Sequence[tuple[str, Any]], n_coarse: int,
                  memo: dict) -> list[tuple[Screened, float]]:
    """(candidate at the coarse N, seconds its warm start took) of every start, a coarse solve of the same
    start at the same t_f by another seed reused (memo key ``("coarse", start key, t_f key)``)."""
    seed, tf_h = seed_in.seed, seed_in.tf_h
    out = []
    for name, make in starts:
        t0 = time.perf_counter()
        w = make()
        t1 = time.perf_counter()
        key = ("coarse", w.start_key(), TimeGrid.key(tf_h))
        src = memo.get(key)
        if src is None:
            memo[key] = (seed, solve_coarse(setup, job, w, tf_h, seed, n_coarse))
        t2 = time.perf_counter()
        out.append((Screened(name, w, memo[key][1], t2 - t1 if src is None else 0.0,
                             -1 if src is None else int(src[0])), t1 - t0))
    return out


def _finish_one(setup: Any, job: Any, cand: Screened, seed_in: Any, memo: dict,
                mode: str) -> tuple[Any, float, int]:
    """(solution at N, seconds here (0: shared), the seed whose finish it reuses (-1: none)) of a candidate
    (memo key ``("finish", start key, t_f key)``), from its warm start (mode ``start``) or its coarse
    solution (``coarse``, :func:`finish`)."""
    key = ("finish", cand.w.start_key(), TimeGrid.key(seed_in.tf_h))
    src = memo.get(key)
    t0 = time.perf_counter()
    if src is None and mode == "start":
        memo[key] = (seed_in.seed, solve_single(setup, cand.w, seed_in.tf_h, job.scp, job.spacecraft,
                                                job.body, seed_in.seed))
    elif src is None:
        memo[key] = (seed_in.seed, finish(setup, job, cand.coarse, seed_in.tf_h, seed_in.seed,
                                          f"{cand.w.init}+screen"))
    own = src is None
    return memo[key][1], (time.perf_counter() - t0) if own else 0.0, -1 if own else int(src[0])


def run_screened(setup: Any, job: Any, seed_in: Any, starts: Sequence[tuple[str, Any]], st: Any,
                 memo: dict, only: str | None = None) -> tuple[list[dict], dict]:
    """Rows (:data:`hoplib.multistart.rows.RUN_UNITS` and :data:`SCREEN_UNITS`) of the candidates
    ``starts`` ((name, function making its warm start)) of one (mission, seed) with the screen at
    ``st.screen_intervals`` (module doc), and the N solutions by candidate name.  Arguments as
    :func:`hoplib.multistart.starts.run_candidates`; memo also holds, per t_f key, the hops finished at N in
    this job (``("finished", t_f key)``: (seed, name, mid-arc point km), a finished candidate's coarse and
    fine points both).  only: that candidate alone,
    finished from its coarse solve whatever its corridor
    (:func:`hoplib.multistart.starts.rebuild_solution`)."""
    seed, tf_h, mission = seed_in.seed, seed_in.tf_h, setup.mission.id
    cands = _coarse_phase(setup, job, seed_in, [s for s in starts if only in (None, s[0])],
                          int(st.screen_intervals), memo)
    done = memo.setdefault(("finished", TimeGrid.key(tf_h)), [])
    prim = primary_row(seed_in.primary)
    if prim["found"] and not any(d[0] == seed and d[1] == "primary" for d in done):
        done.append((seed, "primary", np.array([prim["mid_x"], prim["mid_y"], prim["mid_z"]], float)))
    anchors = [(name if s == seed else f"seed {s} {name}", m) for s, name, m in done]
    lab, queues, held = screen_plan([c.coarse for c, _ in cands], [] if only else anchors, st.corridor_km)
    if only is not None:
        queues, held = [[0]] if cands else [], {}
    by = {i: held[int(lab[i])] for i in range(len(cands)) if int(lab[i]) in held}
    fine: dict[int, tuple[Any, float, int]] = {}
    for q in queues:
        for i in q:
            fine[i] = _finish_one(setup, job, cands[i][0], seed_in, memo, st.screen_finish)
            if is_found(fine[i][0]):  # the corridor is known by its coarse and its finished mid-arc point
                done += [(seed, cands[i][0].name, mid_arc(s.r)) for s in (cands[i][0].coarse, fine[i][0])]
                by.update({j: cands[i][0].name for j in q})
                break
    rows, sols = [], {}
    for i, (c, make_s) in enumerate(cands):
        p1 = None if c.w.init == "line" else c.w.p1_km
        if i in fine:
            sol, fin_s, src = fine[i]
            row = candidate_row(sol, mission, seed, c.name, p1, make_s + c.coarse_s + fin_s)
            sols[c.name] = sol
        else:
            fin_s, src = 0.0, c.shared_from
            row = screened_row(candidate_row(c.coarse, mission, seed, c.name, p1, make_s + c.coarse_s))
        row["shared_from_seed"] = src
        rows.append({**row, **screen_columns(c, int(lab[i]), by.get(i, ""), fin_s)})
    return rows, sols
