"""Warm-start ablation (paper Sec. IV-B): every mission at its selected t_f (seed 0), solved by SCP
from the straight chord and from the physics-informed BO warm start; converged or not, iterations,
fuel, and each reference's worst surface penetration (the straight chord's, and the BO reference's
clearing rate and worst penetration over the transfers).  Units: km, h, kg.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hoplib.config import WarmStartSettings

__all__ = ["ablate_mission", "summarize_ablation", "ABLATION_UNITS"]

ABLATION_UNITS = {
    "mission": "", "seed": "", "tf_h": "h",
    "line_converged": "", "line_status": "", "line_iterations": "1", "line_fuel_kg": "kg",
    "line_penetration_km": "km",
    "bo_converged": "", "bo_status": "", "bo_iterations": "1", "bo_fuel_kg": "kg",
    "bo_penetration_km": "km", "bo_clears": "", "dfuel_line_minus_bo_kg": "kg",
    "line_audit_cruise_km": "km (dense flown, audit shape)",
    "bo_audit_cruise_km": "km (dense flown, audit shape)",
    "formulation": "",
}


def ablate_mission(setup, ws_bo, tf_h: float, seed: int, job, warmstart: WarmStartSettings) -> dict:
    """Solve ``setup.mission`` (a :class:`hoplib.mission.setup.HopSetup`) at ``tf_h`` hours from the straight
    line and from the BO warm start ``ws_bo`` (:class:`hoplib.warmstart.WarmStart`) with the settings
    of ``job`` (:class:`hoplib.studies.job.StudyJob`) and the warm-start settings ``warmstart``.  Returns one
    row (:data:`ABLATION_UNITS`); penetrations are max(0, -min signed clearance) of the reference, km; the
    audit columns are the dense flown cruise clearance on the audit shape, km."""
    from hoplib.mission.solve import WarmStartInputs, compute_warmstart, solve_single

    scp_cfg, spacecraft, body = job.scp, job.spacecraft, job.body
    mission = setup.mission
    ws_line = compute_warmstart(setup.shape, setup.models.gravity, setup.coarse_mission, seed, "line", tf_h,
                                WarmStartInputs(warmstart, spacecraft, body))
    line = solve_single(setup, ws_line, tf_h, scp_cfg, spacecraft, body, seed)
    bo = solve_single(setup, ws_bo, tf_h, scp_cfg, spacecraft, body, seed)
    return {
        "mission": mission.id, "seed": int(seed), "tf_h": float(tf_h),
        "line_converged": bool(line.converged), "line_status": str(line.status),
        "line_iterations": int(line.iterations), "line_fuel_kg": float(line.fuel_kg),
        "line_penetration_km": float(ws_line.max_penetration_km),
        "bo_converged": bool(bo.converged), "bo_status": str(bo.status), "bo_iterations": int(bo.iterations),
        "bo_fuel_kg": float(bo.fuel_kg), "bo_penetration_km": float(ws_bo.max_penetration_km),
        "bo_clears": bool(ws_bo.clears),
        "dfuel_line_minus_bo_kg": float(line.fuel_kg - bo.fuel_kg),
        "line_audit_cruise_km": float(line.audit.get("audit_min_flown_cruise_km", float("nan"))),
        "bo_audit_cruise_km": float(bo.audit.get("audit_min_flown_cruise_km", float("nan"))),
        "formulation": str(bo.formulation),
    }


def summarize_ablation(df) -> dict[str, Any]:
    """Sec. IV-B figures: failures of each init, mean iterations where both converge, missions where BO
    is faster or equal, mean fuels, BO clearing count and worst penetrations (km)."""
    both = df[df["line_converged"] & df["bo_converged"]]
    return {
        "missions": int(len(df)),
        "line_failures": [str(m) for m in df.loc[~df["line_converged"], "mission"]],
        "bo_failures": [str(m) for m in df.loc[~df["bo_converged"], "mission"]],
        "line_iterations_mean": float(both["line_iterations"].mean()) if len(both) else float("nan"),
        "bo_iterations_mean": float(both["bo_iterations"].mean()) if len(both) else float("nan"),
        "bo_faster_or_equal_missions": int((df["bo_iterations"] <= df["line_iterations"]).sum()),
        "line_fuel_mean_kg": float(both["line_fuel_kg"].mean()) if len(both) else float("nan"),
        "bo_fuel_mean_kg": float(both["bo_fuel_kg"].mean()) if len(both) else float("nan"),
        "clears_missions": int(df["bo_clears"].sum()),
        "line_max_penetration_km": float(np.max(df["line_penetration_km"])),
        "bo_max_penetration_km": float(np.max(df["bo_penetration_km"])),
    }


def run_files(job, selected_file, warmstart_file, warmstart: WarmStartSettings, out) -> dict:
    """Workflow step: ablation of the mission of ``job`` (:class:`hoplib.studies.job.StudyJob`) at the t_f
    selected for the ablation seed (the seed of ``selected_file``), the BO warm start read from
    ``warmstart_file``; writes a one-row table."""
    import pandas as pd

    from hoplib.io import write_parquet
    from hoplib.studies import read_trajectory
    from hoplib.warmstart import read_warmstart

    setup = job.setup()
    ms = setup.mission
    tr = read_trajectory(selected_file)
    ws = read_warmstart(warmstart_file)
    row = ablate_mission(setup, ws, tr.tf_s / 3600.0, tr.seed, job, warmstart)
    write_parquet(pd.DataFrame([row], columns=list(ABLATION_UNITS)), out, {"mission": ms.id}, ABLATION_UNITS)
    return row


def aggregate_files(files, out, tables_dir, paper: dict | None = None) -> dict:
    """Workflow step: results/ablation.parquet and tables ablation{,_summary}.{csv,md}.  The paper's
    warm-start characterization (clears_missions, penetrations) is compared too."""
    from pathlib import Path

    from hoplib.io import write_parquet
    from hoplib.studies import comparison_table, concat_tables, write_table

    df, _ = concat_tables(files)
    df = df.sort_values("mission").reset_index(drop=True)
    summ = summarize_ablation(df)
    ref = dict((paper or {}).get("ablation", {}))
    ref.update({k: v for k, v in (paper or {}).get("warmstart", {}).items() if k != "wall_s"})
    ref["line_fuel_mean_kg"] = ref.get("fuel_mean_kg", "")
    ref["bo_fuel_mean_kg"] = ref.get("fuel_mean_kg", "")
    write_parquet(df, out, {"summary": summ}, ABLATION_UNITS)
    td = Path(tables_dir)
    write_table(df, td / "ablation", title="Warm-start ablation, seed 0, selected t_f (Sec. IV-B)")
    write_table(comparison_table(summ, ref), td / "ablation_summary",
                title="Warm-start ablation beside the paper")
    return summ
