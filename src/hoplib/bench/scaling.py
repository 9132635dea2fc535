"""Scaling benchmark: ``hoplib bench scaling [--quick] [--output PATH] [--config PATH] [--missions M01,M03]``.

Measures in one run, and writes as Markdown to ``results/tables/scaling.md`` (``--output``) and stdout, each
time as a ratio to its baseline measured in the same run, with the growth exponent (least-squares slope of
log time against log size, :func:`growth_exponent`):

1. against the number of intervals N = 100, 200, 300, 600 (baseline N = 300, ``scp.n_intervals``): one SCP
   iteration (``HopSolver.step``: linearization + the config's conic solve, from the straight line; median
   of repeats) and the whole ``solve_hop`` (iterations and in-solve median iteration reported) of the
   missions from a straight line at the flight times of :data:`hoplib.bench.scp.TF_H`; safe formulation,
   and the paper formulation for comparison;
2. one SCP iteration (safe, N = 300, first mission) against the clearance mesh: 1708, 7790 and 22540
   plates (baseline 22540, ``data.clearance_shape``), exponent against the plate count;
3. the campaign's per-mission job time against the number of sites: the paper's five sites (20 ordered
   missions) against ten (90): five more sites by farthest-point sampling on the vertices of
   ``data.shape`` from the paper's five (:func:`extend_sites`; deterministic, no random choice).  Estimator
   (stated in the table): job time = missions x (per-job overhead + seeds x (flight times x mean per-solve
   time + mean BO warm start)), one ``optimize`` job per mission as the pipeline runs it, no shared sweeps
   assumed (an upper bound: seeds with the same control point share one), the per-solve time measured
   (safe, N = 300, straight line, middle flight time of ``tf_grid_h``) on the 20 paper missions and on a
   fixed random sample (``--seed``) of the 70 missions that touch a new site, combined as a stratified
   mean; the fixed per-campaign jobs are left out.

``--quick``: fewer repeats, one mission, smaller samples.  Shapes are found through ``data.search_path_env``
(HOPLIB_DATA_DIR) or downloaded and verified; gravity is ``scp.gravity_source`` (``--grid`` for the grid
file; without one, exact).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hoplib.config import BodyParams, SCPSettings, Spacecraft, WarmStartSettings

__all__ = ["N_SIZES", "N_BASE", "MESHES", "MESH_BASE", "Plan", "DEFAULT", "QUICK", "growth_exponent",
           "scaling_table", "extend_sites", "interleave", "ordered_missions", "Stratum", "mean_se",
           "stratified_mean", "campaign_job_time", "campaign_table", "main"]

N_SIZES = (100, 200, 300, 600)
N_BASE = 300
MESHES = ("eros001708.tab", "eros007790.tab", "eros022540.tab")
MESH_BASE = "eros022540.tab"
SITES_TOTAL = 10
OUTPUT = Path("results") / "tables" / "scaling.md"


@dataclasses.dataclass(frozen=True)
class Plan:
    """How much to measure: repeats of each timed iteration; missions solved against N (safe) and those
    also solved with the paper formulation; paper missions timed in part 3 (None: all) and missions
    touching a new site sampled; BO warm starts timed per stratum; the sample's seed."""

    repeats: int
    missions: tuple[str, ...]
    paper_missions: tuple[str, ...]
    old_sample: int | None
    new_sample: int
    warmstarts: int
    seed: int = 0


DEFAULT = Plan(repeats=5, missions=("M01", "M03"), paper_missions=("M01",), old_sample=None, new_sample=10,
               warmstarts=3)
QUICK = Plan(repeats=3, missions=("M01",), paper_missions=(), old_sample=5, new_sample=5, warmstarts=1)


