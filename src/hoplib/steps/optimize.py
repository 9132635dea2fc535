"""File steps of rule optimize: the per-(mission, seed) job runs warm start, sweep and selection in turn
(:func:`run_chain`; :func:`run_mission` for the seeds of one mission in one process).

Each step reads its inputs, calls the numerical library, and writes its outputs with :mod:`hoplib.io`
(atomic Parquet, units and run metadata in the schema).  No numerics live here beyond bookkeeping
(clearance of cruise nodes, Delta-V from masses, aggregation).

Units: km, s, kg; thrust kN (= kg km/s^2); the catalog also reports m/s for Delta-V, as the paper does.

File layout (see ``workflow/rules``)::

    resources/<shape>.tab                         shape model (search path or PDS download, sha256)
    resources/gravity_grid.parquet                gravity interpolant
    results/warmstart/{mission}/seed{seed}.parquet     warm-start reference (per node)
    results/sweep/{mission}/seed{seed}/tf{tf}.parquet  one SCP trajectory per flight time
    results/pareto/{mission}/seed{seed}.parquet        the (t_f, m_f) front with the utopia selection
    results/selected/{mission}/seed{seed}.parquet      the selected trajectory
    results/catalog.parquet, results/sweep_points.parquet
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hoplib.config import (
    BodyParams,
    SCPSettings,
    SelectionSettings,
    Spacecraft,
    WarmStartSettings,
    config_hash,
)
from hoplib.io import TRAJECTORY_UNITS, copy_file, read_parquet, write_parquet
from hoplib.mission.inputs import load_gravity, mission_from_sites
from hoplib.mission.solve import WarmStartInputs, compute_sweep, compute_warmstart
from hoplib.steps.trajectory import write_trajectory
from hoplib.warmstart import read_warmstart

__all__ = ["WARMSTART_UNITS", "MissionJob", "warmstart_frame", "run_warmstart", "SolveShare", "run_sweep",
           "FRONT_UNITS", "front_table", "run_selection", "ChainFiles", "ChainSettings", "run_chain",
           "run_mission"]

log = logging.getLogger("hoplib.campaign")


# ---------------------------------------------------------------------------------------- warm start
#: the warm-start reference table: time and state with the trajectory table's units, and its clearance
WARMSTART_UNITS = {**{k: TRAJECTORY_UNITS[k] for k in ("t", "x", "y", "z", "vx", "vy", "vz")},
                   "clearance": "km"}


@dataclass(frozen=True)
class MissionJob:
    """The inputs every per-(mission, seed) step shares: the shape model file, the gravity grid file (None:
    no grid; exact gravity), the workflow mission slice ``{id, origin, target, sites_km}`` (a record of the
    mission), the seed and the spacecraft and body settings (config ``spacecraft`` / ``body``: kg, kN, s;
    rad/s, kg/m^3, km^3/s^2, km)."""

    shape_path: str | os.PathLike
    grid_path: str | os.PathLike | None
    mission: Mapping[str, Any]
    seed: int
    spacecraft: Spacecraft
    body: BodyParams
    clearance_path: str | os.PathLike | None = None
    audit_path: str | os.PathLike | None = None

    @property
    def paths(self) -> dict:
        """The plate-model and grid files for :func:`hoplib.mission.setup.load_models`."""
        return {"shape": self.shape_path, "clearance": self.clearance_path, "audit": self.audit_path,
                "grid": self.grid_path}


def warmstart_frame(ws: Any, tf_s: float, clearance_km: np.ndarray) -> pd.DataFrame:
    """Per-node table of a warm start's reference over ``tf_s`` s (columns and units: WARMSTART_UNITS)."""
    t = np.linspace(0.0, tf_s, len(ws.r))
    cols = {"t": t}
    for name, arr in (("", ws.r), ("v", ws.v)):
        cols.update({f"{name}{c}": arr[:, i] for i, c in enumerate("xyz")})
    cols["clearance"] = clearance_km
    return pd.DataFrame(cols)


