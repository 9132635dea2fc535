"""Tables of the campaign: Table III (CSV, Markdown, LaTeX), the Sec. IV-A summary beside the paper's
published values, and the benchmark report (where the campaign's time goes).

Conventions of Table III (paper Sec. IV-A): t_f and fuel are seed mean +- sample standard deviation
(ddof = 1); the value is printed bare when the spread rounds to zero at the printed precision (t_f 2
decimals, fuel 3 decimals); Delta-V_SCP, Delta and the iterations are seed means; Delta-V_SCP =
v_ex ln(m_wet / m_f) and Delta = (Delta-V_SCP / Delta-V_bal - 1) 100.  Units: km, h, kg, m/s, %.
"""

from __future__ import annotations

import glob
import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hoplib.config import Spacecraft
from hoplib.io import markdown_table, read_parquet, write_text

__all__ = [
    "mean_std",
    "format_pm",
    "table3",
    "table3_vs_paper",
    "render_markdown",
    "render_latex",
    "summary",
    "write_tables",
    "benchmark_table",
    "overhead_table",
    "write_benchmark_report",
]

log = logging.getLogger("hoplib.report.tables")

TABLE3_COLUMNS = [
    "mission",
    "pair",
    "d_km",
    "tf_mean_h",
    "tf_std_h",
    "fuel_mean_kg",
    "fuel_std_kg",
    "dv_scp_ms",
    "dv_bal_ms",
    "delta_pct",
    "iterations",
    "n_seeds",
    "converged",
]


