"""Benchmark of the conic solvers on the SCP's own subproblems: ``hoplib bench solvers [--missions
M01,M13,M20] [--output results/tables/solvers.md]``.

Collects the subproblem of every SCP iteration (polish passes included) of one solve per mission and
formulation (``safe`` and ``paper``; straight-line reference, N = scp.n_intervals, Clarabel in the
loop, the flight times of :mod:`hoplib.bench.scp`), then solves each collected subproblem with every
solver set-up of :data:`SETUPS` in the same process, the set-ups taken in a rotating order from one
subproblem to the next (so that a drift of the machine's load spreads over all of them).  Prints, per
set-up: the statuses, the agreement of the status with Clarabel's (defaults), the solver's own time
(set-up + solve, as the solver reports it) and the wall time of the whole call (assembly, set-up,
solve), median and total, as a ratio to Clarabel's in the same run, the median and largest relative
objective difference to Clarabel's and the largest cone violation of the returned point
(:func:`hoplib.scp.subproblem.assembled_violations`, the largest family total).  Ends with the
verdict of the switch rule: a set-up replaces Clarabel only if its total wall time is at most 0.9
of Clarabel's and every subproblem Clarabel solves "optimal" it solves "optimal" too, with the
objective within 1e-6 relative.  Objective differences: where Clarabel's status is in STATUS_OK;
cone violations: of the set-up's points with a status in STATUS_OK.  Then the same per
formulation.  Gravity: the exact polyhedron; shapes found through
HOPLIB_DATA_DIR.  Set-ups (:data:`SETUPS`): Clarabel's defaults; QOCO with tolerances set to
Clarabel's (:data:`hoplib.scp.subproblem.QOCO_DEFAULTS`) and, with ``--setups``, with its own (1e-7,
inaccurate 1e-5); Clarabel with the faer direct solver instead of qdldl, without presolve, without
equilibration, without iterative refinement.  About 3 CPU minutes (75 subproblems).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from hoplib.bench.scp import MESHES, TF_H
from hoplib.bench.scp import bench_context as _context
from hoplib.bench.scp import find_data_file as _find
from hoplib.scp.linearize import SubproblemData

# name -> (solver, settings over the solver's defaults in hoplib.scp.subproblem)
SETUPS: dict[str, tuple[str, dict]] = {
    "clarabel": ("clarabel", {}),
    "qoco": ("qoco", {}),
    "qoco own tolerances": ("qoco", {"abstol": 1e-7, "reltol": 1e-7, "abstol_inacc": 1e-5,
                                     "reltol_inacc": 1e-5}),
    "clarabel faer": ("clarabel", {"direct_solve_method": "faer"}),
    "clarabel no presolve": ("clarabel", {"presolve_enable": False}),
    "clarabel no equilibration": ("clarabel", {"equilibrate_enable": False}),
    "clarabel no refinement": ("clarabel", {"iterative_refinement_enable": False}),
}
DEFAULT_SETUPS = ("clarabel", "qoco", "clarabel faer", "clarabel no presolve", "clarabel no equilibration",
                  "clarabel no refinement")
OBJ_TOL = 1e-6  # relative objective agreement of the switch rule
GAIN = 0.9  # ... and a clear gain: total wall time at most this fraction of Clarabel's


@dataclasses.dataclass
class Captured:
    """One collected subproblem: its hop, formulation, iteration and data."""

    mission: str
    formulation: str
    iteration: int
    fams: list
    weights: tuple[float, float]
    data: SubproblemData


def _hop(ctx: dict, fine, mid: str, form: str):
    """(problem, models, straight-line reference) of mission ``mid`` for formulation ``form``,
    as :mod:`hoplib.bench.scp` builds them."""
    from hoplib.models.geometry import project_site
    from hoplib.scp import HopModels, HopProblem, Reference

    st, m = ctx["st"], ctx["cat"][mid]
    o, t_ = m.origin, m.target
    if form == "safe":
        o = project_site(fine, o, st.site_normal_radius_km)
        t_ = project_site(fine, t_, st.site_normal_radius_km)
    models = HopModels(ctx["grav"], ctx["shape"] if form == "paper" else fine, fine, ctx["exact"])
    prob = HopProblem.build((o.position, o.normal, t_.position, t_.normal), TF_H.get(mid, 2.0) * 3600.0,
                            st.n_intervals, ctx["sc"], ctx["bp"].omega_rad_s, mid, 0)
    ref = Reference(np.linspace(o.position, t_.position, st.n_intervals + 1), init="line")
    return prob, models, ref


def collect(ctx: dict, missions: list[str]) -> list[Captured]:
    """The subproblems of one Clarabel SCP solve per mission and formulation (prints each solve)."""
    from hoplib.scp import Formulation, families, solve_hop

    fine = load_fine()
    out: list[Captured] = []
    print(f"{'mission':8s} {'form':6s} {'tf h':>5s} {'status':>14s} {'subproblems':>11s} {'wall s':>7s}")
    for mid in missions:
        for form in ("safe", "paper"):
            st = dataclasses.replace(ctx["st"], formulation=form, conic_solver="clarabel")
            f = Formulation.from_settings(st)
            fams = families(f.cos_alpha, f.pointing_cos)
            prob, models, ref = _hop(ctx, fine, mid, form)
            seen: list = []
            t = time.perf_counter()
            sol = solve_hop(prob, ref, models, f, audit=False, observer=seen.append)
            wall = time.perf_counter() - t
            out += [Captured(mid, form, i + 1, fams, f.weights, d) for i, d in enumerate(seen)]
            print(f"{mid:8s} {form:6s} {prob.tf_s / 3600:5.2f} {sol.status:>14s} {len(seen):11d} {wall:7.2f}")
    return out


def load_fine():
    """The clearance and audit shape of the safe formulation (the finest plate model)."""
    from hoplib.models.body import load_shape

    return load_shape(_find(MESHES[-1]))


def _one(setup: str, c: Captured) -> dict:
    """Solve ``c`` with set-up ``setup``: status, own s, wall s, objective and largest violation
    (NaN without a point, and for the point of a solve outside STATUS_OK)."""
    from hoplib.scp.subproblem import STATUS_OK, assembled_violations, solve_conic

    name, opts = SETUPS[setup]
    t = time.perf_counter()
    status, own, x = solve_conic(name, c.fams, c.data, c.weights, opts)
    wall = time.perf_counter() - t
    ok = x is not None and status in STATUS_OK
    viol = max(assembled_violations(c.fams, c.data, x["x"]).values()) if ok else math.nan
    return {"status": status, "own_s": own, "wall_s": wall,
            "objective": x["objective"] if x is not None else math.nan, "violation": viol}


def run(caps: list[Captured], setups: list[str]) -> dict[str, list[dict]]:
    """Every subproblem with every set-up, in an order rotating by one set-up per subproblem."""
    res: dict[str, list[dict]] = {s: [None] * len(caps) for s in setups}  # type: ignore[list-item]
    for i, c in enumerate(caps):
        for j in range(len(setups)):
            s = setups[(i + j) % len(setups)]
            res[s][i] = _one(s, c)
    return res


def summarize(res: dict[str, list[dict]], base: str = "clarabel") -> list[dict]:
    """One row per set-up: statuses, agreement with ``base``, times and their ratios to ``base``,
    objective differences and violations, and the switch rule's verdict."""
    from hoplib.scp.subproblem import STATUS_OK

    ref = res[base]
    tot_own0 = sum(r["own_s"] for r in ref)
    tot_wall0 = sum(r["wall_s"] for r in ref)
    rows = []
    for name, rs in res.items():
        statuses: dict[str, int] = {}
        for r in rs:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        pairs = list(zip(rs, ref, strict=True))
        rel = [abs(r["objective"] - b["objective"]) / max(abs(b["objective"]), 1e-12) for r, b in pairs
               if b["status"] in STATUS_OK and math.isfinite(r["objective"])]
        ref_opt = [(r, b) for r, b in pairs if b["status"] == "optimal"]
        keeps = [r["status"] == "optimal" and abs(r["objective"] - b["objective"]) <= OBJ_TOL * max(
            abs(b["objective"]), 1e-12) for r, b in ref_opt]
        own = np.array([r["own_s"] for r in rs], float)
        wall = np.array([r["wall_s"] for r in rs], float)
        rows.append({
            "setup": name, "n": len(rs),
            "statuses": ", ".join(f"{k} {v}" for k, v in sorted(statuses.items(), key=lambda kv: -kv[1])),
            "same_status": sum(r["status"] == b["status"] for r, b in pairs),
            "optimal_where_base": f"{sum(keeps)}/{len(ref_opt)}",
            "own_median_s": float(np.nanmedian(own)), "own_total_s": float(np.nansum(own)),
            "wall_median_s": float(np.median(wall)), "wall_total_s": float(wall.sum()),
            "own_ratio": float(np.nansum(own)) / tot_own0, "wall_ratio": float(wall.sum()) / tot_wall0,
            "max_rel_obj": max(rel) if rel else math.nan,
            "median_rel_obj": float(np.median(rel)) if rel else math.nan,
            "max_violation": max((r["violation"] for r in rs if math.isfinite(r["violation"])),
                                 default=math.nan),
            "switch": name != base and all(keeps) and float(wall.sum()) <= GAIN * tot_wall0,
        })
    return rows