def run_warmstart(
    job: MissionJob,
    tf_h: float,
    warmstart: WarmStartSettings,
    gravity_source: str,
    out: str | os.PathLike,
    init: str = "bo",
    share: SolveShare | None = None,
) -> dict:
    """Warm start (``init``: "bo" or "line") of one (mission, seed) at flight time ``tf_h`` (h) on the
    ``gravity_source`` gravity ("grid" | "exact"); writes the reference nodes and its diagnostics
    (P1 km, J_BO, penetration km, clears, wall s) to ``out``.  Returns the metadata.  share: the shape,
    gravity and mission loaded by an earlier seed of the mission in this process (:class:`SolveShare`)."""
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import signed_clearance

    mission, seed, spacecraft, body = job.mission, job.seed, job.spacecraft, job.body
    key = (str(job.shape_path), str(job.grid_path), gravity_source, float(body.density_kg_m3),
           config_hash([dict(mission), dataclasses.asdict(body)]))
    if share is None or key not in share.warm_inputs:
        shape = load_shape(job.shape_path)
        gravity, gdesc = load_gravity(gravity_source, shape, float(body.density_kg_m3), job.grid_path)
        loaded = (shape, gravity, gdesc, mission_from_sites(shape, mission, body))
        if share is not None:
            share.warm_inputs[key] = loaded
    else:
        loaded = share.warm_inputs[key]
    shape, gravity, gdesc, ms = loaded
    log.info("gravity: %s", gdesc)
    ws = compute_warmstart(shape, gravity, ms, seed, init, tf_h, WarmStartInputs(warmstart, spacecraft, body))
    tf_s = float(tf_h) * 3600.0
    df = warmstart_frame(ws, tf_s, signed_clearance(shape, ws.r))
    meta = {
        "mission": ms.id,
        "pair": ms.pair,
        "seed": int(seed),
        "init": ws.init,
        "tf_s": tf_s,
        "tf_h": float(tf_h),
        "p1_km": ws.p1_km,
        "j_bo": ws.j_bo,
        "max_penetration_km": ws.max_penetration_km,
        "clears": ws.clears,
        "min_clearance_km": ws.min_clearance_km,
        "wall_s": ws.wall_s,
        "n_trials": ws.n_trials,
        "accel_unit": ws.accel_unit,
        "terms": ws.terms,
        "trials": ws.trials,
        "gravity": gdesc,
        "config_hash": config_hash(
            [dict(mission), *map(dataclasses.asdict, (warmstart, spacecraft, body)), tf_h, gravity_source,
             init]
        ),
    }
    write_parquet(df, out, meta, WARMSTART_UNITS)
    return meta


# --------------------------------------------------------------------------------------------- sweep
@dataclass
class SolveShare:
    """What the chains of one mission share inside one process (rule optimize runs all the seeds of a
    mission): the warm start's shape and gravity and the loaded :class:`hoplib.mission.setup.HopSetup` per
    (files, config), and the sweep per warm start (:meth:`hoplib.warmstart.WarmStart.start_key`,
    flight-time grid, config).

    GPSampler puts the BO control point on the same corner of the search box for most seeds of a mission
    (:func:`hoplib.warmstart.snap_to_box`), so most seeds of a mission start the SCP from the same
    reference; their sweep is solved once and written for each seed with its own seed label.  The key is
    the exact control point, so a shared sweep is bit-identical to the one the seed would get alone (a
    ``seeds_only`` rerun)."""

    setups: dict = field(default_factory=dict)
    sweeps: dict = field(default_factory=dict)  # key -> (seed that solved it, [HopSolution])
    warm_inputs: dict = field(default_factory=dict)  # (files, config) -> (shape, gravity, its text, Mission)


def _job_timing(sols: list, timing: Mapping[str, float] | None, **measured: float) -> dict:
    """Timing of a sweep job (s): start-up, imports, loading and sweep as measured, plus the solver and
    iteration totals and the first iteration's extra over the median (one-time set-up, JIT/cache loads)."""
    solve_s = float(sum(rec.get("solve_s", 0.0) or 0.0 for s in sols for rec in (s.log or [])))
    iter_s = float(sum(rec.get("total_s", 0.0) or 0.0 for s in sols for rec in (s.log or [])))
    # first SCP iteration of the job beyond the median iteration: one-time set-up and JIT/cache loads
    first = [float(r.get("total_s", 0.0) or 0.0) for r in (sols[0].log or [])] if sols else []
    first_extra_s = first[0] - float(np.median(first[1:])) if len(first) > 1 else float("nan")
    return {
        "startup_s": float((timing or {}).get("startup_s", float("nan"))),
        "import_s": measured["import_s"],
        "load_s": measured["load_s"],
        "first_iteration_extra_s": first_extra_s,
        "sweep_s": measured["sweep_s"],
        "solver_s": solve_s,
        "iter_s": iter_s,
        "n_solves": len(sols),
    }


