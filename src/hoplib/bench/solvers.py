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
objective within 1e-6 relative; and of the stricter rule for the hop interior-point method as the
default (issue 25): the same agreement and a median own time at most 1/5 of Clarabel's.  Objective
differences: where Clarabel's status is in STATUS_OK; cone violations: of the set-up's points with a
status in STATUS_OK.  Then the same per mission and formulation, with the median own time as a ratio
to Clarabel's.  Then (``--growth-mission``, default M13) the own time per subproblem against N
(:data:`GROWTH_N`) for Clarabel and the hop interior-point method, with the fitted growth exponent,
and (``--conditioning``) Clarabel's iterations on the same subproblems with the penalty columns
scaled (:func:`conditioning`).  Gravity:
the exact polyhedron; shapes found through HOPLIB_DATA_DIR.  Set-ups (:data:`SETUPS`): Clarabel's
defaults; the hop interior-point method (``hopipm``, its own answer: no fallback); Clarabel at
tolerances 1e-11 (``clarabel 1e-11``, with ``--setups``: the reference of the column of objective
differences to it, which says how far each set-up, Clarabel's defaults included, is from the
optimum); QOCO with
tolerances set to Clarabel's (:data:`hoplib.scp.subproblem.QOCO_DEFAULTS`) and, with ``--setups``,
with its own (1e-7, inaccurate 1e-5); Clarabel with the faer direct solver instead of qdldl, without
presolve, without equilibration, without iterative refinement.  About 3 CPU minutes (75 subproblems).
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
    # the hop interior-point method on its own (no Clarabel fallback: its own statuses and times)
    "hopipm": ("hopipm", {"fallback": False}),
    "hopipm static_reg 1e-10": ("hopipm", {"fallback": False, "static_reg": 1e-10}),
    # Clarabel at tolerances 1e-11: the reference of the "rel. objective diff to 1e-11" column
    "clarabel 1e-11": ("clarabel", {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}),
}
TIGHT = "clarabel 1e-11"
DEFAULT_SETUPS = ("clarabel", "hopipm", "qoco", "clarabel faer", "clarabel no presolve",
                  "clarabel no equilibration", "clarabel no refinement")
OBJ_TOL = 1e-6  # relative objective agreement of the switch rule
GAIN = 0.9  # ... and a clear gain: total wall time at most this fraction of Clarabel's
HOP_GAIN = 0.2  # issue 25's rule for hopipm as the default: median own time at most 1/5 of Clarabel's
GROWTH_N = (100, 200, 300, 600)  # intervals of the time-against-N measurement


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
            "objective": x["objective"] if x is not None else math.nan, "violation": viol,
            "ipm_iterations": float(x.get("ipm_iterations", math.nan)) if x is not None else math.nan}


def run(caps: list[Captured], setups: list[str]) -> dict[str, list[dict]]:
    """Every subproblem with every set-up, in an order rotating by one set-up per subproblem."""
    res: dict[str, list[dict]] = {s: [None] * len(caps) for s in setups}  # type: ignore[list-item]
    for i, c in enumerate(caps):
        for j in range(len(setups)):
            s = setups[(i + j) % len(setups)]
            res[s][i] = _one(s, c)
    return res


def _max_rel(rs: list[dict], ref: list[dict]) -> float:
    """Largest relative objective difference of rs to ref where both statuses are in STATUS_OK."""
    from hoplib.scp.subproblem import STATUS_OK

    pairs = [(r, t) for r, t in zip(rs, ref, strict=True)
             if t["status"] in STATUS_OK and r["status"] in STATUS_OK]
    return max((abs(r["objective"] - t["objective"]) / max(abs(t["objective"]), 1e-12) for r, t in pairs),
               default=math.nan)