# ------------------------------------------------------------------------------------ pure helpers
def growth_exponent(sizes: Sequence[float], times: Sequence[float]) -> float:
    """Least-squares slope of log(time) against log(size) over the finite, positive pairs (NaN if fewer
    than two distinct sizes); times in any one unit (s)."""
    x, y = np.asarray(sizes, float), np.asarray(times, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if len(np.unique(x[ok])) < 2:
        return math.nan
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def scaling_table(size_name: str, sizes: Sequence[float], series: Mapping[str, Sequence[float]], base: float,
                  notes: Mapping[str, Sequence[str]] | None = None) -> str:
    """Markdown table: one row per series (times, s, one per size), each cell ``x<ratio to the time at size
    base> (<time> s[, note])``, and the growth exponent of the row in the last column."""
    sizes = list(sizes)
    if base not in sizes:
        raise ValueError(f"baseline {base} is not one of the sizes {sizes}")
    b = sizes.index(base)
    head = [f"{size_name} = {s:g}" + (" (baseline)" if i == b else "") for i, s in enumerate(sizes)]
    lines = ["| | " + " | ".join(head) + " | exponent |", "|---" * (len(sizes) + 2) + "|"]
    for name, ts in series.items():
        ts = [float(t) for t in ts]
        if len(ts) != len(sizes):
            raise ValueError(f"series {name!r} has {len(ts)} times for {len(sizes)} sizes")
        extra = list((notes or {}).get(name, [""] * len(ts)))
        cells = []
        for t, note in zip(ts, extra, strict=True):
            ratio = t / ts[b] if ts[b] > 0 else math.nan
            cells.append(f"x{ratio:.2f} ({t:.3g} s{', ' + note if note else ''})")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {growth_exponent(sizes, ts):.2f} |")
    return "\n".join(lines)


def extend_sites(shape: Any, sites_km: Mapping[str, Sequence[float]], n_total: int,
                 prefix: str = "S") -> dict[str, list[float]]:
    """The sites ``sites_km`` (name -> [x, y, z] km, returned unchanged and first) and ``n_total -
    len(sites_km)`` more, named ``<prefix><k>`` (k counting on from len(sites_km) + 1): the vertices of
    ``shape`` (km) chosen by farthest-point sampling (each the vertex farthest, in straight-line distance,
    from every site chosen so far, the given sites snapped to their nearest vertices; ties to the lowest
    vertex index).  Deterministic; raises if the mesh has too few distinct vertices."""
    from hoplib.models.body import snap_site

    if n_total < len(sites_km):
        raise ValueError(f"n_total = {n_total} is below the {len(sites_km)} given sites")
    out = {k: [float(c) for c in v] for k, v in sites_km.items()}
    V = np.asarray(shape.vertices, float)
    chosen = [snap_site(shape, k, v).vertex for k, v in sites_km.items()]
    d = np.min(np.linalg.norm(V[:, None, :] - V[chosen][None, :, :], axis=2), axis=1)
    for k in range(len(sites_km) + 1, n_total + 1):
        i = int(np.argmax(d))
        if not d[i] > 0:
            raise ValueError(f"the mesh has no vertex left apart from the {len(out)} sites")
        out[f"{prefix}{k}"] = V[i].tolist()
        d = np.minimum(d, np.linalg.norm(V - V[i], axis=1))
    return out


def interleave(groups: Sequence[Sequence[str]]) -> list[str]:
    """The groups' items in one list, each group spread evenly over it in its own order (item i of a group
    of n placed at (i + 1/2) / n of the way; ties in group order)."""
    keyed = [((i + 0.5) / len(g), k, item) for k, g in enumerate(groups) for i, item in enumerate(g)]
    return [item for _, _, item in sorted(keyed, key=lambda t: (t[0], t[1]))]


def ordered_missions(names: Sequence[str]) -> dict[str, list[str]]:
    """Every ordered pair of distinct site names, id ``"<a>-<b>"`` -> [a, b] (n (n - 1) missions)."""
    return {f"{a}-{b}": [a, b] for a in names for b in names if a != b}


@dataclasses.dataclass(frozen=True)
class Stratum:
    """A group of ``total`` missions and, for those of them measured, the per-solve times (s) and the SCP
    iterations of the solves."""

    total: int
    solve_s: tuple[float, ...]
    iterations: tuple[float, ...] = ()


def mean_se(x: Sequence[float], total: int | None = None) -> tuple[float, float]:
    """Mean of a sample ``x`` (s) drawn without replacement from ``total`` values (None: infinitely many)
    and its standard error (finite-population corrected; 0 when all are measured, NaN from one value)."""
    x = np.asarray(x, float)
    if x.size == 0:
        return math.nan, math.nan
    if total is not None and x.size >= total:
        return float(x.mean()), 0.0
    if x.size == 1:
        return float(x.mean()), math.nan
    fpc = 1.0 if total is None else (total - x.size) / (total - 1)
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(x.size) * math.sqrt(fpc))


