"""Flights of the model-error study: per truth model and trajectory, the closed-loop runs of the nominal
Monte Carlo's draws and the open-loop replay, and the study's per-model file step.  Units: km, s, kg
internally; the tables report m, mm/s."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from hoplib.config import BodyParams, SCPSettings, Spacecraft
from hoplib.dynamics.tracker import TrackerSettings
from hoplib.studies.model_error.config import (
    NOMINAL,
    ModelErrorSettings,
    TruthModel,
    truth_models_from_config,
)
from hoplib.studies.model_error.truth import (
    ResolvedTruth,
    build_truth,
    exact_truth_gravity,
    reference_tube,
    truth_gravity,
)

__all__ = ["FlightContext", "fly_trajectory", "ME_UNITS", "ME_RUN_UNITS", "ModelInputs", "ModelRunSettings",
           "run_model"]


@dataclass(frozen=True)
class FlightContext:
    """Everything a trajectory's flights share: design gravity (grid), clearance surface index, rotation
    rate (rad/s), maximum thrust (kN), exhaust velocity (km/s), Monte Carlo settings, glide radius (km)."""

    design: object
    surface: object
    omega_rad_s: float
    thrust_max_kN: float
    v_ex_kms: float
    tracker: object
    glide_radius_km: float


def _open_loop(tr, gravity, ctx: FlightContext, substeps: int) -> np.ndarray:
    from hoplib.dynamics.propagation import Propagation, propagate

    R, _, _ = propagate(
        tr.r[0],
        tr.v[0],
        float(tr.m[0]),
        tr.t,
        tr.u,
        gravity,
        Propagation(ctx.omega_rad_s, ctx.v_ex_kms, substeps=substeps),
    )
    return R


def fly_trajectory(
    tr,
    truth: ResolvedTruth,
    ctx: FlightContext,
    st: ModelErrorSettings,
    check_runs: int = 0,
    runs_out: list | None = None,
) -> dict:
    """Closed-loop runs (the first ``st.runs`` draws of the nominal Monte Carlo, on the design grid plus the
    truth model's difference) and the open-loop replay of trajectory ``tr`` (``hoplib.studies.Trajectory``)
    on ``truth`` over exact gravity (its drift against the replay on the exact design polyhedron).  Returns
    one row of :data:`ME_UNITS` (m, mm/s); appends one dict per run (:data:`ME_RUN_UNITS`) to ``runs_out``."""
    from hoplib.dynamics.tracker import (
        TrackingProblem,
        draw_dispersions,
        reference_from_solution,
        simulate,
        summarize,
    )

    t0 = time.perf_counter()
    ref = reference_from_solution(tr)
    n = ref.n_intervals * ctx.tracker.substeps
    dr0, xi = draw_dispersions(tr.mission_id, tr.seed, st.runs, n, ctx.tracker)
    tube = reference_tube(truth, ref, st.tube_points_per_interval)
    g_cl = truth_gravity(truth, ctx.design, ctx.omega_rad_s, tube)
    problem = TrackingProblem(ctx.omega_rad_s, ctx.thrust_max_kN, ctx.tracker, ctx.glide_radius_km)
    out = simulate(ref, g_cl, problem, dr0, xi, ctx.surface)
    row = {
        "model": truth.model.name,
        "mission": tr.mission_id,
        "seed": tr.seed,
        "tf_s": ref.tf_s,
        "density_scale": truth.density_scale,
        "com_offset_m": float(np.linalg.norm(truth.com_offset_km) * 1e3),
    }
    row.update(summarize(out))
    row["min_clearance_is_lower_bound"] = bool(row["min_clearance_m"] >= ctx.tracker.audit_threshold_km * 1e3)
    # open loop on exact gravity, as the audit replay flies: the truth field against the design polyhedron's
    R_t = _open_loop(tr, exact_truth_gravity(truth, ctx.omega_rad_s), ctx, st.open_loop_substeps)
    R_d = _open_loop(tr, truth.design_exact, ctx, st.open_loop_substeps)
    cruise = np.asarray(tr.cruise, bool)
    clr = ctx.surface.signed_clearance(R_t[cruise]) if cruise.any() else np.array([np.nan])
    row.update(
        {
            "open_miss_m": float(np.linalg.norm(R_t[-1] - tr.r[-1]) * 1e3),
            "open_drift_m": float(np.linalg.norm(R_t[-1] - R_d[-1]) * 1e3),
            "open_min_clearance_m": float(np.min(clr) * 1e3),
        }
    )
    k = min(int(check_runs), st.runs)
    if k > 0 and truth.shape_gravity is not None:
        g_ex = truth_gravity(truth, ctx.design, ctx.omega_rad_s, exact=True)
        ex = simulate(ref, g_ex, problem, dr0[:k], xi[:k], ctx.surface)
        row["exact_check_runs"] = k
        row["exact_check_dmiss_max_m"] = float(np.max(np.abs(ex["miss_m"] - out["miss_m"][:k])))
    if runs_out is not None:
        for i in range(st.runs):
            runs_out.append(
                {
                    "model": truth.model.name,
                    "mission": tr.mission_id,
                    "seed": tr.seed,
                    "run": i,
                    "miss_m": float(out["miss_m"][i]),
                    "vterm_mms": float(out["vterm_mms"][i]),
                    "min_clearance_m": float(out["min_clearance_m"][i]),
                    "sat_frac": float(out["sat_frac"][i]),
                }
            )
    row["wall_s"] = time.perf_counter() - t0
    return row


ME_UNITS = {
    "model": "",
    "mission": "",
    "seed": "",
    "tf_s": "s",
    "density_scale": "1",
    "com_offset_m": "m",
    "runs": "1",
    "miss_mean_m": "m",
    "miss_p997_m": "m",
    "miss_max_m": "m",
    "vterm_mean_mms": "mm/s",
    "vterm_p997_mms": "mm/s",
    "vterm_max_mms": "mm/s",
    "min_clearance_m": "m (clearance shape, cruise, every integration step, every run)",
    "min_clearance_is_lower_bound": "",
    "sat_frac_mean": "1",
    "open_miss_m": "m (open loop on exact gravity, to the target)",
    "open_drift_m": "m (open loop on exact gravity, from the design polyhedron's replay)",
    "open_min_clearance_m": "m (open loop, clearance shape, cruise nodes)",
    "exact_check_runs": "1",
    "exact_check_dmiss_max_m": "m",
    "wall_s": "s",
}
ME_RUN_UNITS = {
    "model": "",
    "mission": "",
    "seed": "",
    "run": "1",
    "miss_m": "m",
    "vterm_mms": "mm/s",
    "min_clearance_m": "m",
    "sat_frac": "1",
}


@dataclass(frozen=True)
class ModelInputs:
    """Files of one truth-model job: selected trajectory tables, design shape, gravity grid, clearance shape,
    truth shape (or None), NEAR15A table (or None; its label beside it)."""

    selected: tuple
    shape: str
    grid: str
    clearance_shape: str
    truth_shape: str | None = None
    near15a: str | None = None


@dataclass(frozen=True)
class ModelRunSettings:
    """The settings of one truth-model job: ``body`` (density kg/m^3, rotation rad/s), ``spacecraft``
    (thrust kN, Isp s, g0 m/s^2), ``tracker`` (config ``montecarlo``), ``scp`` (its glide radius km) and
    ``model_error`` (the flights' own settings)."""

    body: BodyParams
    spacecraft: Spacecraft
    tracker: TrackerSettings
    scp: SCPSettings
    model_error: ModelErrorSettings


def run_model(model_entry: dict | None, inputs: ModelInputs, settings: ModelRunSettings, out_table, out_runs,
              log=None):
    """Workflow step: fly every selected trajectory of the configured seeds on one truth model
    (``model_entry`` from ``montecarlo.truth_models``, None = the design model) and write the per-trajectory
    table ``out_table`` (:data:`ME_UNITS`) and the per-run table ``out_runs``.  ``settings``: the job's
    settings (:class:`ModelRunSettings`)."""
    import pandas as pd

    from hoplib.io import write_parquet
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import surface_index
    from hoplib.models.gravity.sh import read_near15a
    from hoplib.studies import load_inputs, read_trajectory

    model = truth_models_from_config([model_entry])[0] if model_entry else TruthModel(NOMINAL)
    body, sc, st, tracker = settings.body, settings.spacecraft, settings.model_error, settings.tracker
    shape, grav, exact = load_inputs(inputs.shape, inputs.grid, body.density_kg_m3, "grid")
    truth_shape = load_shape(inputs.truth_shape) if model.shape else None
    near = read_near15a(inputs.near15a) if (model.needs_near15a and inputs.near15a) else None
    truth = build_truth(model, shape, exact, float(body.density_kg_m3), truth_shape, near)
    ctx = FlightContext(
        grav,
        surface_index(load_shape(inputs.clearance_shape)),
        float(body.omega_rad_s),
        float(sc.thrust_max_kN),
        float(sc.isp_s) * float(sc.g0_m_s2) * 1e-3,
        tracker,
        float(settings.scp.glide_radius_km),
    )
    trs = [t for t in (read_trajectory(f) for f in inputs.selected) if t.seed in set(st.seeds)]
    if not trs:
        raise ValueError(
            f"model_error.seeds {list(st.seeds)}: none of the selected trajectories has such a seed"
        )
    rows, runs = [], []
    for i, tr in enumerate(trs):
        row = fly_trajectory(tr, truth, ctx, st, st.exact_check_runs if i == 0 else 0, runs)
        if log is not None:
            log.info(
                "%s %s seed %d: miss p99.7 %.3f m, max %.3f m, min clearance %.1f m, open-loop drift %.1f m,"
                " %.1f s",
                model.name,
                row["mission"],
                row["seed"],
                row["miss_p997_m"],
                row["miss_max_m"],
                row["min_clearance_m"],
                row["open_drift_m"],
                row["wall_s"],
            )
        rows.append(row)
    df = pd.DataFrame(rows)
    for c in ME_UNITS:
        if c not in df.columns:
            df[c] = np.nan
    meta = {
        "model": model.name,
        "model_entry": model_entry or {},
        "density_scale": truth.density_scale,
        "com_offset_km": truth.com_offset_km.tolist(),
        "settings": dataclasses.asdict(st),
    }
    write_parquet(df[list(ME_UNITS)], out_table, meta, ME_UNITS)
    write_parquet(pd.DataFrame(runs, columns=list(ME_RUN_UNITS)), out_runs, meta, ME_RUN_UNITS)
    return df
