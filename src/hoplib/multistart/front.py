"""The mission's multi-start front and its best-of-portfolio hop.

The front is, at each grid t_f, the cheapest found hop of any corridor (its envelope); the selection
``utopia`` applies the paper's rule (eq. utopia) to it, as the catalog does to one seed's sweep.
``selected_tf`` keeps the portfolio's own rule, the cheapest found hop at the seeds' selected t* (the
catalog's flight time), over the candidates and every corridor-sweep row that lands at a t*
(:func:`at_selected_times`).  With ``repair_rounds`` the front is mended from its neighbours
(:func:`repair_front`).  At one t_f a seed's selected hop (``primary``) wins ties within
:data:`hoplib.multistart.rows.TIE_KG`.  Units: km, h, kg.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from hoplib.mission.selection import utopia_distances
from hoplib.mission.sweep import chain_solves
from hoplib.mission.timegrid import TimeGrid
from hoplib.multistart.rows import ENVELOPE_UNITS, PORTFOLIO_UNITS, TIE_KG, candidate_row

__all__ = ["best_of_portfolio", "repair_front", "envelope", "at_selected_times", "utopia_best"]


def _tie_key(rows: Any) -> Any:
    """Fuel (kg) with a seed's selected hop ahead by :data:`TIE_KG`: the key every front rule ranks by."""
    return rows["fuel_kg"] - np.where(rows["candidate"] == "primary", TIE_KG, 0.0)


def best_of_portfolio(df: Any, corr: Any) -> Any:
    """One row per mission (:data:`PORTFOLIO_UNITS`): its cheapest found candidate, a primary winning
    ties within :data:`TIE_KG` (else the cheapest primary, ``converged`` False and corridor -1),
    beside the paper-protocol catalog's fuel (the mean over seeds of the primary hops) and the saving."""
    out = []
    for m, g in df.groupby("mission", sort=True):
        prim = g[g["candidate"] == "primary"]
        found = g[g["found"]]
        pool = found if len(found) else prim
        best = pool.loc[_tie_key(pool).idxmin()]
        cat = float(prim["fuel_kg"].mean())
        out.append({"mission": m, "fuel_kg": float(best["fuel_kg"]), "tf_h": float(best["tf_h"]),
                    "converged": bool(len(found) > 0), "corridor": int(best["corridor"]),
                    "seed": int(best["seed"]), "candidate": str(best["candidate"]),
                    "min_clearance_km": float(best["audit_cruise_km"]),
                    "n_corridors": int((corr["mission"] == m).sum()), "catalog_fuel_kg": cat,
                    "saving_kg": cat - float(best["fuel_kg"]), "formulation": str(best["formulation"])})
    return pd.DataFrame(out, columns=list(PORTFOLIO_UNITS))


def _front(pool: list, grid: TimeGrid) -> dict[float, tuple[float, dict, Any]]:
    """Per grid t_f, (tie key, row, solution) of the cheapest found hop of ``pool``; a hop displaces one
    before it only when cheaper by more than :data:`TIE_KG` (solver noise does not move the front)."""
    front: dict[float, tuple[float, dict, Any]] = {}
    for row, sol in pool:
        t = grid.match(float(row["tf_h"]))
        if not row["found"] or t is None:
            continue
        key = float(row["fuel_kg"]) - (TIE_KG if row["candidate"] == "primary" else 0.0)
        if t not in front or key < front[t][0] - TIE_KG:
            front[t] = (key, row, sol)
    return front