def stratified_mean(strata: Sequence[Stratum], field: str = "solve_s") -> tuple[float, float]:
    """Mean of ``field`` (per-solve time, s, or iterations) over all the strata's missions (each stratum's
    sample mean weighted by its total) and its standard error (independent strata, :func:`mean_se`)."""
    n = sum(s.total for s in strata)
    parts = [mean_se(getattr(s, field), s.total) for s in strata]
    mean = sum(s.total * m for s, (m, _) in zip(strata, parts, strict=True)) / n
    se = math.sqrt(sum((s.total * e) ** 2 for s, (_, e) in zip(strata, parts, strict=True))) / n
    return mean, se


def campaign_job_time(strata: Sequence[Stratum], seeds: int, flight_times: int, per_job_s: float,
                      warmstart_s: tuple[float, float]) -> dict[str, float]:
    """Estimated time (s) of the per-mission ``optimize`` jobs of a campaign over the strata's missions:
    missions x (per_job_s + seeds x (flight_times x mean per-solve time + mean warm start)), with its
    standard error; per_job_s: one job's start-up and set-up, s; warmstart_s: (mean, s.e.) of one warm
    start, s.  No shared sweeps assumed.  Also returns the missions and the means (s); ``per_mission_s``
    is one mission's job (all its seeds)."""
    missions = sum(s.total for s in strata)
    solve, solve_se = stratified_mean(strata)
    its, its_se = stratified_mean(strata, "iterations")
    ws, ws_se = warmstart_s
    per_mission = per_job_s + seeds * (flight_times * solve + ws)
    se = seeds * math.hypot(flight_times * solve_se, ws_se)
    return {"missions": missions, "solve_s": solve, "solve_se_s": solve_se, "iterations": its,
            "iterations_se": its_se, "warmstart_s": ws,
            "warmstart_se_s": ws_se, "per_mission_s": per_mission, "job_s": missions * per_mission,
            "job_se_s": missions * se}


def _pm(value: float, se: float, digits: int = 2) -> str:
    return f"{value:.{digits}f} +- " + (f"{se:.{digits}f}" if math.isfinite(se) else "n/a")


def campaign_table(sites: Sequence[int], estimates: Sequence[Mapping[str, float]], sampled: Sequence[str],
                   seeds: int, flight_times: int, per_job_s: float) -> str:
    """Markdown: the campaign estimates (:func:`campaign_job_time`) for each number of sites, the ratio to
    the first and the growth exponent against the number of sites, row by row."""
    e0 = estimates[0]
    head = [f"{n} sites" + (" (baseline)" if i == 0 else "") for i, n in enumerate(sites)]
    rows = [
        ("ordered missions n (n - 1)", [f"{e['missions']:d}" for e in estimates],
         [e["missions"] for e in estimates]),
        ("missions measured", list(sampled), None),
        ("mean per-solve time, s (+- s.e.)", [_pm(e["solve_s"], e["solve_se_s"]) for e in estimates],
         [e["solve_s"] for e in estimates]),
        ("mean SCP iterations per solve (+- s.e.)",
         [_pm(e["iterations"], e["iterations_se"], 1) for e in estimates],
         [e["iterations"] for e in estimates]),
        ("mean BO warm start, s (+- s.e.; pooled)",
         [_pm(e["warmstart_s"], e["warmstart_se_s"]) for e in estimates],
         [e["warmstart_s"] for e in estimates]),
        (f"per mission job: {per_job_s:.1f} s overhead + {seeds} x ({flight_times} solves + warm start), s",
         [f"{e['per_mission_s']:.1f}" for e in estimates], [e["per_mission_s"] for e in estimates]),
        (f"campaign job time ({seeds} seeds), h (+- s.e.)",
         [_pm(e["job_s"] / 3600, e["job_se_s"] / 3600) for e in estimates], [e["job_s"] for e in estimates]),
    ]
    lines = ["| | " + " | ".join(head) + " | ratio | exponent |", "|---" * (len(sites) + 3) + "|"]
    for name, cells, values in rows:
        if values is None:
            lines.append(f"| {name} | " + " | ".join(cells) + " | | |")
            continue
        ratio = " / ".join(f"x{v / values[0]:.2f}" for v in values[1:])
        slope = growth_exponent(sites, values)
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {ratio} | {slope:.2f} |")
    ratios = ", ".join(
        f"{n} sites x" + _pm(e["job_s"] / e0["job_s"], e["job_s"] / e0["job_s"]
                             * math.hypot(e["job_se_s"] / e["job_s"], e0["job_se_s"] / e0["job_s"]))
        for n, e in zip(sites[1:], estimates[1:], strict=True))
    lines += ["", f"Ratio of the campaign job time to the baseline: {ratios} (s.e.; errors taken as "
                  "independent)."]
    return "\n".join(lines)