def summarize(res: dict[str, list[dict]], base: str = "clarabel") -> list[dict]:
    """One row per set-up: statuses, agreement with ``base``, times and their ratios to ``base``,
    objective differences and violations, and the switch rule's verdict."""
    from hoplib.scp.subproblem import STATUS_OK

    ref = res[base]
    tight = res.get(TIGHT)
    med_own0 = float(np.nanmedian([r["own_s"] for r in ref]))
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
            "own_median_ratio": float(np.nanmedian(own)) / med_own0,
            "ipm_iterations": float(np.nanmedian([r.get("ipm_iterations", math.nan) for r in rs]))
            if any(math.isfinite(r.get("ipm_iterations", math.nan)) for r in rs) else math.nan,
            "max_rel_obj": max(rel) if rel else math.nan,
            "max_rel_obj_tight": _max_rel(rs, tight) if tight is not None else math.nan,
            "median_rel_obj": float(np.median(rel)) if rel else math.nan,
            "max_violation": max((r["violation"] for r in rs if math.isfinite(r["violation"])),
                                 default=math.nan),
            "switch": name != base and all(keeps) and float(wall.sum()) <= GAIN * tot_wall0,
            "fifth": name != base and all(keeps) and float(np.nanmedian(own)) <= HOP_GAIN * med_own0,
        })
    return rows


def table(rows: list[dict]) -> str:
    """The summary as a markdown table (times s; ratios to Clarabel's in the same run)."""
    head = ("| set-up | subproblems | statuses | same status as Clarabel | optimal where Clarabel is "
            f"(objective within {OBJ_TOL:g}) | own median s | own median / Clarabel's | own total s "
            "| own / Clarabel | IPM iterations (median) | wall median s "
            "| wall total s | wall / Clarabel | median / max rel. objective diff "
            "| max rel. objective diff to Clarabel 1e-11 | max cone violation "
            "| replaces Clarabel | optimal where Clarabel is and median own time <= 1/5 |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(f"| {r['setup']} | {r['n']} | {r['statuses']} | {r['same_status']}/{r['n']} | "
                     f"{r['optimal_where_base']} | {r['own_median_s']:.3f} | {r['own_median_ratio']:.2f} | "
                     f"{r['own_total_s']:.2f} | {r['own_ratio']:.2f} | {r['ipm_iterations']:.0f} | "
                     f"{r['wall_median_s']:.3f} | {r['wall_total_s']:.2f} | "
                     f"{r['wall_ratio']:.2f} | {r['median_rel_obj']:.1e} / {r['max_rel_obj']:.1e} | "
                     f"{r['max_rel_obj_tight']:.1e} | "
                     f"{r['max_violation']:.1e} | "
                     f"{'yes' if r['switch'] else 'no'} | {'yes' if r['fifth'] else 'no'} |")
    return "\n".join(lines) + "\n"


def by_formulation(res: dict[str, list[dict]], caps: list[Captured]) -> str:
    """Per mission, formulation and set-up: subproblems, optimal where Clarabel is, objective
    differences, median own time and total wall time as ratios to Clarabel's."""
    lines = ["| mission | formulation | set-up | subproblems | optimal where Clarabel is "
             "| median / max rel. objective diff | own median / Clarabel's | wall / Clarabel |",
             "|---|---|---|---|---|---|---|---|"]
    missions = list(dict.fromkeys(c.mission for c in caps))
    for mid in missions + ["all"]:
        for form in ("safe", "paper"):
            idx = [i for i, c in enumerate(caps) if c.formulation == form and mid in ("all", c.mission)]
            if not idx:
                continue
            for r in summarize({k: [v[i] for i in idx] for k, v in res.items()}):
                lines.append(f"| {mid} | {form} | {r['setup']} | {r['n']} | {r['optimal_where_base']} | "
                             f"{r['median_rel_obj']:.1e} / {r['max_rel_obj']:.1e} | "
                             f"{r['own_median_ratio']:.2f} | {r['wall_ratio']:.2f} |")
    return "\n".join(lines) + "\n"