def repair_front(setup: Any, job: Any, pool: list, done: set, tf_grid_h: Sequence[float],
                 rounds: int) -> tuple[list[dict], int]:
    """Rows (:data:`hoplib.multistart.rows.SWEEP_UNITS`, candidate ``front_repair``) that mend a mission's
    multi-start front from its neighbours: in each round, the front (per grid t_f the cheapest found hop of
    ``pool``, a seed's selected hop winning ties within :data:`TIE_KG`, as :func:`envelope`; a hop displaces
    one before it in ``pool`` only when cheaper by more than TIE_KG, so that solver noise starts no new
    round) is taken, and every front hop is solved again at the next shorter and the next longer grid time,
    time-rescaled (:func:`hoplib.mission.sweep.chain_solves`) and audited as every solve.  A chained sweep
    carries one hop to the next time and then goes on from whatever that solve found, so where it fell into a
    dearer basin the front's better hop beside it was never carried over; this does.

    pool: (row, solution) of every hop of the mission (solution: a ``HopSolution`` or a trajectory, None when
    not in memory: not a source); it gains the new rows.  done: (id of a solution, t_f key
    :meth:`hoplib.mission.timegrid.TimeGrid.key`) pairs already solved (by a chain or an earlier round): not
    solved again.  A round with nothing left to solve ends the repair.  Returns (rows, rounds run)."""
    scp, sc, body = job.scp, job.spacecraft, job.body
    grid = TimeGrid.of(tf_grid_h)
    g = list(grid)
    rows: list[dict] = []
    ran = 0
    for _ in range(int(rounds)):
        front = _front(pool, grid)
        work = [(t, g[j], *front[g[j]][1:]) for i, t in enumerate(g) for j in (i - 1, i + 1)
                if 0 <= j < len(g) and g[j] in front and front[g[j]][2] is not None
                and (id(front[g[j]][2]), TimeGrid.key(t)) not in done]
        if not work:
            break
        ran += 1
        for t, t_src, src_row, src in work:
            done.add((id(src), TimeGrid.key(t)))
            t0 = time.perf_counter()
            seed = int(src_row["seed"])
            problem = setup.problem(t, int(scp.n_intervals), sc, float(body.omega_rad_s), seed)
            (s,) = chain_solves(problem, [t], setup.models, scp, "repair", last=src)
            row = candidate_row(s, setup.mission.id, seed, "front_repair", None,
                                time.perf_counter() - t0)
            row.update(corridor=int(src_row["corridor"]), start_candidate=str(src_row["candidate"]),
                       start_tf_h=t_src)
            rows.append(row)
            pool.append((row, s))
    return rows, ran


def envelope(pool: Any, m_wet_kg: float, m_dry_kg: float) -> Any:
    """Per mission and t_f, the cheapest found hop of ``pool`` (rows with
    :data:`hoplib.multistart.rows.SWEEP_UNITS` columns or ``RUN_UNITS`` plus ``corridor``): the mission's
    multi-start front (:data:`ENVELOPE_UNITS`), with the utopia distance of every point (paper eq. utopia,
    normalized over the mission's envelope) and ``selected`` at its minimum (first on ties).  At a t_f a
    seed's selected hop (``primary``) wins ties within :data:`TIE_KG`, as in the best-of-portfolio catalog.
    Masses kg."""
    f = pool[pool["found"]].copy()
    f["_key"] = _tie_key(f)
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
    """The rows of ``sweeps`` (:data:`hoplib.multistart.rows.SWEEP_UNITS`) at a flight time that one of
    their mission's seeds selected (a ``primary`` row of ``runs`` at that t_f, h): what the ``selected_tf``
    rule adds to the portfolio's candidates, since a corridor sweep, paper start or front repair that lands
    there is one more hop at the catalog's flight time."""
    prim = runs[runs["candidate"] == "primary"]
    sel = {(m, TimeGrid.key(t)) for m, t in zip(prim["mission"], prim["tf_h"], strict=True)}
    keep = [(m, TimeGrid.key(t)) in sel for m, t in zip(sweeps["mission"], sweeps["tf_h"], strict=True)]
    return sweeps[np.asarray(keep, bool)] if len(sweeps) else sweeps


def utopia_best(env: Any, best_at_selected: Any) -> Any:
    """The best-of-portfolio rows (:data:`PORTFOLIO_UNITS`) of the ``utopia`` selection: each mission's
    selected envelope point, beside the paper-protocol catalog's fuel and corridor count of
    ``best_at_selected`` (the ``selected_tf`` rows of the same missions)."""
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