def _write_sweep(sols: list, job: MissionJob, ms: Any, shape: Any, outputs: Sequence, glide_radius_km: float,
                 extra: Mapping) -> list:
    """One trajectory file per sweep solve (``outputs`` in t_f order; cruise nodes outside the glide radius,
    km) with ``extra`` metadata; the metas."""
    metas = []
    for sol, out in zip(sols, outputs, strict=True):
        meta = write_trajectory(sol, out, ms, job.spacecraft, shape, glide_radius_km, extra)
        log.info(
            "%s seed %d tf %.2f h: fuel %.4f kg, %d iterations, %s, min cruise clearance %.1f m",
            ms.id, job.seed, meta["tf_h"], meta["fuel_kg"], meta["iterations"], meta["status"],
            1000 * meta["min_clearance_km"],
        )
        metas.append(meta)
    return metas


def run_sweep(
    job: MissionJob,
    warmstart_path: str | os.PathLike,
    tf_grid_h: Sequence[float],
    scp: SCPSettings,
    outputs: Sequence[str | os.PathLike],
    timing: Mapping[str, float] | None = None,
    share: SolveShare | None = None,
) -> list[dict]:
    """SCP t_f sweep of one (mission, seed) from its warm start; one trajectory file per flight time.

    share: set-ups and sweeps of the same mission already done in this process (:class:`SolveShare`); a
    sweep from the same warm start is not solved again (``sweep_shared_from_seed`` in the files'
    metadata names the seed that solved it; ``n_solves`` 0 in the job timing).

    outputs[i] receives the solve at ``tf_grid_h[i]`` (h).  Each file's metadata carries the solve record
    (fuel, iterations, status, Delta-V, clearance, iteration log), the config hash and the job timing
    (start-up, load, library solve time; ``timing`` gives the process start-up), from which the
    workflow's overhead is measured.
    """
    from hoplib.mission.setup import load_setup

    if len(outputs) != len(tf_grid_h):
        raise ValueError(f"{len(outputs)} output files for {len(tf_grid_h)} flight times")
    mission, seed, spacecraft, body = job.mission, job.seed, job.spacecraft, job.body
    t_imp = time.perf_counter()
    import hoplib.mission.sweep  # noqa: F401  (solver stack: timed apart from the sweep itself)

    import_s = time.perf_counter() - t_imp
    share = share if share is not None else SolveShare()
    t_load = time.perf_counter()
    setup_key = (tuple(sorted((k, str(v)) for k, v in job.paths.items())),
                 config_hash([dict(mission), dataclasses.asdict(scp), dataclasses.asdict(body)]))
    if setup_key not in share.setups:
        share.setups[setup_key] = load_setup(job.paths, mission, scp, body)
    setup = share.setups[setup_key]
    ms, gdesc = setup.mission, setup.gravity_desc
    ws = read_warmstart(warmstart_path)
    load_s = time.perf_counter() - t_load
    log.info("%s seed %d: loaded shape, %s, warm start (%s) in %.2f s", ms.id, seed, gdesc, ws.init, load_s)

    chash = config_hash([dict(mission), list(tf_grid_h), *map(dataclasses.asdict, (scp, spacecraft, body))])
    sweep_key = (setup_key, chash, ws.start_key())
    t_sweep = time.perf_counter()
    shared_from = None
    if sweep_key in share.sweeps:
        shared_from, base = share.sweeps[sweep_key]
        sols = [replace(s, seed=int(seed)) for s in base]
        log.info("%s seed %d: warm start %s equals seed %d's: its sweep is reused", ms.id, seed,
                 ws.start_key()[1:], shared_from)
    else:
        sols = compute_sweep(setup, ws, tf_grid_h, scp, spacecraft, body, seed)
        share.sweeps[sweep_key] = (int(seed), sols)
    sweep_s = time.perf_counter() - t_sweep
    jt = _job_timing([] if shared_from is not None else sols, timing, import_s=import_s, load_s=load_s,
                     sweep_s=sweep_s)
    extra = {
        "sweep_shared_from_seed": shared_from,
        "gravity": gdesc,
        "config_hash": chash,
        "job_timing": jt,
        "warmstart": {"init": ws.init, "p1_km": ws.p1_km, "clears": ws.clears},
        "clearance_shape": Path(job.clearance_path or job.shape_path).name
        if setup.formulation == "safe" else Path(job.shape_path).name,
        "audit_shape": Path(job.audit_path or job.shape_path).name,
    }
    metas = _write_sweep(sols, job, ms, setup.models.clearance, outputs, float(scp.glide_radius_km), extra)
    log.info(
        "%s seed %d: sweep %.1f s (solver %.1f s), job start-up %.1f s, load %.1f s",
        ms.id, seed, sweep_s, jt["solver_s"], jt["startup_s"], load_s,
    )
    return metas


