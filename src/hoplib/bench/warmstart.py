"""Benchmark and seed-0 characterization of the BO warm start: ``python -m hoplib.bench.warmstart``.

Prints
1. wall time of one warm start (``n_trials`` GP evaluations, exact polyhedral gravity) for a few missions,
   with the share spent in the J_BO evaluations (after a warm-up call that compiles the numba kernels);
   (those of the config's missions; else its first);
2. a seed-0 characterization over the config's missions at one flight time (default: the sweep's first
   point): missions whose BO reference clears the body, worst BO penetration, worst straight-chord
   penetration, control points on the box boundary, for each ``accel_unit`` (and, for m/s^2, without the
   log transform of the objective).

Options: ``--config PATH``, ``--tf-h H``, ``--seed S``, ``--trials N``, ``--units km/s^2,m/s^2,mm/s^2``,
``--timing-only``, ``--no-raw`` (skip the untransformed-objective row).  The shape is found through
HOPLIB_DATA_DIR (``data.search_path_env``) or downloaded and verified.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from hoplib.config import BodyParams, Spacecraft, load_config  # noqa: E402
from hoplib.data import locate  # noqa: E402
from hoplib.models.body import load_shape, mission_catalog  # noqa: E402
from hoplib.models.gravity.polyhedron import PolyhedralGravity  # noqa: E402
from hoplib.warmstart import ACCEL_UNITS, BezierCost, WarmStartLeg, bo_warmstart, line_warmstart  # noqa: E402

TIMING_MISSIONS = ("M02", "M05", "M08", "M14")


def _setup(cfg_path: str | None):
    cfg = load_config(cfg_path)
    d = cfg["data"]
    shape = load_shape(locate(d["shape"], d["files"], d["search_path_env"]))
    body = BodyParams.from_config(cfg["body"])
    sc = Spacecraft.from_config(cfg["spacecraft"])
    cat = mission_catalog(shape, cfg["sites_km"], cfg["missions"], body.mu_km3_s2, body.mean_radius_km)
    grav = PolyhedralGravity(shape, body.density_kg_m3)
    return cfg, shape, body, sc, cat, grav


@dataclass(frozen=True)
class _Bench:
    """The benchmark's inputs: shape, body and spacecraft settings, mission catalog, exact gravity, flight
    time (h and s), seed, the warm-start config section and the acceleration units to compare."""

    shape: Any
    body: BodyParams
    sc: Spacecraft
    cat: dict
    grav: PolyhedralGravity
    tf_h: float
    tf: float
    seed: int
    ws_cfg: dict
    units: list

    def bo(self, m, settings: dict):
        """BO warm start of mission ``m`` with the warm-start section ``settings``."""
        leg = WarmStartLeg(m.origin.position, m.target.position, self.tf, self.body.omega_rad_s)
        return bo_warmstart(leg, self.grav, self.shape, settings, self.sc, self.seed)


def _parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="python -m hoplib.bench.warmstart", description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=None)
    ap.add_argument("--tf-h", type=float, default=None, help="flight time, h (default: first tf_grid_h)")
    ap.add_argument("--seed", type=int, default=None, help="default: ablation.seed")
    ap.add_argument("--trials", type=int, default=None, help="GP evaluations (default: warmstart.n_trials)")
    ap.add_argument("--units", default="km/s^2,m/s^2,mm/s^2")
    ap.add_argument("--timing-only", action="store_true")
    ap.add_argument("--no-raw", action="store_true")
    return ap.parse_args(argv)


def _bench(a: argparse.Namespace) -> _Bench:
    cfg, shape, body, sc, cat, grav = _setup(a.config)
    tf_h = a.tf_h if a.tf_h is not None else float(cfg["tf_grid_h"][0])
    seed = a.seed if a.seed is not None else int(cfg["ablation"]["seed"])
    ws_cfg = dict(cfg["warmstart"])
    if a.trials is not None:
        ws_cfg["n_trials"] = a.trials
    units = [u.strip() for u in a.units.split(",") if u.strip()]
    for u in units:
        if u not in ACCEL_UNITS:
            raise SystemExit(f"--units: unknown unit {u!r}; choose from {sorted(ACCEL_UNITS)}")
    return _Bench(shape, body, sc, cat, grav, tf_h, tf_h * 3600.0, seed, ws_cfg, units)


def _timing(b: _Bench) -> None:
    """Part 1: one J_BO evaluation and whole warm starts of the timing missions (wall, CPU, J_BO share)."""
    missions = [m for m in TIMING_MISSIONS if m in b.cat] or list(b.cat)[:1]
    m0 = b.cat[missions[0]]
    t0 = time.perf_counter()
    b.bo(m0, dict(b.ws_cfg, n_trials=3))
    print(f"warm-up (numba compile + first calls): {time.perf_counter() - t0:.2f} s")
    cost = BezierCost(m0.origin.position, m0.target.position, b.tf, b.grav, b.shape, b.sc.u_max_kms2,
                      b.body.omega_rad_s, b.ws_cfg)
    p = np.array([1.0, 2.0, 3.0])
    n_rep = 50
    t0 = time.perf_counter()
    for _ in range(n_rep):
        cost(p)
    t_eval = (time.perf_counter() - t0) / n_rep
    print(f"one J_BO evaluation ({len(cost.S)} gravity nodes, {cost.n_nodes} clearance nodes): "
          f"{t_eval * 1e3:.2f} ms")
    print(f"load average before timing: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print("\n| mission | wall (s) | CPU (s) | J_BO share of wall | P1* (km) | clears |")
    print("|---|---|---|---|---|---|")
    walls, cpus = [], []
    for mid in missions:
        c0 = time.process_time()
        ws = b.bo(b.cat[mid], b.ws_cfg)
        cpus.append(time.process_time() - c0)
        walls.append(ws.wall_s)
        share = ws.n_trials * t_eval / ws.wall_s
        p1 = np.round(ws.p1_km, 2).tolist()
        print(f"| {mid} | {ws.wall_s:.2f} | {cpus[-1]:.2f} | {share:.1%} | {p1} | {ws.clears} |")
    print(f"mean warm-start wall time: {np.mean(walls):.2f} s (max {np.max(walls):.2f} s); "
          f"mean CPU {np.mean(cpus):.2f} s; load average after: {os.getloadavg()[0]:.2f}")


def _line_penetrations(b: _Bench) -> dict:
    """Straight-chord penetration (km) per mission, printed with the J_BO endpoint offset."""
    line_pen = {}
    for mid, m in b.cat.items():
        leg = WarmStartLeg(m.origin.position, m.target.position, b.tf, b.body.omega_rad_s)
        ln = line_warmstart(leg, b.grav, b.shape, b.ws_cfg, b.sc)
        line_pen[mid] = ln.max_penetration_km
    worst_line = max(line_pen, key=line_pen.get)
    n_line_pen = sum(v > 0 for v in line_pen.values())
    print(f"\nstraight chord: {n_line_pen}/{len(b.cat)} penetrate; "
          f"worst {line_pen[worst_line]:.2f} km ({worst_line})")
    endpoint = 2 * b.ws_cfg["weights"][1] * np.exp(20 * b.ws_cfg["phi_buf_km"])
    print(f"endpoint offset of J_BO (phi = 0 at both sites, independent of P1): 2 w2 e^(20 phi_buf) = "
          f"{endpoint:.3e}")
    return line_pen


def _variants(b: _Bench, variants: list) -> dict:
    """Seed-0 BO over every mission for each (accel unit, objective transform); prints the summary table
    and returns per variant {mission: (clears, penetration km, P1 on box, P1 km, effort term)}."""
    rows = []
    per_mission: dict[tuple[str, str], dict[str, tuple]] = {}
    for unit, tr in variants:
        s = dict(b.ws_cfg, accel_unit=unit, objective_transform=tr)
        res = {}
        t0 = time.perf_counter()
        for mid, m in b.cat.items():
            ws = b.bo(m, s)
            on_box = bool(np.any(np.isclose(np.abs(ws.p1_km), b.ws_cfg["control_box_km"])))
            res[mid] = (ws.clears, ws.max_penetration_km, on_box, ws.p1_km, ws.terms["effort"])
        wall = time.perf_counter() - t0
        per_mission[(unit, tr)] = res
        worst = max(res, key=lambda k: res[k][1])
        rows.append((unit, tr, sum(r[0] for r in res.values()), res[worst][1], worst,
                     sum(r[2] for r in res.values()), np.median([r[4] for r in res.values()]), wall))
    print(f"\n| accel unit | objective | clears (of {len(b.cat)}) | worst BO pen. (km) | P1* on box | "
          f"median w1-term | sweep wall (s) |")
    print("|---|---|---|---|---|---|---|")
    for unit, tr, n_clear, wp, wm, n_box, eff, wall in rows:
        print(f"| {unit} | {'ln J' if tr == 'log' else 'J'} | {n_clear} | {wp:.3f} ({wm}) | {n_box} | "
              f"{eff:.3g} | {wall:.1f} |")
    print("paper (MATLAB bayesopt): clears 16/20, worst BO penetration <= 0.92 km, chord 4.5 km")
    return per_mission


def _per_mission(b: _Bench, variants: list, per_mission: dict, line_pen: dict) -> None:
    ref = per_mission[variants[0]]
    print(f"\nper mission ({variants[0][0]}, ln J): P1* km, BO penetration km, chord penetration km")
    print("| mission | P1* (km) | BO pen. | chord pen. | P1* differs from other units |")
    print("|---|---|---|---|---|")
    for mid in b.cat:
        c, pen, _, p1, _ = ref[mid]
        diff = [f"{u}" for (u, tr), r in per_mission.items()
                if tr == "log" and (u, tr) != variants[0] and not np.allclose(r[mid][3], p1, atol=1e-6)]
        print(f"| {mid} | {np.round(p1, 2).tolist()} | {pen:.3f} | {line_pen[mid]:.2f} | "
              f"{', '.join(diff) or '-'} |")


def main(argv: list[str] | None = None) -> None:
    a = _parse(argv)
    b = _bench(a)
    print(f"# warm-start benchmark: t_f = {b.tf_h} h, seed {b.seed}, {b.ws_cfg['n_trials']} GP evaluations, "
          f"N = {b.ws_cfg['n_nodes']}, exact polyhedral gravity ({len(b.shape.faces)} faces), "
          f"u_max = {b.sc.u_max_kms2:.3e} km/s^2 = {b.sc.u_max_kms2 * 1e3:.3f} m/s^2")
    _timing(b)
    if a.timing_only:
        return
    line_pen = _line_penetrations(b)
    variants = [(u, "log") for u in b.units]
    if not a.no_raw and "m/s^2" in b.units:
        variants.append(("m/s^2", "none"))
    per_mission = _variants(b, variants)
    _per_mission(b, variants, per_mission, line_pen)


if __name__ == "__main__":
    main()
