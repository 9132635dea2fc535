"""Result figures of the paper (Sec. IV), matplotlib Agg PNG.

- catalog on the Eros mesh (one seed, 3-D trisurf);  - the four P2 departures;
- M02's basins in x-z (seeds coloured by the basin found by :func:`hoplib.mission.basins.cluster_basins`);
- M02's Pareto fronts for two seeds (one per basin when there are two), selections starred;
- M13's clearance profile against d_safe;  - straight line vs Bezier warm start for M02;
and, for the report, the data-rich versions: the Pareto fronts of every mission (small multiples), the
Monte Carlo miss distribution (histogram, 99.7th percentile marked) and the clearance profile of every
selected trajectory against d_safe (small multiples).

A figure whose mission is not part of the campaign is drawn as a panel saying so.
Lengths in km, times in h, clearances in m, fuel in kg.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hoplib.config import SCPSettings  # noqa: E402

__all__ = ["render_all", "render_report_figures", "write_results_readme"]


def _missing(path, what: str) -> None:
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.axis("off")
    ax.text(0.5, 0.5, f"{what}\nis not part of this campaign", ha="center", va="center")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _body3d(ax, shape, alpha=0.25):
    v, f = shape.vertices, shape.faces
    ax.plot_trisurf(v[:, 0], v[:, 1], v[:, 2], triangles=f, color="0.75", alpha=alpha, linewidth=0.0,
                    shade=True)
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_zlabel("z (km)")
    ext = np.max(np.abs(v)) * 1.05
    ax.set_xlim(-ext, ext)
    ax.set_ylim(-ext, ext)
    ax.set_zlim(-ext / 2, ext / 2)
    ax.set_box_aspect((2, 2, 1))  # equal scale on the three axes


def _traj3d(ax, tr, color, label=None):
    r = tr.r
    ax.plot(r[:, 0], r[:, 1], r[:, 2], color=color, lw=1.4, label=label)
    ax.scatter(*r[0], color="green", s=18, depthshade=False)
    ax.scatter(*r[-1], color="red", s=18, depthshade=False)


def catalog_figure(path, shape, trajs, seed: int) -> None:
    """All missions of one seed on the mesh."""
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    _body3d(ax, shape)
    cmap = plt.get_cmap("tab10")
    for i, tr in enumerate(sorted(trajs, key=lambda t: t.mission_id)):
        _traj3d(ax, tr, cmap(i % 10))
    ax.set_title(f"Hop catalog on 433 Eros, seed {seed} ({len(trajs)} missions)")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def p2_figure(path, shape, trajs) -> None:
    dep = [t for t in trajs if str(t.meta.get("origin", "")) == "P2"]
    if not dep:
        _missing(path, "No mission departing P2")
        return
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    _body3d(ax, shape)
    cols = {"P3": "tab:orange", "P4": "tab:purple", "P5": "tab:green", "P1": "tab:blue"}
    for tr in sorted(dep, key=lambda t: t.mission_id):
        tgt = str(tr.meta.get("target", ""))
        _traj3d(ax, tr, cols.get(tgt, "k"), f"{tr.mission_id} P2->{tgt}")
    ax.scatter(*dep[0].r[0], s=80, color="k", depthshade=False)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Transfers departing P2 (-x long-axis tip)")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def basins_figure(path, shape, trajs, mission="M02") -> None:
    from hoplib.mission.basins import cluster_basins, mid_arc

    ts = sorted([t for t in trajs if t.mission_id == mission], key=lambda t: t.seed)
    if not ts:
        _missing(path, mission)
        return
    lab = cluster_basins(np.array([mid_arc(t.r) for t in ts]))
    fig, ax = plt.subplots(figsize=(8, 4.5))
    v = shape.vertices
    ax.scatter(v[:, 0], v[:, 2], s=1, color="0.8", zorder=0)
    cmap = plt.get_cmap("tab10")
    for t, b in zip(ts, lab, strict=True):
        ax.plot(t.r[:, 0], t.r[:, 2], color=cmap(int(b)), lw=1.2,
                label=f"seed {t.seed}: basin {b}, {t.fuel_kg:.2f} kg")
        m = mid_arc(t.r)
        ax.plot(m[0], m[2], "o", color=cmap(int(b)), ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("z (km)")
    ax.set_title(f"{mission}: converged trajectories of all seeds (x-z), {int(lab.max()) + 1} basin(s)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def pareto_figure(path, fronts, trajs, mission="M02") -> None:
    from hoplib.mission.basins import cluster_basins, mid_arc

    fr = {int(df["seed"].iloc[0]): df for df in fronts if len(df) and str(df["mission"].iloc[0]) == mission}
    if not fr:
        _missing(path, mission)
        return
    ts = sorted([t for t in trajs if t.mission_id == mission], key=lambda t: t.seed)
    seeds = sorted(fr)
    pick = seeds[:2]
    if len(ts) > 1:
        lab = cluster_basins(np.array([mid_arc(t.r) for t in ts]))
        if lab.max() > 0:  # one seed of each of the two first basins
            pick = [ts[int(np.flatnonzero(lab == 0)[0])].seed, ts[int(np.flatnonzero(lab == 1)[0])].seed]
    fig, ax = plt.subplots(figsize=(6, 4))
    for s, c in zip(pick, ("tab:red", "tab:blue"), strict=False):
        df = fr[s].sort_values("tf_h")
        ok = df["converged"].astype(bool)
        ax.plot(df["tf_h"][ok], df["fuel_kg"][ok], "o-", color=c, label=f"seed {s}")
        sel = df[df["selected"].astype(bool)]
        ax.plot(sel["tf_h"], sel["fuel_kg"], "*", color=c, ms=16, mec="k")
    ax.set_xlabel("time of flight $t_f$ (h)")
    ax.set_ylabel("fuel (kg)")
    ax.set_title(f"{mission} Pareto fronts (stars: utopia selection)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def clearance_figure(path, shape, trajs, seed: int, d_safe_km: float, mission="M13") -> None:
    from hoplib.dynamics.tracker import reference_at, reference_from_solution
    from hoplib.models.geometry import signed_clearance

    ts = [t for t in trajs if t.mission_id == mission and t.seed == seed]
    if not ts:
        _missing(path, f"{mission} seed {seed}")
        return
    tr = ts[0]
    ref = reference_from_solution(tr)
    T = np.linspace(ref.t0_s, ref.tf_s, ref.n_intervals * 10 + 1)
    dense = signed_clearance(shape, reference_at(ref, T)[:, :3]) * 1e3
    node = signed_clearance(shape, tr.r) * 1e3
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.plot(T / 3600, dense, color="tab:blue", lw=1, label="between nodes (Hermite)")
    ax.plot(tr.t / 3600, node, ".", color="tab:blue", ms=2, label="SCP nodes")
    ax.axhline(d_safe_km * 1e3, color="tab:red", ls="--", label=f"$d_{{safe}}$ = {d_safe_km * 1e3:.0f} m")
    ax.set_yscale("symlog", linthresh=100)
    ax.set_xlabel("t (h)")
    ax.set_ylabel("clearance (m)")
    cr = np.asarray(tr.cruise, bool)
    ax.set_title(f"{mission} seed {seed}: clearance profile (min cruise node {node[cr].min():.1f} m)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def ablation_figure(path, shape, warmstarts, mission="M02") -> None:
    from hoplib.models.geometry import signed_clearance

    ws = [w for w in warmstarts if w[1].get("mission") == mission]
    if not ws:
        _missing(path, mission)
        return
    df, md = ws[0]
    rb = df[["x", "y", "z"]].to_numpy()
    r0, rf = rb[0], rb[-1]
    line = r0 + (rf - r0) * np.linspace(0, 1, len(rb))[:, None]
    pen_l = max(0.0, -float(signed_clearance(shape, line).min()))
    pen_b = max(0.0, -float(signed_clearance(shape, rb).min()))
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    _body3d(ax, shape, alpha=0.3)
    ax.plot(*line.T, color="tab:red", lw=2, label=f"straight line (max penetration {pen_l:.2f} km)")
    ax.plot(*rb.T, color="tab:green", lw=2, label=f"BO Bezier (max penetration {pen_b:.2f} km)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{mission}: straight-line vs physics-informed BO initialization (seed {md.get('seed')})")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def render_all(selected_files, front_files, warmstart_files, shape_path, outputs: dict, seed: int,
               scp: SCPSettings) -> None:
    """Render every figure; ``outputs`` maps catalog, p2, basins, pareto, clearance, ablation to PNG paths;
    scp: the SCP settings (the clearance figure marks ``d_safe_km``, km)."""
    from hoplib.io import read_parquet
    from hoplib.models.body import load_shape
    from hoplib.studies import read_trajectory

    shape = load_shape(shape_path)
    trajs = [read_trajectory(f) for f in selected_files]
    seed_trajs = [t for t in trajs if t.seed == seed]
    fronts = [read_parquet(f)[0] for f in front_files]
    wss = [read_parquet(f) for f in warmstart_files]
    for p in outputs.values():
        Path(p).parent.mkdir(parents=True, exist_ok=True)
    catalog_figure(outputs["catalog"], shape, seed_trajs, seed)
    p2_figure(outputs["p2"], shape, seed_trajs)
    basins_figure(outputs["basins"], shape, trajs)
    pareto_figure(outputs["pareto"], fronts, trajs)
    clearance_figure(outputs["clearance"], shape, trajs, seed, float(scp.d_safe_km))
    ablation_figure(outputs["ablation"], shape, wss)


_DESCR = {
    "table3": "Table III: per-mission results across seeds",
    "summary": "Sec. IV-A catalog figures beside the paper",
    "benchmarks": "wall time per rule",
    "overhead": "optimize-job steps and start-up overhead",
    "montecarlo": "closed-loop Monte Carlo per (mission, seed)",
    "montecarlo_summary": "closed-loop Monte Carlo beside the paper (Sec. IV-D)",
    "ablation": "warm-start ablation per mission (Sec. IV-B)",
    "ablation_summary": "warm-start ablation beside the paper",
    "seeds": "seed sensitivity and basins per mission (Sec. IV-C)",
    "seeds_totals": "per-seed catalog totals",
    "seeds_summary": "seed sensitivity beside the paper (with the portfolio: corridors, best-of-portfolio)",
    "portfolio": "best-of-portfolio catalog (multi-start, beyond the paper) beside the paper protocol's",
    "portfolio_corridors": "corridors per mission over every seed and warm-start candidate",
    "portfolio_envelope": "multi-start front per mission: every corridor over the t_f grid, its utopia point",
    "perturbation": "target perturbation per (mission, seed) (Sec. IV-D)",
    "perturbation_summary": "target perturbation beside the paper",
    "reprojection": "re-projection pass: clearance before/after, audit mesh",
    "reprojection_summary": "re-projection beside the paper",
    "catalog_seed0": "the catalog on the Eros mesh",
    "p2_departures": "the four P2 departures",
    "m02_basins_xz": "M02 basins in x-z",
    "m02_pareto": "M02 Pareto fronts for two seeds",
    "m13_clearance": "M13 clearance profile against d_safe",
    "m02_line_vs_bezier": "straight line vs Bezier warm start, M02",
    "pareto_grid": "Pareto fronts of every mission and seed",
    "miss_histogram": "Monte Carlo miss distribution, 99.7th percentile marked",
    "clearance_grid": "clearance profile of every selected trajectory against d_safe",
    "viewer": "the interactive 3-D viewer (viewer.html) as headless Chromium opens it",
}


def write_results_readme(path) -> None:
    """results/README.md indexing the tables (results/tables/*.md|csv) and figures (results/figures/*.png)
    present next to it, and the study Parquet files."""
    root = Path(path).parent
    lines = ["# Results", "", "Generated by the workflow; units are in each Parquet schema and table header.",
             ""]
    lines += ["## Tables", ""]
    for f in sorted((root / "tables").glob("*.csv")):
        md = f.with_suffix(".md")
        link = f"[{md.name}](tables/{md.name})" if md.exists() else ""
        lines.append(f"- `tables/{f.name}` {link} -- {_DESCR.get(f.stem, '')}")
    lines += ["", "## Figures", ""]
    for f in sorted((root / "figures").glob("*.png")):
        lines.append(f"- [{f.name}](figures/{f.name}) -- {_DESCR.get(f.stem, '')}")
    lines += ["", "## Study tables (Parquet)", ""]
    for f in sorted(root.glob("*.parquet")):
        lines.append(f"- `{f.name}`")
    Path(path).write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------------ data-rich report figures
def _grid(n: int, ncols: int = 5, panel=(2.6, 2.1)):
    """A figure of ceil(n / ncols) x ncols small panels (unused ones hidden); (fig, flat axes)."""
    ncols = max(1, min(ncols, n))
    nrows = int(np.ceil(n / ncols))
    fig, axs = plt.subplots(nrows, ncols, figsize=(max(7.0, panel[0] * ncols), panel[1] * nrows + 0.8),
                            squeeze=False, constrained_layout=True)
    flat = axs.ravel()
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat


def pareto_grid_figure(path, fronts, paper_table3: dict | None = None) -> dict:
    """Small multiples, one panel per mission: the fuel (kg) against t_f (h) front of every seed
    (converged solves; stars: the utopia selection), and the paper's Table III selection (black cross,
    t_f and fuel means) where ``paper_table3`` gives one.  Returns {mission: seeds drawn}."""
    by = {}
    for df in fronts:
        if len(df):
            by.setdefault(str(df["mission"].iloc[0]), []).append(df)
    if not by:
        _missing(path, "No Pareto front")
        return {}
    missions = sorted(by)
    fig, axs = _grid(len(missions))
    cmap = plt.get_cmap("tab10")
    for ax, m in zip(axs, missions, strict=False):
        for df in sorted(by[m], key=lambda d: int(d["seed"].iloc[0])):
            s = int(df["seed"].iloc[0])
            df = df.sort_values("tf_h")
            ok = df["converged"].astype(bool).to_numpy()
            ax.plot(df["tf_h"][ok], df["fuel_kg"][ok], ".-", color=cmap(s % 10), lw=0.8, ms=3)
            sel = df[df["selected"].astype(bool)]
            ax.plot(sel["tf_h"], sel["fuel_kg"], "*", color=cmap(s % 10), ms=9, mec="k", mew=0.4)
        p = (paper_table3 or {}).get(m)
        if p:
            ax.plot([p["tf_h"]], [p["fuel_kg"]], "x", color="k", ms=8, mew=1.6)
        ax.set_title(f"{m} {by[m][0]['pair'].iloc[0]}", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.supxlabel("time of flight $t_f$ (h)")
    fig.supylabel("fuel (kg)")
    fig.suptitle("Pareto fronts of every mission, one line per seed\n(stars: utopia selection; "
                 "x: paper Table III)", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return {m: sorted(int(d["seed"].iloc[0]) for d in by[m]) for m in missions}


def miss_histogram_figure(path, runs, paper_p997_m: float | None = None) -> float:
    """Histogram of the closed-loop terminal miss distance (m) of every Monte Carlo run (``runs``:
    DataFrame with ``miss_m``), our 99.7th percentile and maximum marked, the paper's 99.7th
    percentile beside them when given.  Returns our 99.7th percentile, m (NaN without runs)."""
    miss = np.asarray(runs["miss_m"], float) if len(runs) else np.empty(0)
    miss = miss[np.isfinite(miss)]
    if miss.size == 0:
        _missing(path, "No Monte Carlo run")
        return float("nan")
    p997 = float(np.percentile(miss, 99.7))
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.hist(miss, bins=min(80, max(10, miss.size // 50)), color="tab:blue", alpha=0.8)
    ax.axvline(p997, color="tab:red", lw=1.5, label=f"99.7th percentile {p997:.2f} m (ours)")
    ax.axvline(float(miss.max()), color="tab:red", ls=":", lw=1.2, label=f"max {miss.max():.2f} m")
    if paper_p997_m is not None:
        ax.axvline(float(paper_p997_m), color="k", ls="--", lw=1.2,
                   label=f"99.7th percentile {float(paper_p997_m):.1f} m (paper)")
    ax.set_xlabel("terminal miss distance (m)")
    ax.set_ylabel("runs")
    ax.set_title(f"Closed-loop Monte Carlo: miss distance of {miss.size} runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return p997


def clearance_grid_figure(path, trajs, d_safe_km: float) -> dict:
    """Small multiples, one panel per mission: the exact signed clearance (m, log scale) at the SCP
    nodes of every selected trajectory against normalized time t / t_f, d_safe dashed; cruise nodes
    drawn solid, the glide-slope ends (where the clearance goes to 0 at the sites) faint.
    Returns {mission: minimum cruise-node clearance over its seeds, m}."""
    by = {}
    for t in trajs:
        by.setdefault(t.mission_id, []).append(t)
    if not by:
        _missing(path, "No selected trajectory")
        return {}
    missions = sorted(by)
    fig, axs = _grid(len(missions))
    cmap = plt.get_cmap("tab10")
    worst_of = {}
    for ax, m in zip(axs, missions, strict=False):
        worst = np.inf
        for t in sorted(by[m], key=lambda x: x.seed):
            tau = (t.t - t.t[0]) / max(t.tf_s, 1e-9)
            c = np.maximum(np.asarray(t.clearance, float) * 1e3, 0.1)
            cr = np.asarray(t.cruise, bool)
            ax.plot(tau, np.where(cr, c, np.nan), color=cmap(t.seed % 10), lw=0.8)
            ax.plot(tau, np.where(cr, np.nan, c), color=cmap(t.seed % 10), lw=0.6, alpha=0.3)
            if cr.any():
                worst = min(worst, float(np.asarray(t.clearance, float)[cr].min() * 1e3))
        worst_of[m] = worst
        ax.axhline(d_safe_km * 1e3, color="tab:red", ls="--", lw=1)
        ax.set_yscale("log")
        ax.set_ylim(bottom=1.0)
        ax.set_title(f"{m}: min cruise {worst:.0f} m", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.supxlabel("normalized time $t/t_f$")
    fig.supylabel("clearance (m)")
    fig.suptitle(f"Clearance of every selected trajectory (one line per seed)\nagainst "
                 f"$d_{{safe}}$ = {d_safe_km * 1e3:.0f} m (red dashed)", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return worst_of


def render_report_figures(selected_files, front_files, run_files, outputs: dict, d_safe_km: float,
                          paper: dict | None = None) -> None:
    """Workflow step: the report's figures; ``outputs`` maps pareto_grid, miss_histogram, clearance_grid
    to PNG paths; ``paper`` the published numbers (``table3``, ``montecarlo.miss_p997_m``)."""
    from hoplib.io import read_parquet
    from hoplib.studies import concat_tables, read_trajectory

    paper = paper or {}
    for p in outputs.values():
        Path(p).parent.mkdir(parents=True, exist_ok=True)
    pareto_grid_figure(outputs["pareto_grid"], [read_parquet(f)[0] for f in front_files],
                       paper.get("table3"))
    runs, _ = concat_tables(run_files)
    miss_histogram_figure(outputs["miss_histogram"], runs, (paper.get("montecarlo") or {}).get("miss_p997_m"))
    clearance_grid_figure(outputs["clearance_grid"], [read_trajectory(f) for f in selected_files],
                          float(d_safe_km))