# ----------------------------------------------------------------------------------- measurement
@dataclasses.dataclass
class _Ctx:
    """What the measurements share: the config, the spacecraft, the gravity mesh, the safe and the paper
    models, the gravity description, the per-sweep-job load time (s) and the shape files found."""

    cfg: dict
    sc: Any
    shape: Any
    models: Any
    paper_models: Any
    gdesc: str
    load_s: float
    files: dict

    def scp(self, form: str) -> SCPSettings:
        """The config's SCP settings with ``formulation`` = form."""
        return dataclasses.replace(SCPSettings.from_config(self.cfg["scp"]), formulation=form)

    def body(self) -> BodyParams:
        """The config's body settings."""
        return BodyParams.from_config(self.cfg["body"])

    def warmstart_inputs(self, **overrides: Any) -> Any:
        """The warm start's settings (:class:`hoplib.mission.solve.WarmStartInputs`), the config's
        ``warmstart`` section with ``overrides``."""
        from hoplib.mission.solve import WarmStartInputs

        ws = WarmStartSettings.from_config({**self.cfg["warmstart"], **overrides})
        return WarmStartInputs(ws, self.sc, self.body())

    def setup(self, mid: str, pair: Sequence[str], sites_km: Mapping[str, Any], form: str,
              models: Any = None) -> Any:
        """The :class:`hoplib.mission.setup.HopSetup` of mission ``mid`` = pair (site names of ``sites_km``)
        in formulation ``form`` (sites projected onto the clearance shape when safe)."""
        from hoplib.mission.inputs import mission_from_sites
        from hoplib.mission.setup import setup_for

        a, b = pair
        sl = {"id": mid, "origin": a, "target": b, "sites_km": {a: sites_km[a], b: sites_km[b]}}
        coarse = mission_from_sites(self.shape, sl, self.body())
        models = models or (self.paper_models if form == "paper" else self.models)
        return setup_for(self.shape, models, coarse, self.scp(form), self.gdesc)

    def problem(self, setup: Any, n: int, tf_h: float) -> Any:
        """The hop of ``setup`` with N = n intervals at ``tf_h`` h (seed 0)."""
        return setup.problem(tf_h, n, self.sc, float(self.body().omega_rad_s), 0)


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _context(a: argparse.Namespace) -> _Ctx:
    from hoplib.config import load_config
    from hoplib.data import locate
    from hoplib.mission.setup import load_models
    from hoplib.models.geometry import surface_index

    cfg = load_config(a.config)
    d = cfg["data"]
    files = {name: locate(name, d["files"], d["search_path_env"])
             for name in dict.fromkeys([d["shape"], d["clearance_shape"], d["audit_shape"], *MESHES])}
    paths = {"shape": files[d["shape"]], "clearance": files[d["clearance_shape"]],
             "audit": files[d["audit_shape"]], "grid": a.grid}
    t = time.perf_counter()
    shape, models, gdesc = load_models(paths, SCPSettings.from_config(cfg["scp"]),
                                       BodyParams.from_config(cfg["body"]), fallback=True)
    surface_index(models.clearance)
    surface_index(shape)
    load_s = time.perf_counter() - t
    paper = dataclasses.replace(models, clearance=shape)
    return _Ctx(cfg, Spacecraft.from_config(cfg["spacecraft"]), shape, models, paper, gdesc, load_s, files)


