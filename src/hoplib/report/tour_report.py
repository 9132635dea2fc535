"""Tour planner report: ``results/tables/tour.{md,csv}`` and the best tour on the shape
(``results/figures/tour_best.png``, matplotlib Agg) from the planner's tables (:mod:`hoplib.tour`).

The table sets each re-optimized order's summed catalog fuel (every hop at the wet mass) beside its chained
fuel (each leg from the previous leg's final mass), as kg and as % of the propellant budget
m_wet - m_dry, and the paper's fixed tour (Sec. IV-A: P1-P2-P3-P4-P5, 6.06 kg, 20.2 %) beside this
run's.  Lengths km, times h, masses kg, clearances m in the text.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["order_summary", "tour_markdown", "tour_figure", "render_tour"]


def _atomic(path: str | os.PathLike, write) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.part")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def order_summary(tour: pd.DataFrame, budget_kg: float) -> pd.DataFrame:
    """One row per re-optimized order (cheapest chained fuel first): catalog rank, summed catalog fuel
    (kg, %), chained fuel (kg, %), total t_f (h), legs converged, legs passing their solution's audit, and
    the smallest cruise clearance (m); orders with a leg that did not converge last."""
    rows = []
    for order, g in tour.groupby("order", sort=False):
        rows.append(
            {
                "order": order,
                "catalog_rank": int(g["catalog_rank"].iloc[0]),
                "catalog_sum_kg": float(g["order_catalog_fuel_kg"].iloc[0]),
                "catalog_sum_pct": 100.0 * float(g["order_catalog_fuel_kg"].iloc[0]) / budget_kg,
                "chained_kg": float(g["order_fuel_kg"].iloc[0]),
                "chained_pct": 100.0 * float(g["order_fuel_kg"].iloc[0]) / budget_kg,
                "tf_total_h": float(g["tf_h"].sum()),
                "legs": len(g),
                "legs_converged": int(g["converged"].sum()),
                "legs_audit_ok": int(g["audit_ok"].sum()),
                "min_clearance_m": 1000.0 * float(g["min_clearance_km"].min()),
            }
        )
    df = pd.DataFrame(rows)
    failed = df["legs"] - df["legs_converged"]  # fully converged orders first
    return (
        df.assign(_f=failed)
        .sort_values(["_f", "chained_kg", "order"])
        .drop(columns="_f")
        .reset_index(drop=True)
    )


def _md_table(df: pd.DataFrame, fmt: Mapping[str, str]) -> list[str]:
    cols = list(df.columns)
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        out.append(
            "| " + " | ".join(format(r[c], fmt.get(c, "")) if fmt.get(c) else str(r[c]) for c in cols) + " |"
        )
    return out


_FMT = {
    "catalog_sum_kg": ".3f",
    "catalog_sum_pct": ".1f",
    "chained_kg": ".3f",
    "chained_pct": ".1f",
    "tf_total_h": ".2f",
    "min_clearance_m": ".1f",
    "tf_h": ".2f",
    "m_start_kg": ".3f",
    "m_end_kg": ".3f",
    "fuel_kg": ".4f",
    "catalog_fuel_kg": ".4f",
    "min_clearance_m_": ".1f",
}


def _paper_lines(summ: pd.DataFrame, paper: Mapping[str, Any], budget_kg: float, start: str) -> list[str]:
    order = str(paper.get("order", ""))
    if not order:
        return ["The paper's fixed tour is not known to this configuration."]
    head = (
        f"**The paper's order {order}** (Sec. IV-A: summed catalog {paper.get('fuel_kg')} kg, "
        f"{paper.get('budget_pct')} % of the budget): "
    )
    row = summ[summ["order"] == order]
    if row.empty:
        return [head + f"not flown here: it does not visit exactly this tour's sites from {start}."]
    r = row.iloc[0]
    return [
        head + f"summed catalog here {r['catalog_sum_kg']:.3f} kg ({r['catalog_sum_pct']:.1f} %), chained "
        f"{r['chained_kg']:.3f} kg ({r['chained_pct']:.1f} % of the {budget_kg:g} kg budget), "
        f"{r['chained_kg'] - r['catalog_sum_kg']:+.3f} kg from chaining."
    ]


def tour_markdown(
    tour: pd.DataFrame, md: Mapping[str, Any], paper: Mapping[str, Any]
) -> tuple[str, pd.DataFrame]:
    """The tour table as Markdown and the per-order summary (:func:`order_summary`)."""
    budget = float(md["m_wet_kg"]) - float(md["m_dry_kg"])
    summ = order_summary(tour, budget)
    best = summ.iloc[0]
    s = md.get("search", {})
    lines = [
        f"# Tour planner: start {md['start']}, sites {', '.join(md['sites'])}",
        "",
        f"Propellant budget m_wet - m_dry = {md['m_wet_kg']:g} - {md['m_dry_kg']:g} = {budget:g} kg. "
        f"Hop costs at the wet mass: {md.get('hops_from_catalog', 0)} from the catalog (seed "
        f"{md.get('seed')}), {md.get('hops_computed', 0)} computed on the fly. Every leg re-optimized "
        f"from the previous leg's final mass (t_f grid {md.get('tf_grid_h')} h, "
        + (
            "utopia selection at the leg's mass)."
            if md.get("time_budget_h") is None
            else f"per-leg t_f minimising fuel under a {md['time_budget_h']:g} h total)."
        ),
        f"Order search: {s.get('bound')} bound, {s.get('n_orders')} orders from {md['start']}, "
        f"{s.get('expanded')} search nodes expanded, {s.get('pruned')} pruned, "
        f"{1000 * float(s.get('wall_s', float('nan'))):.1f} ms. "
        f"Formulation {md.get('formulation') or '-'}, {md.get('gravity')}. min_clearance_m: minimum exact "
        "clearance over cruise nodes on the mesh the solve used; audit_ok: the solution's own audit "
        "(both as each leg's solution reports them).",
        "",
        *_paper_lines(summ, paper, budget, str(md["start"])),
        "",
        f"**Best order found: {best['order']}** (catalog rank {best['catalog_rank'] or '-'}): chained "
        f"{best['chained_kg']:.3f} kg ({best['chained_pct']:.1f} %), summed catalog "
        f"{best['catalog_sum_kg']:.3f} kg, {best['tf_total_h']:.2f} h, {best['legs_converged']}/"
        f"{best['legs']} legs converged, {best['legs_audit_ok']}/{best['legs']} pass the audit.",
        "",
        "## Orders (catalog rank 0: a reference order outside the K best)",
        "",
    ]
    lines += _md_table(summ, _FMT)
    legs = tour[
        [
            "order",
            "leg",
            "origin",
            "target",
            "mission",
            "hop_source",
            "tf_h",
            "m_start_kg",
            "m_end_kg",
            "fuel_kg",
            "catalog_fuel_kg",
            "converged",
            "audit_ok",
            "audit_reason",
        ]
    ].copy()
    legs.insert(11, "min_clearance_m", 1000.0 * tour["min_clearance_km"])
    lines += ["", "## Legs", ""] + _md_table(legs, {**_FMT, "min_clearance_m": ".1f"})
    return "\n".join(lines) + "\n", summ


def _body(ax, shape) -> None:
    v, f = shape.vertices, shape.faces
    ax.plot_trisurf(
        v[:, 0], v[:, 1], v[:, 2], triangles=f, color="0.75", alpha=0.25, linewidth=0.0, shade=True
    )
    ext = float(np.max(np.abs(v))) * 1.05
    ax.set_xlim(-ext, ext)
    ax.set_ylim(-ext, ext)
    ax.set_zlim(-ext / 2, ext / 2)
    ax.set_box_aspect((2, 2, 1))
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_zlabel("z (km)")


def tour_figure(
    path: str | os.PathLike, shape: Any, legs: pd.DataFrame, tour: pd.DataFrame, order: str
) -> None:
    """The legs of ``order`` on the mesh (km), one colour per leg, sites labelled; PNG at ``path``."""
    rows = tour[tour["order"] == order].sort_values("leg")
    nodes = legs[legs["order"] == order]
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    _body(ax, shape)
    cmap = plt.get_cmap("tab10")
    for i, r in enumerate(rows.itertuples()):
        p = nodes[nodes["leg"] == r.leg][["x", "y", "z"]].to_numpy()
        ax.plot(
            *p.T,
            color=cmap(i % 10),
            lw=1.6,
            label=f"leg {r.leg} {r.origin}->{r.target}: {r.fuel_kg:.3f} kg, {r.tf_h:.2f} h",
        )
        for q, name in ((p[0], r.origin), (p[-1], r.target)):
            ax.scatter(*q, color="k", s=14, depthshade=False)
            ax.text(*q, f" {name}", fontsize=8)
    fuel = float(rows["order_fuel_kg"].iloc[0]) if len(rows) else float("nan")
    ax.set_title(f"Best tour {order}: {fuel:.3f} kg chained")
    ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    _atomic(path, lambda p: fig.savefig(p, dpi=130, format="png"))
    plt.close(fig)


def render_tour(
    tour_path: Any,
    legs_path: Any,
    shape_path: Any,
    outputs: Mapping[str, Any],
    paper: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """Write ``outputs["md"]``, ``outputs["csv"]`` (per-order summary) and ``outputs["png"]`` (best order)
    from the planner's tour and legs tables.  paper: ``order`` ("P1-P2-P3-P4-P5"), ``fuel_kg``,
    ``budget_pct`` of the paper's fixed tour.  Returns the per-order summary."""
    from hoplib.io import read_parquet
    from hoplib.models.body import load_shape

    tour, md = read_parquet(tour_path)
    legs, _ = read_parquet(legs_path)
    if tour.empty:
        raise ValueError(f"{tour_path}: the tour table has no legs")
    text, summ = tour_markdown(tour, md, dict(paper or {}))
    tour_figure(outputs["png"], load_shape(shape_path), legs, tour, str(summ.iloc[0]["order"]))
    _atomic(outputs["csv"], lambda p: summ.to_csv(p, index=False))
    _atomic(outputs["md"], lambda p: Path(p).write_text(text))
    return summ
