"""Summary of the model-error study: per truth model, the closed-loop and open-loop statistics beside the
nominal Monte Carlo, and its aggregate tables.  Units: m, mm/s."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hoplib.studies.model_error.config import NOMINAL
from hoplib.studies.model_error.flight import ME_RUN_UNITS, ME_UNITS

__all__ = ["summarize_models", "aggregate_files"]


def summarize_models(per_traj, runs, nominal_mc: dict | None = None):
    """One row per truth model (design model first): runs, 99.7th-percentile and worst miss (m), worst
    paired miss change against the design model (m), terminal velocity error 99.7th pct and worst (mm/s),
    minimum clearance over all runs and trajectories (m), open-loop drift median and worst (m), open-loop
    minimum clearance (m); with the nominal Monte Carlo's campaign figures (``nominal_mc``, the summary of
    results/montecarlo.parquet) as a last row."""
    import pandas as pd

    key = ["mission", "seed", "run"]
    base = runs[runs["model"] == NOMINAL].set_index(key)["miss_m"]
    order = [NOMINAL] + [m for m in dict.fromkeys(per_traj["model"]) if m != NOMINAL]
    rows = []
    for name in order:
        r = runs[runs["model"] == name]
        p = per_traj[per_traj["model"] == name]
        if r.empty:
            continue
        paired = r.set_index(key)["miss_m"].sub(base).abs().dropna()
        rows.append(
            {
                "model": name,
                "density_scale": float(p["density_scale"].iloc[0]),
                "com_offset_m": float(p["com_offset_m"].iloc[0]),
                "trajectories": int(len(p)),
                "runs": int(len(r)),
                "miss_p997_m": float(np.percentile(r["miss_m"], 99.7)),
                "miss_max_m": float(r["miss_m"].max()),
                "dmiss_vs_nominal_max_m": float(paired.max()) if len(paired) else float("nan"),
                "vterm_p997_mms": float(np.percentile(r["vterm_mms"], 99.7)),
                "vterm_max_mms": float(r["vterm_mms"].max()),
                "min_clearance_m": float(r["min_clearance_m"].min()),
                # above the audit threshold the audit returns a certified lower bound, not the exact distance
                "min_clearance_is_lower_bound": bool(
                    p.loc[p["min_clearance_m"].idxmin(), "min_clearance_is_lower_bound"]
                ),
                "open_drift_median_m": float(p["open_drift_m"].median()),
                "open_drift_max_m": float(p["open_drift_m"].max()),
                "open_miss_max_m": float(p["open_miss_m"].max()),
                "open_min_clearance_m": float(p["open_min_clearance_m"].min()),
                "exact_check_dmiss_max_m": float(np.nanmax(p["exact_check_dmiss_max_m"]))
                if p["exact_check_dmiss_max_m"].notna().any()
                else float("nan"),
            }
        )
    if nominal_mc:
        rows.append(
            {
                "model": "nominal Monte Carlo (design shape, all seeds and runs)",
                "density_scale": 1.0,
                "com_offset_m": 0.0,
                "runs": nominal_mc.get("runs_total", float("nan")),
                "miss_p997_m": nominal_mc.get("miss_p997_m", float("nan")),
                "miss_max_m": nominal_mc.get("miss_max_m", float("nan")),
                "vterm_p997_mms": nominal_mc.get("terminal_velocity_p997_mm_s", float("nan")),
                "vterm_max_mms": nominal_mc.get("terminal_velocity_max_mm_s", float("nan")),
                "min_clearance_m": min(
                    nominal_mc.get("audit_min_clearance_m") or np.inf,
                    nominal_mc.get("m06_min_clearance_m") or np.inf,
                ),
            }
        )
    return pd.DataFrame(rows)


def aggregate_files(table_files, run_files, montecarlo_file, out, out_runs, tables_dir) -> object:
    """Workflow step: results/model_error.parquet (one row per (model, mission, seed)), the per-run table
    ``out_runs`` and the tables model_error.{csv,md} and model_error_summary.{csv,md} (beside the nominal
    Monte Carlo's campaign figures read from ``montecarlo_file``)."""
    from hoplib.io import read_parquet, write_parquet
    from hoplib.studies import concat_tables, write_table

    per, md = concat_tables(table_files)
    runs, _ = concat_tables(run_files)
    nominal_mc = read_parquet(montecarlo_file)[1].get("summary", {}) if montecarlo_file else {}
    summ = summarize_models(per, runs, nominal_mc)
    write_parquet(
        per, out, {"summary": summ.to_dict(orient="records"), "settings": md.get("settings", {})}, ME_UNITS
    )
    write_parquet(runs, out_runs, {}, ME_RUN_UNITS)
    td = Path(tables_dir)
    cols = [
        "model",
        "mission",
        "seed",
        "runs",
        "miss_p997_m",
        "miss_max_m",
        "vterm_p997_mms",
        "min_clearance_m",
        "open_miss_m",
        "open_drift_m",
        "open_min_clearance_m",
        "exact_check_dmiss_max_m",
    ]
    write_table(per[cols], td / "model_error", title="Model error: per truth model and selected trajectory")
    write_table(
        summ,
        td / "model_error_summary",
        title="Model error: closed-loop (PD tracker) and open-loop flights on truth models beside the "
        "design model and the nominal Monte Carlo (m, mm/s)",
    )
    return summ