def _startup_s() -> float:
    """Wall time (s) of a fresh interpreter importing the campaign's solver stack (one job's start-up)."""
    import hoplib

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(Path(hoplib.__file__).resolve().parents[1]),
                                         env.get("PYTHONPATH", "")])
    t = time.perf_counter()
    code = "import hoplib.steps.optimize, hoplib.mission.sweep, hoplib.mission.solve, hoplib.warmstart"
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
    return time.perf_counter() - t


def _step_timer(ctx: _Ctx, setup: Any, form: str, n: int, tf_h: float) -> Callable[[], float]:
    """A function returning the wall time (s) of one SCP iteration (``HopSolver.step``) of ``setup`` (N = n,
    ``tf_h`` h) from the straight-line reference, each call from a fresh state; one untimed call made."""
    from hoplib.scp import Formulation, HopSolver, Reference

    p = ctx.problem(setup, n, tf_h)
    solver = HopSolver(p, setup.models, Formulation.from_settings(ctx.scp(form)))
    ref = Reference(np.linspace(p.r0, p.rf, n + 1), init="line")
    solver.step(solver.initial_state(ref))

    def one() -> float:
        state = solver.initial_state(ref)
        t = time.perf_counter()
        solver.step(state)
        return time.perf_counter() - t

    return one


def _medians(timers: Sequence[Callable[[], float]], repeats: int) -> list[float]:
    """Median of ``repeats`` calls of each timer (s), taken in rounds (each timer once per round), so that a
    drift of the machine's load falls on all alike."""
    ts: list[list[float]] = [[] for _ in timers]
    for _ in range(repeats):
        for k, timer in enumerate(timers):
            ts[k].append(timer())
    return [float(np.median(t)) for t in ts]


def _timed_solve(ctx: _Ctx, setup: Any, form: str, n: int, tf_h: float) -> tuple[float, Any]:
    """(wall s, HopSolution) of ``solve_hop`` from the straight line, N = n, at ``tf_h`` h."""
    from hoplib.scp import Reference, solve_hop

    p = ctx.problem(setup, n, tf_h)
    ref = Reference(np.linspace(p.r0, p.rf, n + 1), init="line")
    t = time.perf_counter()
    sol = solve_hop(p, ref, setup.models, ctx.scp(form))
    return time.perf_counter() - t, sol


def _solve_note(sol: Any) -> str:
    return f"{sol.iterations} it" + ("" if sol.converged else f", {sol.status}")


def _in_solve_median(sol: Any) -> float:
    its = [float(r["total_s"]) for r in (sol.log or []) if r.get("total_s") is not None]
    return float(np.median(its)) if its else math.nan


def _part_intervals(ctx: _Ctx, plan: Plan) -> str:
    """Part 1: one iteration and whole solves against N (safe, and the paper formulation)."""
    from hoplib.bench.scp import TF_H

    sites, missions = ctx.cfg["sites_km"], ctx.cfg["missions"]
    m0 = plan.missions[0]
    series: dict[str, list[float]] = {}
    notes: dict[str, list[str]] = {}
    for form in ("safe", "paper"):
        setup = ctx.setup(m0, missions[m0], sites, form)
        _log(f"part 1: {form} iterations against N")
        timers = [_step_timer(ctx, setup, form, n, TF_H.get(m0, 2.0)) for n in N_SIZES]
        series[f"{form}: one iteration, {m0} (median of {plan.repeats})"] = _medians(timers, plan.repeats)
    for form, mids in (("safe", plan.missions), ("paper", plan.paper_missions)):
        for mid in mids:
            setup = ctx.setup(mid, missions[mid], sites, form)
            tf_h = TF_H.get(mid, 2.0)
            walls, meds, its = [], [], []
            for n in N_SIZES:
                _log(f"part 1: {form} {mid} solve_hop N = {n}")
                wall, sol = _timed_solve(ctx, setup, form, n, tf_h)
                walls.append(wall)
                meds.append(_in_solve_median(sol))
                its.append(_solve_note(sol))
            key = f"{form}: {mid} solve_hop, t_f {tf_h:g} h"
            series[key], notes[key] = walls, its
            series[f"{form}: {mid} in-solve median iteration"] = meds
    text = scaling_table("N", N_SIZES, series, N_BASE, notes)
    return (f"## 1. Against the number of intervals N (baseline N = {N_BASE})\n\n"
            f"One iteration: `HopSolver.step` (linearization + {ctx.cfg['scp']['conic_solver']} solve) "
            "from the straight-line "
            "reference, each repeat from a fresh state after an untimed call, the repeats taken in rounds "
            "over the sizes.  `solve_hop`: the whole solve "
            "from the straight line (iterations, audits, polish), 'it' = SCP iterations; in-solve median: "
            "median iteration time of that solve's log.  Safe formulation on the clearance shape "
            f"({len(ctx.models.clearance.faces)} plates), paper formulation on the gravity mesh "
            f"({len(ctx.shape.faces)} plates).\n\n" + text)


