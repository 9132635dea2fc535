"""Closed-loop Monte Carlo of a nominal hop (paper Sec. IV-D): per selected hop, runs of the tracker
(:mod:`hoplib.dynamics.tracker`) on the design gravity and a paired subset on the exact polyhedral gravity,
their statistics per trajectory and over the catalog.  Units: km, s, kg; reported statistics in m and mm/s.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from hoplib.dynamics.tracker import (
    TrackerSettings,
    TrackingProblem,
    draw_dispersions,
    reference_from_solution,
    simulate,
    summarize,
)

__all__ = ["run_trajectory", "run_study", "aggregate", "MC_UNITS", "RUN_UNITS"]


def run_trajectory(sol, mission_id: str, seed: int, gravity, problem: TrackingProblem, surface=None,
                   exact_gravity=None, runs_out: list | None = None) -> dict:
    """Full Monte Carlo of one selected trajectory under ``problem`` (:class:`TrackingProblem`: omega
    rad/s, thrust_max kN, tracker ``settings``, glide radius km): ``settings.runs`` runs on ``gravity``
    and, if ``exact_gravity`` is given, the first ``settings.exact_gravity_runs`` runs re-flown on it with
    the identical draws.  Returns one row (dict) of statistics (m, mm/s), see :func:`summarize`;
    exact-subset columns are prefixed ``exact_`` and include the paired miss difference
    ``exact_dmiss_max_m`` = max_i |miss_exact_i - miss_grid_i|.  If ``runs_out`` is a list, one dict
    per run (mission, seed, run, miss_m, vterm_mms, min_clearance_m, sat_frac) is appended to it."""
    settings = problem.settings
    ref = reference_from_solution(sol)
    n = ref.n_intervals * settings.substeps
    dr0, xi = draw_dispersions(mission_id, seed, settings.runs, n, settings)
    out = simulate(ref, gravity, problem, dr0, xi, surface)
    row = {"mission": str(mission_id), "seed": int(seed), "tf_s": ref.tf_s}
    row.update(summarize(out))
    # the audit is exact below the threshold; above it the kernel returns a certified lower bound
    row["min_clearance_is_lower_bound"] = bool(row["min_clearance_m"] >= settings.audit_threshold_km * 1e3)
    if runs_out is not None:
        for i in range(settings.runs):
            runs_out.append({"mission": str(mission_id), "seed": int(seed), "run": i,
                             "miss_m": float(out["miss_m"][i]), "vterm_mms": float(out["vterm_mms"][i]),
                             "min_clearance_m": float(out["min_clearance_m"][i]),
                             "sat_frac": float(out["sat_frac"][i])})
    k = min(settings.exact_gravity_runs, settings.runs)
    if exact_gravity is not None and k > 0:
        ex = simulate(ref, exact_gravity, problem, dr0[:k], xi[:k], surface)
        row.update(summarize(ex, "exact_"))
        row["exact_dmiss_max_m"] = float(np.max(np.abs(ex["miss_m"] - out["miss_m"][:k])))
        row["exact_dclear_max_m"] = float(np.max(np.abs(ex["min_clearance_m"] - out["min_clearance_m"][:k])))
    return row


MC_UNITS = {
    "mission": "", "seed": "", "tf_s": "s", "runs": "1",
    "miss_mean_m": "m", "miss_p997_m": "m", "miss_max_m": "m",
    "vterm_mean_mms": "mm/s", "vterm_p997_mms": "mm/s", "vterm_max_mms": "mm/s",
    "min_clearance_m": "m (cruise, every integration step, every run)",
    "min_clearance_is_lower_bound": "", "sat_frac_mean": "1",
    "exact_runs": "1", "exact_miss_mean_m": "m", "exact_miss_p997_m": "m", "exact_miss_max_m": "m",
    "exact_vterm_mean_mms": "mm/s", "exact_vterm_p997_mms": "mm/s", "exact_vterm_max_mms": "mm/s",
    "exact_min_clearance_m": "m", "exact_sat_frac_mean": "1", "exact_dmiss_max_m": "m",
    "exact_dclear_max_m": "m", "nominal_min_clearance_m": "m (cruise nodes)", "wall_s": "s",
    "status": "", "error": "",
}


def _study_row(tr, gravity, exact_gravity, surface, problem: TrackingProblem, runs: list, log) -> dict:
    """One trajectory's Monte Carlo row (:func:`run_trajectory`) with its nominal clearance and wall time;
    a run that raises is a row with ``status`` "error" and the reason in ``error``."""
    import time

    from hoplib.studies import run_failure

    t0 = time.perf_counter()
    try:
        row = run_trajectory(tr, tr.mission_id, tr.seed, gravity, problem, surface, exact_gravity,
                             runs_out=runs)
    except Exception as exc:  # one failed trajectory is a row with its reason, not a lost job
        row = {"mission": tr.mission_id, "seed": tr.seed, "status": "error", "error": run_failure(exc)}
        if log is not None:
            log.error("MC %s seed %d failed: %s", tr.mission_id, tr.seed, row["error"])
    else:
        row.update(status="ok", error="")
    cl = np.asarray(tr.clearance)[np.asarray(tr.cruise, bool)]
    row["nominal_min_clearance_m"] = float(cl.min() * 1e3) if cl.size else float("nan")
    row["wall_s"] = time.perf_counter() - t0
    if log is not None and row["status"] == "ok":
        log.info("MC %s seed %d: miss mean %.3f m, p99.7 %.3f m, max %.3f m, vterm p99.7 %.2f mm/s, "
                 "min clearance %.1f m, %.1f s", row["mission"], row["seed"], row["miss_mean_m"],
                 row["miss_p997_m"], row["miss_max_m"], row["vterm_p997_mms"], row["min_clearance_m"],
                 row["wall_s"])
    return row


def run_study(trajectories, gravity, exact_gravity, surface, problem: TrackingProblem, exact_seeds=(0,),
              log=None):
    """Monte Carlo of every trajectory (``hoplib.studies.Trajectory`` records with meta mission/seed) on
    ``gravity``, audited on ``surface`` (see :func:`simulate`), for the shared :class:`TrackingProblem`.

    The first ``settings.exact_gravity_runs`` runs of trajectories whose seed is in ``exact_seeds``
    are re-flown on ``exact_gravity``.
    A trajectory whose runs raise keeps its row (``status`` "error", the reason in ``error``) and
    the study goes on.  Returns (DataFrame one row per (mission, seed), columns :data:`MC_UNITS`;
    DataFrame one row per run, columns :data:`RUN_UNITS`).
    """
    import pandas as pd

    rows: list[dict] = []
    runs: list[dict] = []
    for tr in trajectories:
        ex = exact_gravity if (exact_gravity is not None and tr.seed in set(exact_seeds)) else None
        rows.append(_study_row(tr, gravity, ex, surface, problem, runs, log))
    df = pd.DataFrame(rows)
    for c in MC_UNITS:
        if c not in df.columns:
            df[c] = np.nan
    return df[list(MC_UNITS)], pd.DataFrame(runs, columns=list(RUN_UNITS))


RUN_UNITS = {"mission": "", "seed": "", "run": "1", "miss_m": "m", "vterm_mms": "mm/s",
             "min_clearance_m": "m", "sat_frac": "1"}


def aggregate(per_traj, runs, paper: dict | None = None) -> tuple[dict, object]:
    """Campaign-level figures of Sec. IV-D from the per-trajectory and per-run tables: total runs,
    99.7th-percentile and worst miss (m) over all runs, range of per-mission mean misses (m), terminal
    velocity error 99.7th percentile and max (mm/s), minimum audited clearance over all pairs except
    M06 and for M06 (m), and the trajectories whose runs raised (status "error").  Returns (summary dict,
    comparison DataFrame beside ``paper``)."""
    from hoplib.studies import comparison_table

    pm = per_traj.groupby("mission")["miss_mean_m"].mean()
    not06 = runs[runs["mission"] != "M06"]
    m06 = runs[runs["mission"] == "M06"]

    def p997(x) -> float:  # no runs at all (every trajectory failed): NaN, not an error
        return float(np.percentile(x, 99.7)) if len(x) else float("nan")

    summ = {
        "runs_total": int(len(runs)),
        "miss_p997_m": p997(runs["miss_m"]),
        "miss_max_m": float(runs["miss_m"].max()),
        "mission_mean_miss_min_m": float(pm.min()),
        "mission_mean_miss_max_m": float(pm.max()),
        "audit_min_clearance_m": float(not06["min_clearance_m"].min()) if len(not06) else float("nan"),
        "m06_min_clearance_m": float(m06["min_clearance_m"].min()) if len(m06) else float("nan"),
        "terminal_velocity_p997_mm_s": p997(runs["vterm_mms"]),
        "terminal_velocity_max_mm_s": float(runs["vterm_mms"].max()),
        "exact_subset_runs": int(np.nansum(per_traj["exact_runs"])),
        "exact_vs_grid_dmiss_max_m": float(np.nanmax(per_traj["exact_dmiss_max_m"]))
        if per_traj["exact_dmiss_max_m"].notna().any() else float("nan"),
        "trajectories_failed": int((per_traj["status"] == "error").sum()),
    }
    return summ, comparison_table(summ, paper or {})


def run_files(job, selected_files, settings: TrackerSettings, outputs: Mapping[str, Any], exact_seeds=(0,),
              log=None) -> object:
    """Workflow step: Monte Carlo (``settings``: the tracker settings, config ``montecarlo``) of the selected
    trajectories in ``selected_files`` (one mission) for ``job`` (:class:`hoplib.studies.job.StudyJob`), on
    the gravity grid (exact polyhedron when no grid), exact-gravity subset for ``exact_seeds``; writes the
    per-trajectory table ``outputs["summary"]`` and the per-run table ``outputs["runs"]``.  Every run's
    clearance is audited on the plate model ``job.audit_path`` (default: the gravity mesh)."""
    from hoplib.io import write_parquet
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import surface_index
    from hoplib.studies import read_trajectory

    shape, grav, exact = job.load("grid" if job.grid_path else "exact")
    st = settings
    trs = [read_trajectory(f) for f in selected_files]
    problem = TrackingProblem(job.omega_rad_s, float(job.spacecraft.thrust_max_kN), st,
                              float(job.scp.glide_radius_km))
    audit = load_shape(job.audit_path) if job.audit_path else shape
    df, runs = run_study(trs, grav, exact if grav is not exact else None, surface_index(audit), problem,
                         exact_seeds, log)
    meta = {"settings": dataclasses.asdict(st), "gravity": "grid" if grav is not exact else "exact",
            "exact_seeds": list(exact_seeds), "audit_shape": str(job.audit_path or job.shape_path)}
    write_parquet(df, outputs["summary"], meta, MC_UNITS)
    write_parquet(runs, outputs["runs"], meta, RUN_UNITS)
    return df


def aggregate_files(summary_files, run_files_, out, tables_dir, paper: dict | None = None) -> dict:
    """Workflow step: results/montecarlo.parquet (one row per (mission, seed)) and the tables
    montecarlo.{csv,md} and montecarlo_summary.{csv,md} beside the paper's values."""
    from pathlib import Path

    from hoplib.io import write_parquet
    from hoplib.studies import concat_tables, write_table

    per, md = concat_tables(summary_files)
    runs, _ = concat_tables(run_files_)
    per = per.sort_values(["mission", "seed"]).reset_index(drop=True)
    for c in MC_UNITS:  # tables from an older schema: absent columns become NaN
        if c not in per.columns:
            per[c] = np.nan
    per = per[list(MC_UNITS)]
    summ, comp = aggregate(per, runs, paper)
    write_parquet(per, out, {**md, "summary": summ}, MC_UNITS)
    td = Path(tables_dir)
    cols = ["mission", "seed", "runs", "miss_mean_m", "miss_p997_m", "miss_max_m", "vterm_p997_mms",
            "min_clearance_m", "min_clearance_is_lower_bound", "nominal_min_clearance_m", "exact_runs",
            "exact_miss_mean_m", "exact_dmiss_max_m", "status"]
    write_table(per[cols], td / "montecarlo", title="Closed-loop Monte Carlo per (mission, seed) (Sec. IV-D)")
    write_table(comp, td / "montecarlo_summary", title="Closed-loop Monte Carlo beside the paper (Sec. IV-D)")
    return summ