def mean_std(x: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof = 1; 0 for a single value)."""
    a = np.asarray(x, float)
    if a.size == 0:
        return float("nan"), float("nan")
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


def format_pm(mean: float, std: float, decimals: int, latex: bool = False) -> str:
    """``mean +- std`` at ``decimals``; the bare mean when the std rounds to zero (the paper's rule)."""
    if not np.isfinite(mean):
        return "--"
    m = f"{mean:.{decimals}f}"
    if not np.isfinite(std) or round(std, decimals) == 0:
        return m
    s = f"{std:.{decimals}f}"
    return f"${m}\\pm{s}$" if latex else f"{m} ± {s}"


def table3(catalog: pd.DataFrame) -> pd.DataFrame:
    """Per-mission rows of Table III from a catalog (one row per mission and seed), in catalog order."""
    rows = []
    for mid, g in catalog.groupby("mission", sort=False):
        tf, tfs = mean_std(g["tf_h"])
        fu, fus = mean_std(g["fuel_kg"])
        rows.append(
            {
                "mission": mid,
                "pair": g["pair"].iloc[0],
                "d_km": float(g["d_km"].mean()),
                "tf_mean_h": tf,
                "tf_std_h": tfs,
                "fuel_mean_kg": fu,
                "fuel_std_kg": fus,
                "dv_scp_ms": float(g["dv_scp_ms"].mean()),
                "dv_bal_ms": float(g["dv_bal_ms"].mean()),
                "delta_pct": float(g["delta_pct"].mean()),
                "iterations": float(g["iterations"].mean()),
                "n_seeds": int(len(g)),
                "converged": int(g["converged"].sum()),
            }
        )
    return pd.DataFrame(rows, columns=TABLE3_COLUMNS)


def table3_vs_paper(t3: pd.DataFrame, paper_t3: Mapping[str, Mapping[str, Any]]) -> pd.DataFrame:
    """Table III beside the paper's row of each mission, with differences (ours - paper)."""
    pairs = [
        ("d_km", "d_km"),
        ("tf_mean_h", "tf_h"),
        ("tf_std_h", "tf_std_h"),
        ("fuel_mean_kg", "fuel_kg"),
        ("fuel_std_kg", "fuel_std_kg"),
        ("dv_scp_ms", "dv_scp_ms"),
        ("dv_bal_ms", "dv_bal_ms"),
        ("delta_pct", "delta_pct"),
        ("iterations", "iterations"),
    ]
    out = []
    for _, r in t3.iterrows():
        p = paper_t3.get(r["mission"], {})
        row = {"mission": r["mission"], "pair": r["pair"]}
        for ours, theirs in pairs:
            v, pv = float(r[ours]), float(p[theirs]) if theirs in p else float("nan")
            row[ours], row[f"paper_{ours}"], row[f"diff_{ours}"] = v, pv, v - pv
        out.append(row)
    return pd.DataFrame(out)


_HEAD = ["ID", "Pair", "d (km)", "t_f (h)", "Fuel (kg)", "ΔV_SCP (m/s)", "ΔV_bal (m/s)", "Δ (%)", "Iters"]


def _cells(r: pd.Series, latex: bool) -> list[str]:
    arrow = "$\\to$" if latex else "→"
    neg = (lambda s: f"${s}$" if s.startswith("-") else s) if latex else (lambda s: s)
    return [
        r["mission"],
        str(r["pair"]).replace("->", arrow),
        f"{r['d_km']:.1f}",
        format_pm(r["tf_mean_h"], r["tf_std_h"], 2, latex),
        format_pm(r["fuel_mean_kg"], r["fuel_std_kg"], 3, latex),
        f"{r['dv_scp_ms']:.1f}",
        f"{r['dv_bal_ms']:.1f}",
        neg(f"{r['delta_pct']:.1f}"),
        f"{r['iterations']:.1f}",
    ]


def render_markdown(t3: pd.DataFrame) -> str:
    """Table III as a Markdown table (paper formatting)."""
    lines = ["| " + " | ".join(_HEAD) + " |", "|" + "|".join(["---"] * len(_HEAD)) + "|"]
    lines += ["| " + " | ".join(_cells(r, False)) + " |" for _, r in t3.iterrows()]
    return "\n".join(lines) + "\n"


def render_latex(t3: pd.DataFrame, n_seeds: int | None = None) -> str:
    """Table III as a LaTeX ``tabular`` (paper formatting)."""
    head = [
        "ID",
        "Pair",
        "$d$ (km)",
        "$t_f$ (h)",
        "Fuel (kg)",
        "$\\Delta V_{\\mathrm{SCP}}$ (m/s)",
        "$\\Delta V_{\\mathrm{bal}}$ (m/s)",
        "$\\Delta$ (\\%)",
        "Iters",
    ]
    n = n_seeds if n_seeds is not None else (int(t3["n_seeds"].max()) if len(t3) else 0)
    lines = [
        "\\begin{table*}[t]",
        "\\centering",
        f"\\caption{{Per-Mission Results Across {n} Seeds ({int(t3['n_seeds'].sum())} Runs)}}",
        "\\label{tab:results}",
        "\\begin{tabular}{clccccccc}",
        "\\hline",
        " & ".join(head) + " \\\\",
        "\\hline",
    ]
    lines += [" & ".join(_cells(r, True)) + " \\\\" for _, r in t3.iterrows()]
    lines += ["\\hline", "\\end{tabular}", "\\end{table*}"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------- summary
def _fig(section: str, key: str, desc: str, unit: str, value: Any, paper: Any = None) -> dict:
    v = float(value) if value is not None and not isinstance(value, str) else value
    p = float(paper) if isinstance(paper, (int, float)) and not isinstance(paper, bool) else None
    diff = v - p if isinstance(v, float) and p is not None and np.isfinite(v) else None
    return {
        "section": section,
        "figure": key,
        "description": desc,
        "unit": unit,
        "value": v,
        "paper": p if p is not None else paper,
        "difference": diff,
    }


@dataclass(frozen=True)
class _Catalog:
    """What the summary figures are computed from: the catalog (one row per (mission, seed) at the selected
    t_f), every sweep solve, the paper's Sec. IV-A (``pc``) and IV-C (``ps``) figures, the number of
    missions of the paper's Table III, the propellant budget (kg), d_safe (km), the iteration cap and the
    tolerance of an active clearance constraint (km)."""

    catalog: pd.DataFrame
    points: pd.DataFrame
    pc: Mapping[str, Any]
    ps: Mapping[str, Any]
    paper_missions: int
    budget_kg: float
    d_safe_km: float
    max_iterations: int
    active_tol_km: float

    @property
    def n_missions(self) -> int:
        return int(self.catalog["mission"].nunique())

    def complete_seed_totals(self) -> pd.Series:
        """Catalog fuel total (kg) of every seed that holds all missions."""
        per_seed = self.catalog.groupby("seed")["fuel_kg"].agg(["sum", "count"])
        return per_seed[per_seed["count"] == self.n_missions]["sum"]


_PAPER = object()  # marker: the paper's value of the same key (pc for Sec. IV-A, ps for Sec. IV-C)


def _figs(c: _Catalog, rows: Sequence[tuple]) -> list[dict]:
    """Summary rows from ``(section, key, description, unit, value[, paper])`` specs; a missing paper entry
    means the paper's value of the same key."""
    out = []
    for section, key, desc, unit, value, *paper in rows:
        ref = paper[0] if paper else _PAPER
        if ref is _PAPER:
            ref = (c.ps if section == "IV-C" else c.pc).get(key)
        out.append(_fig(section, key, desc, unit, value, ref))
    return out


def _fuel_figures(c: _Catalog) -> list[dict]:
    """Runs, mean fuel per hop, the catalog total over seeds and the per-seed totals (Sec. IV-A, IV-C)."""
    complete = c.complete_seed_totals()
    tot, tot_sd = mean_std(complete.to_numpy())
    rows: list[tuple] = [
        ("IV-A", "runs", "(mission, seed) runs in the catalog", "1", len(c.catalog), None),
        ("IV-A", "mean_fuel_per_hop_kg", "mean fuel per hop", "kg", c.catalog["fuel_kg"].mean()),
        ("IV-A", "total_fuel_kg", f"catalog total ({c.n_missions} missions), mean over seeds", "kg", tot),
        ("IV-A", "total_fuel_std_kg", "catalog total, std over seeds", "kg", tot_sd),
    ]
    rows += [("IV-A", f"total_fuel_seed{int(s)}_kg", f"catalog total, seed {int(s)}", "kg", v, None)
             for s, v in complete.items()]
    if len(complete):
        rows += [
            ("IV-C", "per_seed_total_min_kg", "smallest per-seed catalog total", "kg", complete.min()),
            ("IV-C", "per_seed_total_max_kg", "largest per-seed catalog total", "kg", complete.max()),
            ("IV-C", "per_seed_spread_pct", "(max - min) / mean of the per-seed totals", "%",
             (complete.max() - complete.min()) / complete.mean() * 100),
        ]
    return _figs(c, rows)


def _tour_figures(c: _Catalog) -> list[dict]:
    """The paper's multi-hop tour (``catalog.tour_missions``): fuel over seeds and its budget share."""
    tour = list(c.pc.get("tour_missions", []))
    if not tour:
        return []
    have = [m for m in tour if m in set(c.catalog["mission"])]
    label = "->".join(tour)
    if len(have) != len(tour):
        missing = sorted(set(tour) - set(have))
        return _figs(c, [("IV-A", "tour_fuel_kg", f"tour {label}: missions {missing} not in this campaign",
                          "kg", float("nan"))])
    tours = c.catalog[c.catalog["mission"].isin(tour)].groupby("seed")["fuel_kg"].agg(["sum", "count"])
    tm, tsd = mean_std(tours[tours["count"] == len(tour)]["sum"].to_numpy())
    return _figs(c, [
        ("IV-A", "tour_fuel_kg", f"tour {label} ({'+'.join(tour)}), mean over seeds", "kg", tm),
        ("IV-A", "tour_fuel_std_kg", "tour fuel, std over seeds (paper: identical on all seeds)", "kg",
         tsd, 0.0),
        ("IV-A", "tour_budget_pct", f"tour fuel / propellant budget ({c.budget_kg:g} kg)", "%",
         tm / c.budget_kg * 100),
    ])


def _dv_figures(c: _Catalog) -> list[dict]:
    """Delta-V of the SCP solutions against the flat-body ballistic hop, over missions (seed means)."""
    by_m = c.catalog.groupby("mission", sort=False)[["dv_scp_ms", "dv_bal_ms", "delta_pct"]].mean()
    cheaper = int((by_m["dv_scp_ms"] < by_m["dv_bal_ms"]).sum())
    paper_cheaper = c.pc.get("missions_cheaper_than_ballistic")
    paper_share = 100.0 * paper_cheaper / c.paper_missions if paper_cheaper is not None and c.paper_missions \
        else None
    return _figs(c, [
        ("IV-A", "mean_dv_scp_ms", "mean Delta-V_SCP over missions (seed means)", "m/s",
         by_m["dv_scp_ms"].mean()),
        ("IV-A", "mean_dv_bal_ms", "mean Delta-V_bal over missions", "m/s", by_m["dv_bal_ms"].mean()),
        ("IV-A", "mean_reduction_pct", "mean per-mission reduction, -mean(Delta)", "%",
         -by_m["delta_pct"].mean()),
        ("IV-A", "missions_cheaper_than_ballistic",
         f"missions with Delta-V_SCP < Delta-V_bal (of {c.n_missions})", "1", cheaper),
        ("IV-A", "share_cheaper_pct", "share of missions cheaper than ballistic", "%",
         cheaper / c.n_missions * 100, paper_share),
    ])


def _iteration_figures(c: _Catalog) -> list[dict]:
    """SCP iterations over every sweep solve, and the share at the iteration cap."""
    it = c.points["iterations"].astype(float)
    cap = c.points[it >= c.max_iterations]
    where = ", ".join(sorted({f"{r.mission} at {r.tf_h:g} h" for r in cap.itertuples()})) or "none"
    n_s = c.catalog["seed"].nunique()
    return _figs(c, [
        ("IV-A", "sweep_solves", f"sweep-point solves ({c.n_missions} missions x {n_s} seeds x t_f grid)",
         "1", len(c.points)),
        ("IV-A", "iterations_median", "SCP iterations over all sweep solves, median", "1", it.median()),
        ("IV-A", "iterations_mean", "SCP iterations over all sweep solves, mean", "1", it.mean()),
        ("IV-A", "iterations_max", "SCP iterations over all sweep solves, max", "1", it.max()),
        ("IV-A", "at_cap_pct", f"share of sweep solves at the {c.max_iterations}-iteration cap ({where})",
         "%", len(cap) / max(len(c.points), 1) * 100),
    ]) + _not_converged_figures(c)


def _not_converged_figures(c: _Catalog) -> list[dict]:
    """The sweep solves that did not converge, counted and named with their status."""
    if "converged" not in c.points:
        return []
    failed = c.points[~c.points["converged"].astype(bool)]
    which = "; ".join(f"{r.mission} seed {r.seed} at {r.tf_h:g} h: {r.status}" for r in failed.itertuples())
    desc = f"sweep solves that did not converge ({which or 'none'})"
    return _figs(c, [("IV-A", "sweep_not_converged", desc, "1", len(failed), None)])


def _clearance_figures(c: _Catalog) -> list[dict]:
    """Convergence of the selected solutions, active clearance constraints, the worst cruise clearance and
    the deterministic missions (Sec. IV-A, IV-C)."""
    cat = c.catalog
    med = cat.groupby("mission", sort=False)["min_clearance_km"].median()
    active = med[med <= c.d_safe_km + c.active_tol_km]
    worst = cat.iloc[int(np.argmin(cat["min_clearance_km"].to_numpy()))]
    det = sum(1 for _, g in cat.groupby("mission", sort=False)
              if g["tf_h"].nunique() == 1 and g["fuel_kg"].max() - g["fuel_kg"].min() < 0.01)
    return _figs(c, [
        ("IV-A", "selected_converged_pct", "selected solutions that converged", "%",
         cat["converged"].mean() * 100, 100.0),
        ("IV-A", "active_clearance_missions",
         f"missions with median min cruise clearance within {c.active_tol_km * 1000:g} m of d_safe "
         f"({', '.join(active.index) or 'none'})", "1", len(active)),
        ("IV-A", "min_clearance_m", f"minimum exact cruise clearance of the selected trajectories "
         f"({worst['mission']} seed {int(worst['seed'])})", "m", 1000 * worst["min_clearance_km"]),
        ("IV-C", "deterministic_missions", "missions with identical t_f and fuel spread < 0.01 kg over seeds",
         "1", det),
    ])


def summary(
    catalog: pd.DataFrame,
    points: pd.DataFrame,
    paper: Mapping[str, Any],
    spacecraft: Spacecraft,
    d_safe_km: float,
    max_iterations: int,
    active_tol_km: float = 1.0e-3,
) -> pd.DataFrame:
    """The Sec. IV-A (and IV-C seed-total) figures of a catalog, each beside the paper's value.

    catalog: one row per (mission, seed) at the selected t_f; points: every sweep solve; paper: the
    config's ``paper`` section (its ``catalog`` and ``seeds`` figures; shares of missions are over the
    missions of its ``table3``); spacecraft: its masses kg; d_safe_km km.  A mission's clearance constraint
    counts as active when the median over seeds of its minimum cruise clearance is within ``active_tol_km``
    (km) of ``d_safe_km`` (or below it).
    """
    c = _Catalog(
        catalog=catalog,
        points=points,
        pc=dict(paper.get("catalog", {})),
        ps=dict(paper.get("seeds", {})),
        paper_missions=len(paper.get("table3", {})),
        budget_kg=float(spacecraft.m_wet_kg) - float(spacecraft.m_dry_kg),
        d_safe_km=float(d_safe_km),
        max_iterations=int(max_iterations),
        active_tol_km=float(active_tol_km),
    )
    figs: list[dict] = []
    for group in (_fuel_figures, _tour_figures, _dv_figures, _iteration_figures, _clearance_figures):
        figs += group(c)
    return pd.DataFrame(
        figs, columns=["section", "figure", "description", "unit", "value", "paper", "difference"]
    )


def _md_table(df: pd.DataFrame) -> str:
    return markdown_table(df, blank_missing=True) + "\n"


def _atomic_text(path: str | os.PathLike, text: str) -> None:
    write_text(path, text)


def write_tables(
    catalog_path: str | os.PathLike,
    points_path: str | os.PathLike,
    paper: Mapping[str, Any],
    spacecraft: Spacecraft,
    d_safe_km: float,
    max_iterations: int,
    outputs: Mapping[str, str],
) -> None:
    """Write Table III (``csv``, ``md``, ``tex``; plus ``table3_vs_paper.csv`` beside the CSV) and the
    summary (``summary`` CSV, ``summary_md``) from the catalog and sweep-point tables."""
    cat, _ = read_parquet(catalog_path)
    pts, _ = read_parquet(points_path)
    t3 = table3(cat)
    forms = sorted({str(f) for f in pts["formulation"]}) if "formulation" in pts else []
    head = f"Formulation: {', '.join(forms) or 'not recorded'} (scp.formulation; README: two formulations)"
    head += "\n\n"
    _atomic_text(outputs["csv"], t3.to_csv(index=False, float_format="%.6g"))
    vs = table3_vs_paper(t3, paper.get("table3", {}))
    _atomic_text(
        Path(outputs["csv"]).with_name("table3_vs_paper.csv"), vs.to_csv(index=False, float_format="%.6g")
    )
    _atomic_text(outputs["md"], head + render_markdown(t3))
    _atomic_text(outputs["tex"], render_latex(t3))
    sm = summary(cat, pts, paper, spacecraft, d_safe_km, max_iterations)
    _atomic_text(outputs["summary"], sm.to_csv(index=False, float_format="%.6g"))
    _atomic_text(outputs["summary_md"], head + _md_table(sm))
    log.info("Table III: %d missions; summary: %d figures", len(t3), len(sm))


# ---------------------------------------------------------------------------------------- benchmarks
def benchmark_table(bench_dir: str | os.PathLike) -> pd.DataFrame:
    """Per rule: jobs, wall seconds (total, mean, max, share of all), CPU seconds and peak RSS (MB), from the
    Snakemake benchmark files ``<bench_dir>/<rule>[/...].tsv``."""
    rows = []
    root = Path(bench_dir)
    for f in sorted(glob.glob(str(root / "**" / "*.tsv"), recursive=True)):
        rel = Path(f).relative_to(root)
        rule = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        b = pd.read_csv(f, sep="\t")
        if b.empty:
            continue
        r = b.iloc[-1]
        rows.append(
            {
                "rule": rule,
                "s": float(r["s"]),
                "cpu_s": float(r.get("cpu_time", float("nan"))),
                "max_rss_mb": pd.to_numeric(r.get("max_rss", float("nan")), errors="coerce"),
            }
        )
    cols = ["rule", "jobs", "total_s", "mean_s", "max_s", "share_pct", "cpu_s", "max_rss_mb"]
    if not rows:
        return pd.DataFrame(columns=cols)
    df = pd.DataFrame(rows)
    g = (
        df.groupby("rule")
        .agg(
            jobs=("s", "size"),
            total_s=("s", "sum"),
            mean_s=("s", "mean"),
            max_s=("s", "max"),
            cpu_s=("cpu_s", "sum"),
            max_rss_mb=("max_rss_mb", "max"),
        )
        .reset_index()
    )
    g["share_pct"] = g["total_s"] / g["total_s"].sum() * 100
    return g.sort_values("total_s", ascending=False)[cols].reset_index(drop=True)


OPTIMIZE_RULE = "optimize"  # the rule of the per-mission chain jobs (workflow/rules/optimize.smk)
_OVERHEAD_KEYS = ("startup_s", "warmstart_s", "bo_s", "sweep_step_s", "import_s", "load_s", "sweep_s",
                  "first_iteration_extra_s", "iter_s", "solver_s", "select_s")
_STEPS = (("start-up", "startup_s", "process start to the script body: interpreter, Snakemake preamble, "
           "hoplib imports"),
          ("warm start", "warmstart_s", "shape and gravity, BO warm start, its file"),
          ("sweep", "sweep_step_s", "solver imports, shape/grid/surface indexes, the t_f sweep, its files"),
          ("select", "select_s", "front from the sweep files, utopia selection"),
          ("other", "other_s", "the rest of the wall time: the selection's writes, exit, job wrapper"))


def overhead_table(bench_dir: str | os.PathLike, front_files: Sequence[str | os.PathLike]) -> pd.DataFrame:
    """Per optimize job (the chains of one mission, every seed in one process): benchmark wall time vs the
    library's own timing in the fronts' metadata (``job_timing``, :func:`hoplib.steps.optimize.run_chain`),
    summed over the job's seeds.

    Columns (s): ``seeds`` (how many fronts), ``solved`` (seeds whose sweep was solved, not shared);
    ``bench_s`` (Snakemake, whole job, ``<bench_dir>/optimize/<mission>.tsv``); the steps ``startup_s``
    (process start to script body: interpreter, preamble, hoplib imports), ``warmstart_s``,
    ``sweep_step_s``, ``select_s`` and ``other_s`` (bench_s less the steps); within them ``bo_s`` (the
    library's BO warm starts), ``import_s`` (the solver stack), ``load_s`` (shape, gravity, warm start),
    ``sweep_s`` (the library's t_f sweeps, including one-time solver set-up and numba JIT/cache loads,
    estimated by ``first_iteration_extra_s``), ``iter_s`` (sum of the SCP iterations' own timing),
    ``solver_s`` (sum of the conic solves); ``overhead_s = bench_s - bo_s - sweep_s`` (start-up, imports,
    loading, writing, selection, exit) and its share of ``bench_s``.  A job whose fronts lack
    ``job_timing`` gives nan.
    """
    per_front = []
    for f in front_files:
        _, md = read_parquet(f)
        jt = dict(md.get("job_timing", {}))
        row = {"mission": md["mission"], "seed": int(md["seed"]),
               **{k: float(jt.get(k, float("nan"))) for k in _OVERHEAD_KEYS}}
        row["solved"] = float(jt.get("n_solves", float("nan"))) > 0
        per_front.append(row)
    cols = ["mission", "seeds", "solved", "bench_s", *_OVERHEAD_KEYS]
    rows = []
    for mission, g in pd.DataFrame(per_front, columns=["mission", "seed", "solved", *_OVERHEAD_KEYS]).groupby(
            "mission", sort=True):
        bf = Path(bench_dir) / OPTIMIZE_RULE / f"{mission}.tsv"
        bench = float(pd.read_csv(bf, sep="\t").iloc[-1]["s"]) if bf.is_file() else float("nan")
        sums = {k: float(g[k].sum(min_count=len(g))) for k in _OVERHEAD_KEYS if k not in
                ("warmstart_s", "bo_s", "first_iteration_extra_s")}
        for k in ("warmstart_s", "bo_s", "first_iteration_extra_s"):  # nan when read / not solved
            sums[k] = float(g[k].sum(min_count=1))
        rows.append({"mission": mission, "seeds": len(g), "solved": int(g["solved"].sum()), "bench_s": bench,
                     **sums})
    df = pd.DataFrame(rows, columns=cols)
    steps = df[["startup_s", "warmstart_s", "sweep_step_s", "select_s"]].fillna(0.0).sum(axis=1)
    df["other_s"] = df["bench_s"] - steps
    df["overhead_s"] = df["bench_s"] - df["bo_s"].fillna(0.0) - df["sweep_s"]
    df["overhead_pct"] = df["overhead_s"] / df["bench_s"] * 100
    return df


def step_table(overhead: pd.DataFrame) -> pd.DataFrame:
    """The optimize jobs' wall time per step (:func:`overhead_table`): jobs, total and mean s, share of the
    jobs' benchmark wall time (%), what the step holds."""
    bench = float(overhead["bench_s"].sum())
    rows = [{"step": name, "jobs": int(overhead[col].notna().sum()), "total_s": float(overhead[col].sum()),
             "mean_s": float(overhead[col].mean()) if len(overhead) else float("nan"),
             "share_pct": float(overhead[col].sum()) / bench * 100 if bench > 0 else float("nan"),
             "holds": what} for name, col, what in _STEPS]
    return pd.DataFrame(rows)


def write_benchmark_report(
    bench_dir: str | os.PathLike,
    front_files: Sequence[str | os.PathLike],
    csv_out: str | os.PathLike,
    md_out: str | os.PathLike,
    overhead_out: str | os.PathLike,
) -> None:
    """``benchmarks.csv`` / ``.md`` (per rule; the md also per step of the optimize jobs) and
    ``overhead.csv`` (per optimize job, from the fronts' ``job_timing``), with totals in the md."""
    bt = benchmark_table(bench_dir)
    ov = overhead_table(bench_dir, front_files)
    _atomic_text(csv_out, bt.to_csv(index=False, float_format="%.6g"))
    _atomic_text(overhead_out, ov.to_csv(index=False, float_format="%.6g"))
    tot = ov[["bench_s", "bo_s", "sweep_s", "iter_s", "solver_s", "first_iteration_extra_s", "import_s",
              "load_s", "overhead_s"]].sum()
    share = tot["overhead_s"] / tot["bench_s"] * 100 if tot["bench_s"] > 0 else float("nan")
    text = (
        "# Where the campaign's time goes\n\nPer rule, from the Snakemake benchmark files:\n\n"
        + _md_table(bt)
        + f"\nPer step of the {len(ov)} {OPTIMIZE_RULE} jobs (warm start, sweep and selection of every seed "
        f"of one mission in one process; {int(ov['seeds'].sum())} seeds, {int(ov['solved'].sum())} sweeps "
        "solved, the others shared with a seed of the same warm start; the library's own timing in the "
        "fronts' metadata):\n\n"
        + _md_table(step_table(ov))
    )
    text += (
        f"\nOf the {OPTIMIZE_RULE} jobs' benchmark wall {tot['bench_s']:.1f} s, the library's BO warm starts "
        f"took {tot['bo_s']:.1f} s and its sweeps {tot['sweep_s']:.1f} s (SCP iterations "
        f"{tot['iter_s']:.1f} s, conic solves {tot['solver_s']:.1f} s; first iteration beyond the median, "
        f"one-time set-up and JIT loads, {tot['first_iteration_extra_s']:.1f} s); solver imports "
        f"{tot['import_s']:.1f} s, loading sweep inputs {tot['load_s']:.1f} s. Outside the library's warm "
        f"start and sweep: {tot['overhead_s']:.1f} s = {share:.1f}% of the jobs' wall time (per job: "
        "overhead.csv).\n"
    )
    _atomic_text(md_out, text)
    log.info("benchmarks: %d rules; optimize-job overhead %.1f%%", len(bt), share)