def _part_meshes(ctx: _Ctx, plan: Plan) -> str:
    """Part 2: one safe iteration (N = 300) against the clearance mesh's plate count."""
    from hoplib.bench.scp import TF_H
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import surface_index

    m0 = plan.missions[0]
    plates, timers = [], []
    clear_name = ctx.cfg["data"]["clearance_shape"]
    for name in MESHES:
        _log(f"part 2: clearance mesh {name}")
        mesh = ctx.models.clearance if name == clear_name else load_shape(ctx.files[name])
        surface_index(mesh)
        models = dataclasses.replace(ctx.models, clearance=mesh)
        setup = ctx.setup(m0, ctx.cfg["missions"][m0], ctx.cfg["sites_km"], "safe", models)
        plates.append(len(mesh.faces))
        timers.append(_step_timer(ctx, setup, "safe", N_BASE, TF_H.get(m0, 2.0)))
    times = _medians(timers, plan.repeats)
    base = plates[MESHES.index(MESH_BASE)]
    text = scaling_table("plates", plates, {f"safe: one iteration, {m0}, N = {N_BASE} (median of "
                                            f"{plan.repeats})": times}, base)
    return (f"## 2. Against the clearance mesh (safe, N = {N_BASE}, baseline {MESH_BASE})\n\n"
            "One iteration as in part 1, the sites projected onto each mesh; gravity and audit shapes "
            "unchanged.\n\n" + text)


def _sample(ids: Sequence[str], k: int | None, rng: np.random.Generator) -> list[str]:
    if k is None or k >= len(ids):
        return list(ids)
    return [ids[i] for i in sorted(rng.choice(len(ids), size=k, replace=False))]


