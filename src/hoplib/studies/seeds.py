"""Seed sensitivity (paper Sec. IV-C): per mission, the spread of t_f and fuel across seeds, which
missions are deterministic, and the distinct corridors (basins) found, detected from the
trajectories themselves: the mid-arc points (half the path length) of the selected trajectories are
grouped by single-linkage clustering at ``threshold_km`` (two trajectories share a basin when a chain
of mid-arc points no farther apart than the threshold joins them).  Also the multi-start catalog: the
cheapest converged seed per mission and its total against the per-seed totals.

Units: km, h, kg.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hoplib.mission.basins import DEFAULT_BASIN_KM, cluster_basins, mid_arc

__all__ = ["seed_study", "SEEDS_UNITS", "TOTALS_UNITS"]

SEEDS_UNITS = {
    "mission": "", "seeds": "1", "converged": "1", "tf_mean_h": "h", "tf_std_h": "h", "tf_min_h": "h",
    "tf_max_h": "h", "fuel_mean_kg": "kg", "fuel_std_kg": "kg", "fuel_spread_kg": "kg",
    "deterministic": "", "n_basins": "1", "basin_seeds": "", "basin_fuel_kg": "", "basin_mid_km": "",
    "best_seed": "", "best_fuel_kg": "kg", "n_corridors": "1",
}
TOTALS_UNITS = {"seed": "", "total_fuel_kg": "kg", "missions": "1", "all_converged": ""}


def seed_study(rows: list[dict], threshold_km: float = DEFAULT_BASIN_KM, fuel_tol_kg: float = 0.01):
    """rows: one dict per (mission, seed) with mission, seed, tf_h, fuel_kg, converged, r (N+1,3) km.

    Returns (per-mission DataFrame, per-seed totals DataFrame, summary dict).  Deterministic: identical
    t_f on every seed and fuel spread (max - min) below fuel_tol_kg.  Basins: :func:`cluster_basins` of
    the mid-arc points; basin_seeds / basin_fuel_kg / basin_mid_km are '|'-separated per basin.
    The multi-start total sums, per mission, the cheapest converged seed.  ``n_corridors`` is the basin
    count here; :func:`run_files` replaces it with the portfolio's corridor count when given one.
    """
    import pandas as pd

    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(str(r["mission"]), []).append(r)
    out = []
    for m in sorted(by):
        rs = sorted(by[m], key=lambda r: int(r["seed"]))
        tf = np.array([float(r["tf_h"]) for r in rs])
        fuel = np.array([float(r["fuel_kg"]) for r in rs])
        conv = np.array([bool(r["converged"]) for r in rs])
        seeds = np.array([int(r["seed"]) for r in rs])
        mids = np.array([mid_arc(r["r"]) for r in rs])
        lab = cluster_basins(mids, threshold_km)
        nb = int(lab.max()) + 1
        bs, bf, bm = [], [], []
        for b in range(nb):
            sel = lab == b
            bs.append(",".join(str(s) for s in seeds[sel]))
            bf.append(f"{fuel[sel].mean():.3f}")
            c = mids[sel].mean(axis=0)
            bm.append(f"({c[0]:.2f},{c[1]:.2f},{c[2]:.2f})")
        okf = np.where(conv, fuel, np.inf)
        kbest = int(np.argmin(okf)) if np.isfinite(okf).any() else int(np.argmin(fuel))
        out.append({
            "mission": m, "seeds": len(rs), "converged": int(conv.sum()),
            "tf_mean_h": float(tf.mean()), "tf_std_h": float(tf.std(ddof=1)) if len(tf) > 1 else 0.0,
            "tf_min_h": float(tf.min()), "tf_max_h": float(tf.max()),
            "fuel_mean_kg": float(fuel.mean()),
            "fuel_std_kg": float(fuel.std(ddof=1)) if len(fuel) > 1 else 0.0,
            "fuel_spread_kg": float(np.ptp(fuel)),
            "deterministic": bool(np.ptp(tf) < 1e-9 and np.ptp(fuel) < fuel_tol_kg),
            "n_basins": nb, "basin_seeds": "|".join(bs), "basin_fuel_kg": "|".join(bf),
            "basin_mid_km": "|".join(bm), "best_seed": int(seeds[kbest]), "best_fuel_kg": float(fuel[kbest]),
            "n_corridors": nb,
        })
    per = pd.DataFrame(out, columns=list(SEEDS_UNITS))
    allr = pd.DataFrame([{k: r[k] for k in ("mission", "seed", "fuel_kg", "converged")} for r in rows])
    tot = (allr.groupby("seed").agg(total_fuel_kg=("fuel_kg", "sum"), missions=("mission", "count"),
                                    all_converged=("converged", "all")).reset_index())
    tot = tot[list(TOTALS_UNITS)]
    t = tot["total_fuel_kg"].to_numpy()
    summary: dict[str, Any] = {
        "deterministic_missions": int(per["deterministic"].sum()),
        "multi_basin_missions": [str(m) for m in per.loc[per["n_basins"] > 1, "mission"]],
        "per_seed_total_min_kg": float(t.min()), "per_seed_total_max_kg": float(t.max()),
        "per_seed_spread_pct": float(np.ptp(t) / t.mean() * 100.0),
        "multistart_total_kg": float(per["best_fuel_kg"].sum()),
        "basin_threshold_km": float(threshold_km), "fuel_tol_kg": float(fuel_tol_kg),
    }
    return per, tot, summary


def _selection_line(summ: dict) -> str:
    """How the best-of-portfolio hop of a mission was chosen (config corridor_sweep.selection), with the
    other rule's total when the corridor sweeps ran."""
    sel = summ.get("selection", "selected_tf")
    text = {"selected_tf": "Per mission the cheapest found hop at the seeds' selected t_f (the catalog's "
                           "flight time; `corridor_sweep.selection: selected_tf`).",
            "utopia": "Per mission the utopia point (paper eq. utopia) of its multi-start front: at each "
                      "t_f the cheapest found hop of any corridor's sweep "
                      "(`corridor_sweep.selection: utopia`)."}[sel]
    if not math.isnan(summ.get("utopia_total_kg", math.nan)):
        at_h = summ.get("selected_tf_tf_total_h")
        text += (f" Totals by rule: cheapest at the selected t_f {summ['selected_tf_total_kg']:.3f} kg"
                 + (f" over {at_h:.2f} h" if at_h is not None else "") + "; "
                 f"utopia point of the multi-start front {summ['utopia_total_kg']:.3f} kg over "
                 f"{summ['utopia_tf_total_h']:.2f} h of flight (results/tables/portfolio_envelope.md; "
                 f"{summ['corridor_sweep_solves']} corridor-sweep solves"
                 + "".join(f", {summ[k]} of them {name}" for k, name in
                           (("paper_start_solves", "paper starts"), ("front_repair_solves", "front repairs"))
                           if summ.get(k)) + ").")
    return text