def growth(ctx: dict, mission: str, ns: tuple[int, ...], setups: list[str], repeats: int = 3) -> dict:
    """Own time per subproblem against N: the first SCP subproblem (straight-line reference, safe
    formulation, the initial trust radius) of ``mission`` at every N of ``ns``, solved ``repeats``
    times by each set-up (median kept).  Returns {set-up: {"seconds": [...], "status": [...],
    "iterations": IPM iterations (NaN for a solver that does not report them), "exponent":
    least-squares slope of log(time) against log(N), "per_iteration_exponent": the same of the time
    per IPM iteration}}."""
    from hoplib.scp import Formulation, build_data, families
    from hoplib.scp.loop import HopSolver
    from hoplib.scp.subproblem import solve_conic

    fine = load_fine()
    out: dict[str, dict] = {s: {"seconds": [], "status": []} for s in setups}
    for n in ns:
        st = dataclasses.replace(ctx["st"], formulation="safe", conic_solver="clarabel", n_intervals=n)
        f = Formulation.from_settings(st)
        prob, models, ref = _hop(dict(ctx, st=st), fine, mission, "safe")
        solver = HopSolver(prob, models, f)
        state = solver.initial_state(ref)
        d = build_data(prob, f, state.ref, models.clearance, min(state.delta, state.move_cap))
        fams = families(f.cos_alpha, f.pointing_cos)
        for i in range(repeats):
            for j in range(len(setups)):
                setup = setups[(i + j) % len(setups)]
                name, opts = SETUPS[setup]
                status, own, x = solve_conic(name, fams, d, f.weights, opts)
                out[setup].setdefault(n, []).append(own)
                if i == 0:
                    out[setup]["status"].append(status)
                    its = float(x.get("ipm_iterations", math.nan)) if x is not None else math.nan
                    out[setup].setdefault("iterations", []).append(its)
    logn = np.log(np.asarray(ns, float))
    for s in setups:
        sec = [float(np.median(out[s].pop(n))) for n in ns]
        out[s]["seconds"] = sec
        out[s]["exponent"] = float(np.polyfit(logn, np.log(np.asarray(sec)), 1)[0])
        its = np.asarray(out[s]["iterations"])
        out[s]["per_iteration_exponent"] = (float(np.polyfit(logn, np.log(np.asarray(sec) / its), 1)[0])
                                            if np.all(np.isfinite(its)) else math.nan)
    return out


def growth_table(g: dict, ns: tuple[int, ...]) -> str:
    """The growth measurement as a markdown table (own seconds per subproblem; fitted exponents of
    the time and of the time per IPM iteration)."""
    lines = ["| set-up | " + " | ".join(f"N = {n} s" for n in ns)
             + " | statuses | IPM iterations | growth exponent | per IPM iteration |",
             "|---|" + "---|" * (len(ns) + 4)]
    for s, r in g.items():
        its = ", ".join("-" if not np.isfinite(v) else f"{v:.0f}" for v in r["iterations"])
        lines.append(f"| {s} | " + " | ".join(f"{t:.3f}" for t in r["seconds"])
                     + f" | {', '.join(r['status'])} | {its} | {r['exponent']:.2f} | "
                     f"{r['per_iteration_exponent']:.2f} |")
    return "\n".join(lines) + "\n"


# conditioning variants of the Clarabel solve: name -> (scale the penalty columns?, Clarabel settings)
CONDITIONING = {
    "as assembled": (False, {}),
    "penalty columns scaled": (True, {}),
    "penalty columns scaled, tol_feas 1e-12": (True, {"tol_feas": 1e-12}),
    "no equilibration": (False, {"equilibrate_enable": False}),
}


def _clarabel_scaled(c: Captured, scale: bool, opts: dict) -> tuple[str, int, float, float]:
    """Clarabel on ``c`` with, if ``scale``, every column of a nonzero objective coefficient other
    than -1 (the virtual-control bounds t, weight W_v; the clearance slacks s, weight W_p) scaled to
    coefficient 1: x_j = x'_j / |q_j| (A's column times 1/|q_j|, the same objective value at the same
    point).  Returns (status, IPM iterations, solve seconds, objective of the unscaled point)."""
    import clarabel
    import scipy.sparse as sp

    from hoplib.scp.subproblem import CLARABEL_STATUS, assemble, layout_of

    lay = layout_of(c.data)
    asm = assemble(c.fams, lay, c.data)
    q = lay.objective(*c.weights)
    dcol = np.ones(lay.size)
    if scale:
        pen = (q != 0) & (q != -1)
        dcol[pen] = 1.0 / np.abs(q[pen])
    A = sp.csc_matrix(asm.A @ sp.diags(dcol))
    st = clarabel.DefaultSettings()
    st.verbose = False
    for k, v in opts.items():
        setattr(st, k, v)
    P = sp.csc_matrix((lay.size, lay.size))
    res = clarabel.DefaultSolver(P, q * dcol, A, asm.b, asm.cones, st).solve()
    x = dcol * np.asarray(res.x, float)
    status = CLARABEL_STATUS.get(str(res.status), str(res.status))
    return status, int(res.iterations), float(res.solve_time), float(q @ x)