def _measure_mission(ctx: _Ctx, mid: str, pair: Sequence[str], sites_km: Mapping[str, Any],
                     warmstart: bool) -> dict:
    """One mission of part 3: the safe solve (N = scp.n_intervals, straight line, middle flight time of
    tf_grid_h) and, when asked, the BO warm start as the pipeline runs it (first flight time, seed 0)."""
    from hoplib.mission.solve import compute_warmstart

    tf = ctx.cfg["tf_grid_h"]
    setup = ctx.setup(mid, pair, sites_km, "safe")
    n = int(ctx.cfg["scp"]["n_intervals"])
    wall, sol = _timed_solve(ctx, setup, "safe", n, float(tf[len(tf) // 2]))
    row = {"mission": mid, "pair": f"{pair[0]}->{pair[1]}", "chord_km": setup.mission.chord_km,
           "solve_s": wall, "iterations": sol.iterations, "status": sol.status, "warmstart_s": math.nan}
    if warmstart:
        t = time.perf_counter()
        compute_warmstart(ctx.shape, ctx.models.gravity, setup.coarse_mission, 0, "bo", float(tf[0]),
                          ctx.warmstart_inputs())
        row["warmstart_s"] = time.perf_counter() - t
    _log(f"part 3: {mid} {row['pair']}: {sol.status} after {sol.iterations} it, {wall:.1f} s"
         + (f", warm start {row['warmstart_s']:.1f} s" if warmstart else ""))
    return row


def _warm_up(ctx: _Ctx, plan: Plan) -> float:
    """Untimed first calls (numba cache loads, solver and BO imports); returns their wall time (s)."""
    from hoplib.mission.solve import compute_warmstart

    t = time.perf_counter()
    m0 = plan.missions[0]
    pair = ctx.cfg["missions"][m0]
    for form in ("safe", "paper"):
        _timed_solve(ctx, ctx.setup(m0, pair, ctx.cfg["sites_km"], form), form, N_SIZES[0], 2.0)
    setup = ctx.setup(m0, pair, ctx.cfg["sites_km"], "safe")
    compute_warmstart(ctx.shape, ctx.models.gravity, setup.coarse_mission, 0, "bo", 2.0,
                      ctx.warmstart_inputs(n_trials=3))
    return time.perf_counter() - t


def _part_sites(ctx: _Ctx, plan: Plan) -> str:
    """Part 3: campaign job time, 5 sites (the paper's) against 10 (five by farthest-point sampling)."""
    sites = extend_sites(ctx.shape, ctx.cfg["sites_km"], SITES_TOTAL)
    old = dict(ctx.cfg["missions"])
    old_pairs = {tuple(p) for p in old.values()}
    new = {k: p for k, p in ordered_missions(list(sites)).items() if tuple(p) not in old_pairs}
    rng = np.random.default_rng(plan.seed)
    old_ids, new_ids = _sample(list(old), plan.old_sample, rng), _sample(list(new), plan.new_sample, rng)
    # the two groups measured interleaved (a drift of the machine's load falls on both alike), the warm
    # starts spread over the run
    order = interleave([old_ids, new_ids])
    timed = {order[int(i)] for i in np.linspace(0, len(order) - 1, min(plan.warmstarts, len(order))).round()}
    by_id = {r["mission"]: r for r in (_measure_mission(ctx, m, {**old, **new}[m], sites, m in timed)
                                       for m in order)}
    rows = [by_id[m] for m in old_ids + new_ids]
    strata = [Stratum(total, tuple(by_id[m]["solve_s"] for m in ids),
                      tuple(by_id[m]["iterations"] for m in ids))
              for ids, total in ((old_ids, len(old)), (new_ids, len(new)))]
    ws = mean_se([r["warmstart_s"] for r in rows if np.isfinite(r["warmstart_s"])])
    per_job = _startup_s() + ctx.load_s
    seeds, n_tf = len(ctx.cfg["seeds"]), len(ctx.cfg["tf_grid_h"])
    est = [campaign_job_time(strata[:k], seeds, n_tf, per_job, ws) for k in (1, 2)]
    first = f"{len(old_ids)} of {len(old)}"
    sampled = [first, f"{first} + {len(new_ids)} of {len(new)}"]
    table = campaign_table([len(ctx.cfg["sites_km"]), SITES_TOTAL], est, sampled, seeds, n_tf, per_job)
    return _sites_text(ctx, plan, sites, rows, table, per_job)


def _sites_text(ctx: _Ctx, plan: Plan, sites: Mapping[str, Any], rows: list[dict], table: str,
                per_job: float) -> str:
    """Part 3's section: the sites, the estimator, the table and the per-mission measurements."""
    tf = ctx.cfg["tf_grid_h"]
    n_old = len(ctx.cfg["sites_km"])
    extra = list(sites.items())[n_old:]
    new_sites = ", ".join(f"{k} ({', '.join(f'{c:.3f}' for c in v)})" for k, v in extra)
    conv = sum(r["status"] == "converged" for r in rows)
    text = [
        f"## 3. Campaign job time against the number of sites ({n_old} -> {SITES_TOTAL})",
        f"Sites: the paper's {', '.join(list(sites)[:n_old])} and {len(extra)} more by farthest-point "
        f"sampling on the vertices of {ctx.cfg['data']['shape']} from the paper's sites (straight-line "
        f"distance, deterministic): {new_sites} km.",
        "Estimator: campaign job time = missions x (per-job overhead + seeds x (flight times x mean "
        "per-solve time + mean BO warm start)): one `optimize` job per mission running all its seeds, as "
        "the pipeline does, with no shared sweeps (an upper bound: seeds whose BO lands on the same control "
        "point share one sweep).  Per-solve time: `solve_hop` (safe, "
        f"N = {ctx.cfg['scp']['n_intervals']}, straight-line reference, t_f = {tf[len(tf) // 2]:g} h, the "
        f"middle of tf_grid_h) on the paper missions measured and on a fixed random sample (seed "
        f"{plan.seed}) of the missions touching a new site; the 10-site mean is the stratified mean "
        "(paper missions weighted 20/90, the others 70/90); the two groups are measured interleaved, so "
        "that a drift of the machine's load falls on both alike.  "
        "In the campaign only each sweep's first solve starts from the warm start, the others from the "
        "previous flight time's solution, so the absolute time is an overestimate; the ratio is the figure.  "
        f"BO warm start: `compute_warmstart` as the pipeline runs it (t_f {tf[0]:g} h, seed 0) on "
        f"{plan.warmstarts} missions spread over the run, one mean for every mission (its "
        "cost is n_trials evaluations of a cost of fixed size).  "
        f"Per-job overhead ({per_job:.1f} s): one job start-up per mission (a fresh interpreter importing "
        "the solver stack, measured once) plus the job's shape and gravity loading "
        f"({ctx.load_s:.1f} s).  Left out: the fixed "
        "per-campaign jobs (data provisioning, gravity grid, catalog, tables, studies), the selection's own "
        f"work and the scheduler's.  {conv} of {len(rows)} measured solves converged from the straight line "
        "(the others' time counts as measured).",
        table,
        "<details><summary>per-mission measurements</summary>",
        "| mission | pair | chord km | status | iterations | solve s | warm start s |\n"
        "|---|---|---|---|---|---|---|\n" + "\n".join(
            f"| {r['mission']} | {r['pair']} | {r['chord_km']:.1f} | {r['status']} | {r['iterations']} | "
            f"{r['solve_s']:.2f} | " + (f"{r['warmstart_s']:.1f}" if np.isfinite(r["warmstart_s"]) else "")
            + " |" for r in rows),
        "</details>",
    ]
    return "\n\n".join(text)


def _parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="hoplib bench scaling", description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(Path(__file__).resolve().parents[3] / "config" / "config.yaml"))
    ap.add_argument("--grid", default=None, help="gravity grid file (with scp.gravity_source: grid)")
    ap.add_argument("--output", default=str(OUTPUT), help=f"Markdown table (default {OUTPUT})")
    ap.add_argument("--quick", action="store_true", help="fewer repeats, one mission, smaller samples")
    ap.add_argument("--missions", default=None, help="missions of part 1 (default M01,M03; quick M01)")
    ap.add_argument("--sample", type=int, default=None,
                    help="missions touching a new site measured (default 10, quick 5)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the mission sample")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    a = _parse(argv)
    plan = QUICK if a.quick else DEFAULT
    if a.missions:
        plan = dataclasses.replace(plan, missions=tuple(m for m in a.missions.split(",") if m))
    if a.sample is not None:
        plan = dataclasses.replace(plan, new_sample=a.sample)
    plan = dataclasses.replace(plan, seed=a.seed)
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    ctx = _context(a)
    unknown = [m for m in plan.missions + plan.paper_missions if m not in ctx.cfg["missions"]]
    if unknown:
        raise SystemExit(f"--missions: {', '.join(unknown)} not in the config's missions")
    warm = _warm_up(ctx, plan)
    parts = [_part_intervals(ctx, plan), _part_meshes(ctx, plan), _part_sites(ctx, plan)]
    head = (f"# Scaling benchmark{' (--quick)' if a.quick else ''}\n\n"
            f"All times measured in one run (wall s) and given as ratios to the baseline of the same run; "
            "exponent: least-squares slope of log time against log size.  Gravity: "
            f"{ctx.gdesc}; audit shape {ctx.cfg['data']['audit_shape']}; conic solver "
            f"{ctx.cfg['scp']['conic_solver']}.  Untimed warm-up {warm:.1f} s; "
            f"whole run {time.perf_counter() - t0:.0f} s; 1-minute load average {load0:.2f} at the start, "
            f"{os.getloadavg()[0]:.2f} at the end, on {os.cpu_count()} cores.")
    text = "\n\n".join([head, *parts]) + "\n"
    out = Path(a.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