def _portfolio_sections(per, best, corr, summ: dict) -> list[str]:
    """Markdown sections of seeds_summary.md: corridors per mission and the best-of-portfolio catalog."""
    from hoplib.io import markdown_table

    form = ",".join(sorted(set(best["formulation"])))
    lines = ["", f"## Corridors found per mission (multi-start portfolio, formulation {form})", "",
             "Every converged, clearance-audited hop of every seed and candidate, grouped by its mid-arc "
             "point.",
             "", markdown_table(corr, blank_missing=False), "",
             "## Best-of-portfolio catalog", "",
             f"Total **{summ['portfolio_total_kg']:.3f} kg** over {len(best)} missions "
             f"({'every hop' if summ['all_converged'] else 'not every hop'} converged and audited); "
             f"the paper-protocol catalog (mean over seeds): {summ['catalog_total_kg']:.3f} kg; per-seed "
             f"totals {per['per_seed_min']:.3f} to {per['per_seed_max']:.3f} kg.", "",
             _selection_line(summ), "",
             markdown_table(best, blank_missing=False)]
    return lines


def run_files(selected_files, out, out_totals, tables_dir, paper: dict | None = None,
              threshold_km: float = DEFAULT_BASIN_KM, portfolio_files: tuple | None = None) -> dict:
    """Workflow step: seed study over every selected (mission, seed) trajectory; writes
    results/seeds.parquet (per mission), the per-seed totals and tables seeds{,_totals,_summary}.
    portfolio_files: (results/portfolio.parquet, results/portfolio_corridors.parquet) or None; with
    them, ``n_corridors`` counts the portfolio's corridors and seeds_summary.md lists them with the
    best-of-portfolio catalog."""
    from pathlib import Path

    from hoplib.io import read_parquet, write_parquet, write_text
    from hoplib.studies import comparison_table, read_trajectory, write_table

    rows = []
    for f in selected_files:
        tr = read_trajectory(f)
        rows.append({"mission": tr.mission_id, "seed": tr.seed, "tf_h": tr.tf_s / 3600.0,
                     "fuel_kg": tr.fuel_kg, "converged": bool(tr.meta.get("converged", True)), "r": tr.r})
    per, tot, summ = seed_study(rows, threshold_km)
    extra: list[str] = []
    if portfolio_files:
        best, bmd = read_parquet(portfolio_files[0])
        corr, _ = read_parquet(portfolio_files[1])
        counts = corr.groupby("mission").size()
        per["n_corridors"] = [int(counts.get(m, 0)) for m in per["mission"]]
        psum = dict(bmd["summary"])
        summ.update({"portfolio_total_kg": psum["portfolio_total_kg"],
                     "portfolio_corridors": psum["corridors"],
                     "portfolio_all_converged": psum["all_converged"]})
        extra = _portfolio_sections({"per_seed_min": summ["per_seed_total_min_kg"],
                                     "per_seed_max": summ["per_seed_total_max_kg"]}, best, corr, psum)
    write_parquet(per, out, {"summary": summ}, SEEDS_UNITS)
    write_parquet(tot, out_totals, {"summary": summ}, TOTALS_UNITS)
    td = Path(tables_dir)
    write_table(per, td / "seeds", title="Seed sensitivity per mission (Sec. IV-C)")
    write_table(tot, td / "seeds_totals", title="Per-seed catalog totals (Sec. IV-C)")
    write_table(comparison_table(summ, (paper or {}).get("seeds", {})), td / "seeds_summary",
                title="Seed sensitivity beside the paper")
    if extra:
        md = td / "seeds_summary.md"
        write_text(md, md.read_text() + "\n".join(extra) + "\n")
    return summ