def table(rows: list[dict]) -> str:
    """The summary as a markdown table (times s; ratios to Clarabel's in the same run)."""
    head = ("| set-up | subproblems | statuses | same status as Clarabel | optimal where Clarabel is "
            f"(objective within {OBJ_TOL:g}) | own median s | own total s | own / Clarabel | wall median s "
            "| wall total s | wall / Clarabel | median / max rel. objective diff | max cone violation "
            "| replaces Clarabel |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(f"| {r['setup']} | {r['n']} | {r['statuses']} | {r['same_status']}/{r['n']} | "
                     f"{r['optimal_where_base']} | {r['own_median_s']:.3f} | {r['own_total_s']:.2f} | "
                     f"{r['own_ratio']:.2f} | {r['wall_median_s']:.3f} | {r['wall_total_s']:.2f} | "
                     f"{r['wall_ratio']:.2f} | {r['median_rel_obj']:.1e} / {r['max_rel_obj']:.1e} | "
                     f"{r['max_violation']:.1e} | "
                     f"{'yes' if r['switch'] else 'no'} |")
    return "\n".join(lines) + "\n"


def by_formulation(res: dict[str, list[dict]], caps: list[Captured]) -> str:
    """Per formulation and set-up: subproblems, optimal where Clarabel is, wall time ratio."""
    lines = ["| formulation | set-up | subproblems | optimal where Clarabel is | wall / Clarabel |",
             "|---|---|---|---|---|"]
    for form in ("safe", "paper"):
        idx = [i for i, c in enumerate(caps) if c.formulation == form]
        if not idx:
            continue
        for r in summarize({k: [v[i] for i in idx] for k, v in res.items()}):
            lines.append(f"| {form} | {r['setup']} | {r['n']} | {r['optimal_where_base']} | "
                         f"{r['wall_ratio']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(Path(__file__).resolve().parents[3] / "config" / "config.yaml"))
    ap.add_argument("--missions", default="M01,M13,M20")
    ap.add_argument("--setups", default=",".join(DEFAULT_SETUPS),
                    help=f"comma-separated, of: {', '.join(SETUPS)} (default: all but qoco own tolerances)")
    ap.add_argument("--output", default=None,
                    help="also write the tables as markdown (e.g. results/tables/solvers.md)")
    args = ap.parse_args(argv)
    setups = [s for s in args.setups.split(",") if s]
    bad = [s for s in setups if s not in SETUPS]
    if bad or "clarabel" not in setups:
        raise SystemExit(f"--setups: unknown {bad} (known: {', '.join(SETUPS)}); 'clarabel' is required")
    args.grid = None
    ctx = _context(args)
    t0 = time.perf_counter()
    print(f"solver benchmark: N = {ctx['st'].n_intervals}, gravity exact, set-ups {', '.join(setups)}")
    caps = collect(ctx, [m for m in args.missions.split(",") if m])
    t1 = time.perf_counter()
    res = run(caps, ["clarabel"] + [s for s in setups if s != "clarabel"])
    text = table(summarize(res)) + "\n" + by_formulation(res, caps)
    print()
    print(text)
    print(f"collection {t1 - t0:.0f} s, solves {time.perf_counter() - t1:.0f} s")
    if args.output:
        out = Path(args.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(f"# Conic solvers on the SCP subproblems\n\n`hoplib bench solvers --missions "
                       f"{args.missions} --setups {','.join(setups)}` (N = {ctx['st'].n_intervals}; times "
                       f"from one run on one machine: compare the ratios).\n\n{text}")


if __name__ == "__main__":
    main()
