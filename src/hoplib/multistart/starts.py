"""The warm starts of the multi-start portfolio and their solves at a seed's selected flight time t*.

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
Units: km, h, kg.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.stats import qmc

from hoplib.config import WarmStartSettings
from hoplib.mission.solve import WarmStartInputs, compute_warmstart, solve_single
from hoplib.mission.timegrid import TimeGrid
from hoplib.multistart.rows import candidate_row
from hoplib.multistart.screen import run_screened
from hoplib.multistart.settings import PortfolioSettings
from hoplib.warmstart import WarmStartLeg, resample_path, snap_to_box

__all__ = ["SeedStarts", "PathStart", "distinct_minima", "reverse_start", "sobol_points", "run_candidates",
           "rebuild_solution", "reverse_mission"]


@dataclasses.dataclass(frozen=True)
class SeedStarts:
    """What one (mission, seed) brings to its candidates: primary, the seed's selected trajectory
    (:class:`hoplib.io.Trajectory`); ws, its BO warm start (:class:`hoplib.warmstart.WarmStart`, at the
    first grid time); trials, its BO history (n, 4): P1x, P1y, P1z km, J; reverse_hop, the reverse
    mission's selected hop of this seed (:class:`hoplib.io.Trajectory`; None: no ``reverse`` candidate)."""

    primary: Any
    ws: Any
    trials: np.ndarray
    reverse_hop: Any

    @property
    def seed(self) -> int:
        return int(self.primary.meta["seed"])

    @property
    def tf_h(self) -> float:
        return float(self.primary.meta["tf_h"])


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
        return (self.init, hashlib.sha1(np.ascontiguousarray(self.r, float).tobytes()).hexdigest())

    def reference(self, n_nodes: int) -> tuple[np.ndarray, None]:
        """r (n_nodes,3) km (:func:`hoplib.warmstart.resample_path`, as the tour's
        :class:`hoplib.tour.chain.TrajectoryReference`); v None (the SCP's finite differences)."""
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
    if k == 0:
        return np.zeros((0, 3))
    pts = qmc.scale(qmc.Sobol(3, scramble=True, seed=int(seed)).random(int(n_points)), [-box_km] * 3,
                    [box_km] * 3)
    J = np.array([float(cost(p)) for p in pts])
    T = np.column_stack([pts, J])
    best = pts[int(np.argmin(J))]
    return np.vstack([best, distinct_minima(T, k - 1, min_separation_km)])


def _starts(setup: Any, job: Any, seed_in: SeedStarts, st: PortfolioSettings,
            warmstart: WarmStartSettings) -> list[tuple[str, Any]]:
    """(candidate name, function making its warm start) of every candidate of ``st``, in order."""
    box = float(warmstart.control_box_km)
    sc, body = job.spacecraft, job.body
    seed, tf_h, ws = seed_in.seed, seed_in.tf_h, seed_in.ws
    sections = WarmStartInputs(warmstart, sc, body)
    starts: list[tuple[str, Any]] = []
    if "line" in st.candidates:
        starts.append(("line", lambda: compute_warmstart(
            setup.shape, setup.models.gravity, setup.coarse_mission, seed, "line", tf_h, sections)))
    if "bo_at_selected" in st.candidates:
        starts.append(("bo_at_selected", lambda: compute_warmstart(
            setup.shape, setup.models.gravity, setup.coarse_mission, seed, "bo", tf_h, sections)))
    if "gp_minima" in st.candidates:
        for j, p1 in enumerate(distinct_minima(seed_in.trials, st.gp_minima, st.min_separation_km)):
            starts.append((f"gp_minimum_{j + 1}", lambda p1=p1: dataclasses.replace(
                ws, p1_km=snap_to_box(p1, box), tf_s=tf_h * 3600.0, init="bo")))
    if "reverse" in st.candidates and seed_in.reverse_hop is not None:
        starts.append(("reverse", lambda: reverse_start(seed_in.reverse_hop, setup.mission.origin.position,
                                                        setup.mission.target.position, tf_h)))
    if "sobol" in st.candidates and st.sobol_minima > 0:
        cm = setup.coarse_mission
        leg = WarmStartLeg(cm.origin.position, cm.target.position, tf_h * 3600.0, float(body.omega_rad_s))
        cost = leg.cost(setup.models.gravity, setup.shape, warmstart, sc)
        for j, p1 in enumerate(sobol_points(cost, box, seed, st.sobol_points, st.sobol_minima,
                                            st.min_separation_km)):
            starts.append((f"sobol_{j + 1}", lambda p1=p1: dataclasses.replace(
                ws, p1_km=snap_to_box(p1, box), tf_s=tf_h * 3600.0, init="bo")))
    return starts


