"""The SCP iteration table (``results/tables/iterations.md``): per study and formulation, the histogram of SCP
iterations per solve, the statuses, and the share of solve time spent in steps that did not move the
reference (steps the ratio test rejected, and subproblems that failed), beside the paper's figures (Sec.
IV-A: median, mean and max iterations over the sweep solves, and the share at the iteration cap).

Inputs are tables with one row per solve and the columns ``iterations`` and ``status`` (``formulation``
when known; ``converged``), and, for the studies whose trajectory files keep it, each solve's iteration log
(the records of :meth:`hoplib.scp.loop.HopSolver.step`, with ``total_s`` s).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from hoplib.io import markdown_table, read_parquet, write_text

__all__ = ["rejected_share", "iteration_rows", "iteration_summary", "iteration_histogram", "status_counts",
           "render_iterations", "write_iteration_table"]

#: solver statuses of a solved subproblem (hoplib.scp.subproblem.STATUS_OK)
_SOLVED = ("optimal", "optimal_inaccurate")


def rejected_share(log: Sequence[Mapping[str, Any]]) -> tuple[float, float, float, float]:
    """(seconds in steps that left the reference where it was, seconds in all steps, seconds in the
    conic solves, subproblems the conic solver handed to its Clarabel fallback) of one solve's log: a
    step counts as rejected when the ratio test rejected it (``accepted`` False) or its subproblem was
    not solved; polish passes count in the totals only."""
    rej = tot = conic = 0.0
    fallbacks = 0
    for r in log:
        fallbacks += bool(r.get("solver_fallback", False))
        c = float(r.get("solve_s", 0.0) or 0.0)
        conic += c if math.isfinite(c) else 0.0
        t = float(r.get("total_s", 0.0) or 0.0)
        if not math.isfinite(t):
            continue
        tot += t
        if not r.get("polish") and (r.get("accepted") is False or r.get("solver_status") not in _SOLVED):
            rej += t
    return rej, tot, conic, float(fallbacks)


def iteration_rows(study: str, table: pd.DataFrame, logs: Sequence[Sequence[Mapping]] | None = None,
                   formulation: str | None = None) -> pd.DataFrame:
    """Rows (study, formulation, iterations, status, rejected_s, total_s, conic_s, fallbacks; see
    :func:`rejected_share`) of one study's solves: ``table``
    has one row per solve; ``logs`` (None: not kept) the solves' iteration logs in the same order;
    ``formulation`` fills a table without that column."""
    n = len(table)
    form = table["formulation"].astype(str) if "formulation" in table else pd.Series([formulation or ""] * n)
    out = pd.DataFrame({"study": study, "formulation": form.to_numpy(),
                        "iterations": table["iterations"].astype(float).to_numpy(),
                        "status": table["status"].astype(str).to_numpy()})
    if logs is not None:
        if len(logs) != n:
            raise ValueError(f"{study}: {len(logs)} logs for {n} solves")
        shares = np.array([rejected_share(lg) for lg in logs], float).reshape(n, 4)
        out["rejected_s"], out["total_s"], out["conic_s"], out["fallbacks"] = shares.T
    else:
        out["rejected_s"], out["total_s"], out["conic_s"], out["fallbacks"] = (math.nan,) * 4
    return out


def iteration_summary(rows: pd.DataFrame, max_iterations: int, paper: Mapping[str, Any]) -> pd.DataFrame:
    """Per (study, formulation): solves, median / mean / max iterations, share at the iteration cap %,
    converged %, share of time in rejected steps %, seconds in conic solves and subproblems handed to
    the Clarabel fallback (where the logs are kept); the paper's row first (catalog ``iterations_median``,
    ``iterations_mean``, ``iterations_max``, ``at_cap_pct``, ``sweep_solves``)."""
    out = [{"study": "paper (Sec. IV-A)", "formulation": "paper", "solves": paper.get("sweep_solves"),
            "median": paper.get("iterations_median"), "mean": paper.get("iterations_mean"),
            "max": paper.get("iterations_max"), "at_cap_pct": paper.get("at_cap_pct"),
            "converged_pct": math.nan, "rejected_time_pct": math.nan, "conic_s": math.nan,
            "solver_fallbacks": math.nan}]
    for (study, form), g in rows.groupby(["study", "formulation"], sort=False):
        it = g["iterations"]
        tot = g["total_s"].sum(min_count=1)
        share = 100.0 * g["rejected_s"].sum() / tot if tot and tot > 0 else math.nan
        out.append({"study": study, "formulation": form, "solves": len(g), "median": it.median(),
                    "mean": it.mean(), "max": it.max(),
                    "at_cap_pct": 100.0 * float((it >= max_iterations).mean()),
                    "converged_pct": 100.0 * float((g["status"] == "converged").mean()),
                    "rejected_time_pct": share, "conic_s": g["conic_s"].sum(min_count=1),
                    "solver_fallbacks": g["fallbacks"].sum(min_count=1)})
    return pd.DataFrame(out)


def _bins(max_iterations: int) -> list[tuple[int, int]]:
    """Histogram bins of iterations (inclusive): 1..10 one by one, then fives, the cap its own bin."""
    edges = [(k, k) for k in range(1, min(10, max_iterations - 1) + 1)]
    k = edges[-1][1] + 1 if edges else 1
    while k < max_iterations:
        edges.append((k, min(k + 4, max_iterations - 1)))
        k += 5
    return edges + [(max_iterations, max_iterations)]


def iteration_histogram(rows: pd.DataFrame, max_iterations: int) -> pd.DataFrame:
    """Solves per iteration bin (columns "1", ..., "11-15", ..., "cap N"), per (study, formulation)."""
    bins = _bins(max_iterations)
    names = [f"{a}" if a == b else f"{a}-{b}" for a, b in bins[:-1]] + [f"cap {max_iterations}"]
    out = []
    for (study, form), g in rows.groupby(["study", "formulation"], sort=False):
        it = g["iterations"].to_numpy()
        row = {"study": study, "formulation": form}
        for (a, b), name in zip(bins, names, strict=True):
            hi = math.inf if b == max_iterations else b
            row[name] = int(((it >= a) & (it <= hi)).sum())
        out.append(row)
    return pd.DataFrame(out, columns=["study", "formulation", *names])


def status_counts(rows: pd.DataFrame) -> pd.DataFrame:
    """Solves per status, per (study, formulation) (a column per status seen, "converged" first)."""
    tab = rows.groupby(["study", "formulation", "status"], sort=False).size().unstack("status", fill_value=0)
    cols = sorted(tab.columns, key=lambda s: (s != "converged", s))
    return tab[cols].reset_index()


def render_iterations(rows: pd.DataFrame, max_iterations: int, paper: Mapping[str, Any]) -> str:
    """The Markdown of ``results/tables/iterations.md``."""
    parts = [
        "# SCP iterations per solve",
        "",
        f"Every SCP solve of the campaign by study and formulation; the iteration cap is {max_iterations}. "
        "Rejected time: the share of solve time in steps that left the reference where it was (steps the "
        "ratio test rejected, and subproblems that were not solved), where the trajectory files keep the "
        "iteration log, as are the conic-solve seconds and the subproblems the conic solver handed to its "
        "Clarabel fallback (`scp.conic_solver: hopipm`). The paper's figures (Sec. IV-A) are over its "
        "sweep solves.",
        "",
        "## Summary",
        "",
        markdown_table(iteration_summary(rows, max_iterations, paper)),
        "",
        "## Histogram (solves per iteration count)",
        "",
        markdown_table(iteration_histogram(rows, max_iterations)),
        "",
        "## Statuses",
        "",
        markdown_table(status_counts(rows)),
        "",
    ]
    return "\n".join(parts)


def _sweep_rows(study: str, files: Sequence[str]) -> pd.DataFrame:
    """Rows of a study whose solves are trajectory files (their metadata: iterations, status,
    formulation, log)."""
    metas = [read_parquet(f)[1] for f in files]
    table = pd.DataFrame({k: [m.get(k) for m in metas] for k in ("iterations", "status", "formulation")})
    return iteration_rows(study, table, [m.get("log") or [] for m in metas])


def write_iteration_table(inputs: Mapping[str, Any], paper: Mapping[str, Any], max_iterations: int,
                          out: str) -> pd.DataFrame:
    """Workflow step: read the studies' files and write the iteration table to ``out``.  inputs: "sweeps"
    (the stage-1 sweep trajectory files), optional "paper_sweeps" (the paper formulation's), and optional
    solve tables "perturbation", "portfolio" (one file each) and "corridor_sweeps" (files); paper: the
    paper reference's ``catalog`` section.  Returns the rows."""
    parts = [_sweep_rows("t_f sweeps", inputs["sweeps"])]
    if inputs.get("paper_sweeps"):
        parts.append(_sweep_rows("t_f sweeps, ablation seed", inputs["paper_sweeps"]))
    for key, study in (("perturbation", "perturbation re-solves"), ("portfolio", "portfolio candidates")):
        if inputs.get(key):
            tab = read_parquet(inputs[key])[0]
            if "status" in tab:  # a candidate the portfolio's screen kept out was not solved at N
                tab = tab[tab["status"] != "screened"]
            parts.append(iteration_rows(study, tab, formulation=""))
    if inputs.get("corridor_sweeps"):
        tab = pd.concat([read_parquet(f)[0] for f in inputs["corridor_sweeps"]], ignore_index=True)
        parts.append(iteration_rows("corridor sweeps", tab, formulation=""))
    rows = pd.concat(parts, ignore_index=True)
    write_text(out, render_iterations(rows, int(max_iterations), paper) + "\n")
    return rows