def conditioning(caps: list[Captured]) -> str:
    """Clarabel's iterations and solve time on every captured subproblem for each variant of
    :data:`CONDITIONING`, with the objective's relative difference to the as-assembled solve (where
    both end "optimal"), and the
    largest multipliers of the penalized rows (the exact-penalty threshold: a weight above the
    multiplier of its constraint keeps the penalty exact)."""
    from hoplib.scp.subproblem import assemble, layout_of, solve_hopipm

    rows = {k: [] for k in CONDITIONING}
    mult = {"dynamics": [], "clearance": []}
    for c in caps:
        for k, (scale, opts) in CONDITIONING.items():
            rows[k].append(_clarabel_scaled(c, scale, opts))
        status, _, x = solve_hopipm(c.fams, c.data, c.weights, {"fallback": False})
        if x is not None and "dual" in x:
            asm = assemble(c.fams, layout_of(c.data), c.data)
            for fam in mult:
                r0, n, _ = asm.spans[fam]
                if n:
                    mult[fam].append(float(np.abs(x["dual"][r0:r0 + n]).max()))
    base = rows["as assembled"]
    lines = ["| variant | statuses | IPM iterations median (min-max) | solve s median | median / Clarabel's "
             "| max rel. objective diff |", "|---|---|---|---|---|---|"]
    t0 = float(np.median([r[2] for r in base]))
    for k, rs in rows.items():
        st: dict[str, int] = {}
        for r in rs:
            st[r[0]] = st.get(r[0], 0) + 1
        its = [r[1] for r in rs]
        rel = max((abs(r[3] - b[3]) / max(abs(b[3]), 1e-12) for r, b in zip(rs, base, strict=True)
                   if r[0] == b[0] == "optimal"), default=math.nan)
        lines.append(f"| {k} | {', '.join(f'{a} {n}' for a, n in st.items())} | {np.median(its):.0f} "
                     f"({min(its)}-{max(its)}) | {np.median([r[2] for r in rs]):.3f} | "
                     f"{np.median([r[2] for r in rs]) / t0:.2f} | {rel:.1e} |")
    lines.append("")
    lines.append("Largest multiplier |z| of the rows whose violation the penalties price (over the "
                 "subproblems; scaled units): dynamics (virtual control, weight W_v) "
                 f"{max(mult['dynamics'], default=math.nan):.3g}; clearance (slack, weight W_p) "
                 f"{max(mult['clearance'], default=math.nan):.3g}.")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(Path(__file__).resolve().parents[3] / "config" / "config.yaml"))
    ap.add_argument("--missions", default="M01,M13,M20")
    ap.add_argument("--setups", default=",".join(DEFAULT_SETUPS),
                    help=f"comma-separated, of: {', '.join(SETUPS)} (default: all but qoco own tolerances)")
    ap.add_argument("--growth-mission", default="M13",
                    help="mission of the time-against-N measurement ('' to skip it)")
    ap.add_argument("--growth-n", default=",".join(str(n) for n in GROWTH_N),
                    help="intervals N of the time-against-N measurement")
    ap.add_argument("--conditioning", action="store_true",
                    help="also Clarabel's iterations on the subproblems with the penalty columns scaled")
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
    if args.conditioning:
        text += "\nConditioning (Clarabel on the same subproblems):\n\n" + conditioning(caps)
    if args.growth_mission:
        ns = tuple(int(v) for v in args.growth_n.split(",") if v)
        gset = ["clarabel"] + [s for s in setups if s in ("hopipm",)]
        text += (f"\nOwn time per subproblem against N ({args.growth_mission}, safe, first subproblem, "
                 f"median of 3):\n\n" + growth_table(growth(ctx, args.growth_mission, ns, gset), ns))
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