# ----------------------------------------------------------------------------------------- selection
FRONT_UNITS = {
    "mission": "",
    "pair": "",
    "seed": "",
    "tf_h": "h",
    "fuel_kg": "kg",
    "m_final_kg": "kg",
    "iterations": "1",
    "converged": "",
    "status": "",
    "min_clearance_km": "km",
    "dv_scp_ms": "m/s",
    "dv_bal_ms": "m/s",
    "delta_pct": "%",
    "d_km": "km",
    "selected": "",
    "utopia_d": "1",
    "sweep_s": "s",
    "solver_s": "s",
    "formulation": "",
}


_FRONT_FROM_META = ("mission", "pair", "seed", "tf_h", "fuel_kg", "m_final_kg", "iterations", "converged",
                    "status", "min_clearance_km", "dv_scp_ms", "dv_bal_ms", "delta_pct", "d_km")


def front_table(sweep_files: Sequence[str | os.PathLike]) -> tuple[pd.DataFrame, list[dict]]:
    """The (t_f, m_f) front of one sweep from its trajectory files' metadata: (table with the
    :data:`FRONT_UNITS` columns but ``selected`` / ``utopia_d``, the metadata of each file)."""
    rows, metas = [], []
    for f in sweep_files:
        _, md = read_parquet(f)
        metas.append(md)
        row = {k: md[k] for k in _FRONT_FROM_META}
        row["formulation"] = str(md.get("formulation", ""))
        row["sweep_s"] = md.get("job_timing", {}).get("sweep_s", float("nan"))
        row["solver_s"] = float(sum(r.get("solve_s", 0.0) or 0.0 for r in md.get("log", [])))
        rows.append(row)
    front = pd.DataFrame(rows)
    front["seed"] = front["seed"].astype("int64")
    return front, metas


def run_selection(
    sweep_files: Sequence[str | os.PathLike],
    spacecraft: Spacecraft,
    method: str,
    front_out: str | os.PathLike,
    selected_out: str | os.PathLike,
    job_timing: dict[str, float] | None = None,
) -> dict:
    """Utopia-point selection (:func:`hoplib.mission.selection.select_utopia`, paper Eq. utopia) over one
    (mission, seed) sweep: writes the front with a ``selected`` flag and a copy of the selected trajectory
    (with its metadata).  spacecraft: masses kg.  Returns the selected file's metadata.

    job_timing: the timing (s) of the job this selection is a step of; ``select_s`` (this selection up to
    its writes) is set in it, in place, and the dict is stored in the front's metadata (``job_timing``)."""
    from hoplib.mission.selection import select_utopia

    t0 = time.perf_counter()
    if method != "utopia":
        raise ValueError(f"selection.method {method!r} is not supported (only 'utopia')")
    front, metas = front_table(sweep_files)
    pick = select_utopia(front["tf_h"].to_numpy(), front["m_final_kg"].to_numpy(),
                         front["converged"].to_numpy(bool), float(spacecraft.m_wet_kg),
                         float(spacecraft.m_dry_kg))
    if pick.none_converged:
        log.warning("no converged sweep point: selecting among all points (flagged converged=False)")
    front["utopia_d"] = pick.distances
    k = pick.index
    front["selected"] = np.arange(len(front)) == k
    sel = metas[k]
    log.info("%s seed %s: selected t_f = %.2f h (fuel %.4f kg, %s)", sel["mission"], sel["seed"], sel["tf_h"],
             sel["fuel_kg"], sel["status"])
    timing = job_timing if job_timing is not None else {}
    timing["select_s"] = time.perf_counter() - t0
    write_parquet(
        front,
        front_out,
        {
            "mission": sel["mission"],
            "seed": sel["seed"],
            "selected_tf_h": sel["tf_h"],
            "selected_index": k,
            "method": method,
            "source": str(sweep_files[k]),
            "job_timing": dict(timing),
        },
        FRONT_UNITS,
    )
    copy_file(sweep_files[k], selected_out)
    return sel


# ----------------------------------------------------------------------------------------- the chain
@dataclass(frozen=True)
class ChainFiles:
    """The files of one (mission, seed) chain: the warm start (written by the chain, or read when the chain
    is given one), one trajectory per flight time (t_f order), the front and the selected trajectory."""

    warmstart: str | os.PathLike
    sweep: Sequence[str | os.PathLike]
    front: str | os.PathLike
    selected: str | os.PathLike


