"""Safety on the real shape: the audit of every solve, the sites on the clearance shape, and the price
of safety (the safe formulation against the paper's).

Every figure here is measured on the audit shape (the finest plate model, ``data.audit_shape``) by
the independent audit of :mod:`hoplib.scp.audit`: dense exact clearance of the nominal between the
nodes and of the open-loop replay on exact gravity, outside the glide regions ("cruise") and inside
them (before touchdown).  Lengths in the tables are metres.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hoplib.config import SCPSettings
from hoplib.mission.floors import AuditFloors

__all__ = ["solve_rows", "audit_summary", "site_moves_table", "price_table", "run_files", "AUDIT_UNITS"]

AUDIT_UNITS = {
    "study": "",
    "mission": "",
    "seed": "",
    "tf_h": "h",
    "formulation": "",
    "converged": "",
    "status": "",
    "fuel_kg": "kg",
    "iterations": "1",
    "nominal_cruise_m": "m",
    "flown_cruise_m": "m",
    "nominal_glide_m": "m",
    "flown_glide_m": "m",
    "replay_miss_m": "m",
    "replay_vmiss_mms": "mm/s",
    "audit_ok": "",
}


def solve_rows(files: Iterable[str | Path], study: str) -> pd.DataFrame:
    """One row per trajectory file (the sweep or selection outputs): its status and audit (m)."""
    from hoplib.io import read_parquet

    rows = []
    for f in files:
        _, md = read_parquet(f)
        g = lambda k, md=md: float(md.get(k, math.nan))  # noqa: E731
        rows.append(
            {
                "study": study,
                "mission": md["mission"],
                "seed": int(md["seed"]),
                "tf_h": float(md["tf_h"]),
                "formulation": str(md.get("formulation", "")),
                "converged": bool(md["converged"]),
                "status": str(md["status"]),
                "fuel_kg": float(md["fuel_kg"]),
                "iterations": int(md["iterations"]),
                "nominal_cruise_m": 1e3 * g("audit_min_nominal_cruise_km"),
                "flown_cruise_m": 1e3 * g("audit_min_flown_cruise_km"),
                "nominal_glide_m": 1e3 * g("audit_min_nominal_glide_km"),
                "flown_glide_m": 1e3 * g("audit_min_flown_glide_km"),
                "replay_miss_m": 1e3 * g("replay_miss_km"),
                "replay_vmiss_mms": 1e6 * g("replay_vmiss_kms"),
                "audit_ok": bool(md.get("audit_ok", False)),
            }
        )
    return pd.DataFrame(rows, columns=list(AUDIT_UNITS))


def _worst(df: pd.DataFrame, col: str, fn: str = "min") -> tuple[float, str]:
    s = df[col].dropna()
    if s.empty:
        return math.nan, ""
    i = s.idxmin() if fn == "min" else s.idxmax()
    r = df.loc[i]
    return float(s[i]), f"{r['mission']} seed {r['seed']} {r['tf_h']:.2f} h"


def audit_summary(frames: Mapping[str, pd.DataFrame], d_safe_km: float, margin_km: float) -> pd.DataFrame:
    """Per study (name -> rows with the :data:`AUDIT_UNITS` columns, or at least ``converged`` and
    ``flown_cruise_m``): solves, converged, converged solves below d_safe - margin in cruise or deeper
    than margin inside the surface in the glide regions, and the worst figures among converged ones."""
    floor = (d_safe_km - margin_km) * 1e3
    out = []
    for name, df in frames.items():
        ok = df[df["converged"].astype(bool)]
        row: dict[str, Any] = {"study": name, "solves": int(len(df)), "converged": int(len(ok))}
        cru = np.fmin(ok.get("flown_cruise_m", np.nan), ok.get("nominal_cruise_m", ok.get("flown_cruise_m")))
        row["converged_below_floor"] = int((np.asarray(cru, float) < floor).sum())
        if "flown_glide_m" in ok:
            gl = np.fmin(ok["flown_glide_m"], ok["nominal_glide_m"])
            row["converged_inside_glide"] = int((np.asarray(gl, float) < -margin_km * 1e3).sum())
        for col, fn in (
            ("flown_cruise_m", "min"),
            ("nominal_cruise_m", "min"),
            ("flown_glide_m", "min"),
            ("replay_miss_m", "max"),
        ):
            if col in ok:
                v, where = _worst(ok.reset_index(drop=True), col, fn)
                row[f"worst_{col}"] = v
                row[f"worst_{col}_at"] = where
        out.append(row)
    return pd.DataFrame(out)


def site_moves_table(shape: Any, clearance: Any, sites_km: Mapping[str, Any], normal_radius_km: float):
    """Per site: the paper's coordinates snapped to the gravity mesh (vertex), projected onto the
    clearance shape; moved_m (distance between the two, m), normal_deg (angle between the vertex
    normal and the clearance shape's local normal), clearance of the vertex on the clearance shape (m)."""
    from hoplib.models.body import snap_site
    from hoplib.models.geometry import project_site, signed_clearance

    rows = []
    for name, xyz in sites_km.items():
        a = snap_site(shape, name, xyz)
        b = project_site(clearance, a, normal_radius_km)
        cosang = float(np.clip(a.normal @ b.normal, -1.0, 1.0))
        moved = 1e3 * float(np.linalg.norm(b.position - a.position))
        rows.append(
            {
                "site": name,
                "vertex": a.vertex,
                "moved_m": moved,
                "vertex_clearance_m": 1e3 * float(signed_clearance(clearance, a.position[None])[0]),
                "normal_deg": math.degrees(math.acos(cosang)),
                "x_km": b.position[0],
                "y_km": b.position[1],
                "z_km": b.position[2],
            }
        )
    return pd.DataFrame(rows)


def price_table(safe: pd.DataFrame, paper: pd.DataFrame) -> pd.DataFrame:
    """Per mission, selected hops of the same seed: the safe formulation's fuel, t_f, iterations and
    flown clearance beside the paper formulation's (``solve_rows`` frames of the selections)."""
    keys = ["mission", "seed"]
    cols = ["tf_h", "fuel_kg", "iterations", "flown_cruise_m", "converged"]
    m = safe[keys + cols].merge(paper[keys + cols], on=keys, suffixes=("_safe", "_paper"))
    m["dfuel_g"] = (m["fuel_kg_safe"] - m["fuel_kg_paper"]) * 1e3
    return m.sort_values(keys).reset_index(drop=True)


def _study_frames(
    sel: pd.DataFrame, sweeps: pd.DataFrame, tables: Mapping[str, Any]
) -> dict[str, pd.DataFrame]:
    """The audit frames of every study, in one column convention."""
    from hoplib.io import read_parquet

    ab, _ = read_parquet(tables["ablation"])
    ablation = pd.concat(
        [
            pd.DataFrame(
                {
                    "mission": ab["mission"],
                    "seed": ab["seed"],
                    "tf_h": ab["tf_h"],
                    "converged": ab[f"{k}_converged"],
                    "flown_cruise_m": 1e3 * ab[f"{k}_audit_cruise_km"],
                }
            )
            for k in ("line", "bo")
        ]
    )
    pr, _ = read_parquet(tables["perturbation"])
    pert = pd.DataFrame(
        {
            "mission": pr["mission"],
            "seed": pr["seed"],
            "tf_h": np.nan,
            "converged": pr["converged"],
            "flown_cruise_m": pr["audit_min_clearance_m"],
        }
    )
    mc, _ = read_parquet(tables["montecarlo"])
    mcf = pd.DataFrame(
        {
            "mission": mc["mission"],
            "seed": mc["seed"],
            "tf_h": mc["tf_s"] / 3600.0,
            "converged": True,
            "flown_cruise_m": mc["min_clearance_m"],
        }
    )
    return {
        "sweep points": sweeps,
        "selected": sel,
        "ablation (line and BO)": ablation,
        "perturbation re-solves": pert,
        "Monte Carlo (closed loop, worst run)": mcf,
    }


def run_files(
    inputs: Mapping[str, Any],
    tables: Mapping[str, Any],
    shapes: Mapping[str, Any],
    scp: SCPSettings,
    sites_km: Mapping[str, Any],
    outputs: Mapping[str, Any],
) -> pd.DataFrame:
    """Workflow step: inputs = {sweeps, selected, paper_selected} trajectory files; tables = {ablation,
    perturbation, montecarlo} study Parquets; shapes = {shape, clearance} plate models; scp: the SCP
    settings (formulation, d_safe and audit margin km, site normal radius km); sites_km: name -> [x, y, z]
    km; writes outputs {audit, csv, md, price_csv, price_md, sites_csv, sites_md}."""
    from hoplib.io import write_parquet
    from hoplib.models.body import load_shape
    from hoplib.studies import write_table

    sweeps = solve_rows(inputs["sweeps"], "sweep")
    sel = solve_rows(inputs["selected"], "selected")
    paper = solve_rows(inputs["paper_selected"], "paper formulation")
    frames = _study_frames(sel, sweeps, tables)
    form = str(scp.formulation)
    summ = audit_summary(frames, float(scp.d_safe_km), float(scp.audit_margin_km))
    write_parquet(
        pd.concat([sweeps, sel, paper], ignore_index=True),
        outputs["audit"],
        {"formulation": form, "summary": summ.to_dict("records")},
        AUDIT_UNITS,
    )
    floor_m = AuditFloors.from_scp(scp).cruise_km * 1e3
    title = (
        f"Audit of every solve on the audit shape (formulation {form}; dense flown clearance, m; "
        f"floor d_safe - margin = {floor_m:.0f} m)"
    )
    write_table(summ, Path(outputs["md"]).with_suffix(""), title=title)
    price = price_table(sel, paper)
    write_table(
        price,
        Path(outputs["price_md"]).with_suffix(""),
        title=f"Price of safety: formulation {form} against the paper formulation, same seed and warm start",
    )
    sites = site_moves_table(
        load_shape(shapes["shape"]),
        load_shape(shapes["clearance"]),
        sites_km,
        float(scp.site_normal_radius_km),
    )
    write_table(
        sites,
        Path(outputs["sites_md"]).with_suffix(""),
        title="Paper sites: mesh vertex projected onto the clearance shape",
    )
    return summ