def run_candidates(setup: Any, job: Any, seed_in: SeedStarts, st: PortfolioSettings,
                   warmstart: WarmStartSettings, memo: dict | None = None, only: str | None = None,
                   solutions: dict | None = None) -> list[dict]:
    """Rows (:data:`hoplib.multistart.rows.RUN_UNITS`) of every candidate of ``st`` for one (mission,
    seed).

    setup: :class:`hoplib.mission.setup.HopSetup`; job: :class:`hoplib.studies.job.StudyJob` (its settings);
    warmstart: the warm-start settings (config ``warmstart``).
    memo: solves of earlier seeds of the same mission in this process, by (warm-start key, t_f key); a
    candidate whose start another seed already solved reuses that solve (``shared_from_seed`` names the
    seed; ``wall_s`` is then this seed's own cost, its BO only).  The ``reverse`` candidate runs only when
    ``seed_in.reverse_hop`` is given.  only: solve just the candidate of that name (e.g. ``sobol_2``; the
    others are not started); solutions: filled with candidate name -> its ``HopSolution`` when given.
    With ``st.screen_intervals`` the candidates are screened at that coarse N first
    (:func:`hoplib.multistart.screen.run_screened`: rows also of
    :data:`hoplib.multistart.screen.SCREEN_UNITS`, a screened candidate's row of status ``screened`` and no
    solution)."""
    memo = {} if memo is None else memo
    if st.screen_intervals is not None:
        rows, sols = run_screened(setup, job, seed_in, _starts(setup, job, seed_in, st, warmstart), st, memo,
                                  only)
        if solutions is not None:
            solutions.update(sols)
        return rows
    scp, sc, body = job.scp, job.spacecraft, job.body
    seed, tf_h, mid = seed_in.seed, seed_in.tf_h, setup.mission.id
    rows: list[dict] = []
    for name, make in _starts(setup, job, seed_in, st, warmstart):
        if only is not None and name != only:
            continue
        t0 = time.perf_counter()
        w = make()
        key = (w.start_key(), TimeGrid.key(tf_h))
        src = memo.get(key)
        if src is None:
            sol = solve_single(setup, w, tf_h, scp, sc, body, seed)
            memo[key] = (seed, sol)
        else:
            sol = src[1]
        row = candidate_row(sol, mid, seed, name, None if w.init == "line" else w.p1_km,
                            time.perf_counter() - t0)
        row["shared_from_seed"] = -1 if src is None else int(src[0])
        rows.append(row)
        if solutions is not None:
            solutions[name] = sol
    return rows


def rebuild_solution(setup: Any, job: Any, row: Mapping[str, Any], seed_in: SeedStarts, st: PortfolioSettings,
                     warmstart: WarmStartSettings) -> Any:
    """The ``HopSolution`` of one portfolio row (:data:`hoplib.multistart.rows.RUN_UNITS`), solved again
    from the same start (the solves are deterministic).  Arguments as :func:`run_candidates` for the row's
    seed; st: the portfolio settings that produced the row.  ValueError when the candidate is not one of
    them or the solve does not give the row's fuel (to 1e-9 kg): the run file and the config disagree."""
    name = str(row["candidate"])
    sols: dict = {}
    run_candidates(setup, job, seed_in, st, warmstart, {}, only=name, solutions=sols)
    where = f"{row['mission']} seed {int(row['seed'])} candidate {name}"
    if name not in sols:
        raise ValueError(f"{where}: not a candidate of portfolio.candidates {list(st.candidates)}")
    sol = sols[name]
    if not abs(sol.fuel_kg - float(row["fuel_kg"])) <= 1e-9:
        raise ValueError(f"{where}: solved again it takes {sol.fuel_kg:.9f} kg, the run file says "
                         f"{float(row['fuel_kg']):.9f} kg (was the file written with another config?)")
    return sol


def reverse_mission(missions: Mapping[str, Sequence[str]], mission_id: str) -> str | None:
    """The id of the mission that flies ``mission_id``'s two sites the other way round (config
    ``missions``: id -> [origin, target]), or None when the config has none."""
    a, b = missions[mission_id]
    return next((m for m, (o, t) in missions.items() if (o, t) == (b, a) and m != mission_id), None)