@dataclass(frozen=True)
class ChainSettings:
    """The settings of one chain: ``warmstart`` (config ``warmstart``; None when the chain reads its warm
    start), ``scp`` (config ``scp``) and ``selection`` (config ``selection``)."""

    warmstart: WarmStartSettings | None
    scp: SCPSettings
    selection: SelectionSettings


_SWEEP_TIMING = ("import_s", "load_s", "sweep_s", "first_iteration_extra_s", "iter_s", "solver_s", "n_solves")


def run_chain(
    job: MissionJob,
    files: ChainFiles,
    tf_grid_h: Sequence[float],
    settings: ChainSettings,
    timing: Mapping[str, float] | None = None,
    warm_start: bool = True,
    share: SolveShare | None = None,
) -> dict[str, float]:
    """Warm start, t_f sweep and utopia selection of one (mission, seed) in one process, to the same files
    (and numbers) as :func:`run_warmstart`, :func:`run_sweep` and :func:`run_selection` one after the other.

    settings: the warm-start, SCP and selection settings (:class:`ChainSettings`).  warm_start: True
    computes the BO warm start at ``tf_grid_h[0]`` h on ``scp.gravity_source`` gravity into
    ``files.warmstart``; False reads the one there (a sweep in another formulation from the same warm start).
    share: what earlier chains of the same mission in this process solved (:class:`SolveShare`).
    timing: ``startup_s``, the process start-up (:func:`script_session`).  Returns the job timing (s): the
    steps ``startup_s``, ``warmstart_s`` (nan when read), ``sweep_step_s``, ``select_s``; within them the
    library's warm start ``bo_s`` and the sweep's :func:`run_sweep` timing (``sweep_s`` the library's sweep);
    logged, and stored in the front's metadata (``job_timing``).
    """
    jt: dict[str, float] = {"startup_s": float((timing or {}).get("startup_s", float("nan"))),
                            "warmstart_s": float("nan"), "bo_s": float("nan")}
    t0 = time.perf_counter()
    if warm_start:
        if settings.warmstart is None:
            raise ValueError("a chain that computes its warm start needs the warm-start settings")
        ws_meta = run_warmstart(job, tf_grid_h[0], settings.warmstart, settings.scp.gravity_source,
                                files.warmstart, init="bo", share=share)
        jt.update(warmstart_s=time.perf_counter() - t0, bo_s=float(ws_meta["wall_s"]))
    t1 = time.perf_counter()
    metas = run_sweep(job, files.warmstart, tf_grid_h, settings.scp, list(files.sweep), timing, share)
    jt["sweep_step_s"] = time.perf_counter() - t1
    jt.update({k: float(metas[0]["job_timing"][k]) for k in _SWEEP_TIMING})
    run_selection(list(files.sweep), job.spacecraft, settings.selection.method, files.front,
                  files.selected, jt)
    ws = (f"warm start {jt['warmstart_s']:.2f} s (BO {jt['bo_s']:.2f} s)" if warm_start
          else f"warm start read from {files.warmstart}")
    log.info("%s seed %d job timing: start-up %.2f s, %s, sweep %.2f s (library sweep %.2f s), select %.3f s",
             job.mission["id"], job.seed, jt["startup_s"], ws, jt["sweep_step_s"], jt["sweep_s"],
             jt["select_s"])
    return jt


def run_mission(
    job: MissionJob,
    files: Mapping[int, ChainFiles],
    tf_grid_h: Sequence[float],
    settings: ChainSettings,
    timing: Mapping[str, float] | None = None,
    warm_start: bool = True,
) -> dict[int, dict[str, float]]:
    """The chains (:func:`run_chain`) of one mission for the seeds of ``files`` (seed -> its files), in seed
    order, in one process: the set-up is loaded once and seeds whose warm starts agree share one sweep
    (:class:`SolveShare`).  The process start-up (``timing``) is counted in the first seed's job timing.
    Returns the job timing (s) per seed."""
    share = SolveShare()
    out: dict[int, dict[str, float]] = {}
    for i, seed in enumerate(sorted(files)):
        t = timing if i == 0 else {"startup_s": 0.0}
        out[seed] = run_chain(replace(job, seed=int(seed)), files[seed], tf_grid_h, settings, t, warm_start,
                              share)
    n_solved = len(share.sweeps)
    log.info("%s: %d seeds, %d distinct warm starts swept", job.mission["id"], len(files), n_solved)
    return out
