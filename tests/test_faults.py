"""Fault injection (marker ``faults``; not in the default run: ``python -m pytest -q -m faults``).

- a corrupt intermediate Parquet (truncated, or a damaged page behind an intact footer) read downstream: the
  error names the file and nothing is written;
- a writer SIGKILLed while it writes (a temporary file is seen on disk at the moment of the kill): the target
  path afterwards is absent or a complete earlier version, never a partial one;
- a solver failure injected into one sweep point (the real solver stopped after two interior-point
  iterations, hoplib.scp.solve_hop's ``solver_opts``): the sweep, selection, catalog and tables complete,
  the point is recorded as ``solver_failed`` and the summary table counts and names it;
- the smoke DAG (config/smoke.yaml, in a copy of the repository) SIGKILLed with its jobs in the middle of an
  optimize job's sweep (its warm start written, its front not), unlocked and resumed: the tables are
  byte-identical to an uninterrupted run;
- a truncated and touched front (the output of an optimize job that the catalog reads) of a finished smoke
  run: the next run fails in ``catalog`` naming the file, and so does the one after it (it must not say
  "Nothing to be done"); once the file is removed its optimize job is scheduled again.

The first three use the committed stand-in body (no PDS files); the DAG tests need the PDS files (skipped
without them) and take up to half an hour on two busy cores (three smoke runs, one killed midway).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import REPO, STANDIN, find_data

from hoplib.config import BodyParams, SCPSettings, Spacecraft, WarmStartSettings, validate_config
from hoplib.mission.inputs import mission_from_sites
from hoplib.mission.solve import WarmStartInputs, compute_sweep, compute_warmstart
from hoplib.mission.timegrid import tf_tag

pytestmark = pytest.mark.faults

# ------------------------------------------------------------------------------ in-process sweep chain
TF_GRID = [1.5, 2.0, 4.0]
FAIL_TF_H = 2.0
N = 30


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    """A real 3-point sweep on the stand-in body (N = 30, exact gravity, straight-line warm start) with the
    solver stopped after 2 interior-point iterations at t_f = 2 h, written, selected, catalogued, tabled."""
    import hoplib.mission.sweep as hsweep
    from hoplib.config import DEFAULT_CONFIG
    from hoplib.models.body import load_shape
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.report.tables import write_tables
    from hoplib.steps.catalog import build_catalog
    from hoplib.steps.optimize import run_selection
    from hoplib.steps.trajectory import write_trajectory

    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["scp"]["n_intervals"] = N
    cfg["warmstart"]["n_nodes"] = N
    cfg = validate_config(cfg)
    shape = load_shape(STANDIN)
    gravity = PolyhedralGravity(shape, cfg["body"]["density_kg_m3"])
    a = int(np.argmax(shape.vertices[:, 2]))
    b = int(np.argmin(np.abs(np.linalg.norm(shape.vertices - shape.vertices[a], axis=1) - 8.0)))
    sites = {"A": shape.vertices[a].tolist(), "B": shape.vertices[b].tolist()}
    sc, body = Spacecraft.from_config(cfg["spacecraft"]), BodyParams.from_config(cfg["body"])
    ms = mission_from_sites(shape, {"id": "M01", "origin": "A", "target": "B", "sites_km": sites}, body)
    # the paper formulation: this test is about how a failure travels, not about the safety audit;
    # Clarabel, whose max_iter the injection sets (hopipm hands a stopped subproblem to its fallback)
    scp = dataclasses.replace(SCPSettings.from_config(cfg["scp"]), formulation="paper",
                              conic_solver="clarabel")
    ws = compute_warmstart(shape, gravity, ms, 0, "line", TF_GRID[0],
                           WarmStartInputs(WarmStartSettings.from_config(cfg["warmstart"]), sc, body))

    real = hsweep.solve_hop
    injected = []

    def failing_at_2h(problem, ref, models, settings, solver_opts=None):
        if abs(problem.tf_s - FAIL_TF_H * 3600.0) < 1e-6:
            injected.append(problem.tf_s)
            solver_opts = {"max_iter": 2}
        return real(problem, ref, models, settings, solver_opts)

    from hoplib.mission.setup import setup_for
    from hoplib.scp import HopModels

    setup = setup_for(shape, HopModels(gravity, shape), ms, scp, "exact polyhedral gravity")
    mp = pytest.MonkeyPatch()
    mp.setattr(hsweep, "solve_hop", failing_at_2h)
    try:
        sols = compute_sweep(setup, ws, TF_GRID, scp, sc, body, 0)
    finally:
        mp.undo()
    out = tmp_path_factory.mktemp("chain")
    files = []
    for sol, tf in zip(sols, TF_GRID, strict=True):
        files.append(out / "sweep" / f"tf{tf_tag(tf)}.parquet")
        write_trajectory(sol, files[-1], ms, sc, shape, float(scp.glide_radius_km), {})
    sel = run_selection(files, sc, "utopia", out / "pareto.parquet", out / "selected.parquet")
    build_catalog([out / "pareto.parquet"], out / "catalog.parquet", out / "points.parquet")
    tables = {k: str(out / "tables" / f) for k, f in [("csv", "table3.csv"), ("md", "table3.md"),
              ("tex", "table3.tex"), ("summary", "summary.csv"), ("summary_md", "summary.md")]}
    write_tables(out / "catalog.parquet", out / "points.parquet", {}, sc, scp.d_safe_km,
                 scp.max_iterations, tables)
    return {"out": out, "files": files, "sols": sols, "sel": sel, "injected": injected, "tables": tables}


def test_injected_solver_failure_is_recorded_and_counted(chain):
    """The injection hit exactly one solve; its status is kept through the front, the sweep points and the
    summary table, which counts it; the selection is made among the converged points."""
    from hoplib.io import read_parquet

    assert chain["injected"] == [FAIL_TF_H * 3600.0]
    status = {tf: s.status for tf, s in zip(TF_GRID, chain["sols"], strict=True)}
    assert status[FAIL_TF_H] == "solver_failed"
    assert all(s.converged for tf, s in zip(TF_GRID, chain["sols"], strict=True) if tf != FAIL_TF_H), status
    _, md = read_parquet(chain["files"][TF_GRID.index(FAIL_TF_H)])
    assert md["status"] == "solver_failed" and md["converged"] is False
    pts, _ = read_parquet(chain["out"] / "points.parquet")
    assert pts.loc[pts["tf_h"] == FAIL_TF_H, "status"].tolist() == ["solver_failed"]
    assert chain["sel"]["converged"] and chain["sel"]["tf_h"] != FAIL_TF_H
    summary = pd.read_csv(chain["tables"]["summary"]).set_index("figure")
    assert summary.loc["sweep_not_converged", "value"] == 1
    assert "M01 seed 0 at 2 h: solver_failed" in summary.loc["sweep_not_converged", "description"]
    t3 = pd.read_csv(chain["tables"]["csv"])
    assert t3["n_seeds"].tolist() == [1] and t3["converged"].tolist() == [1]


@pytest.mark.parametrize("damage", ["truncate", "page"])
def test_corrupt_sweep_file_read_downstream_names_it(chain, tmp_path, damage):
    """A sweep file cut in half, or with 2000 bytes of its first data page overwritten (footer intact,
    so pyarrow itself does not say which file): the selection fails naming the file, writes nothing."""
    from hoplib.io import IOSchemaError
    from hoplib.steps.optimize import run_selection

    files = [tmp_path / f.name for f in chain["files"]]
    for src, dst in zip(chain["files"], files, strict=True):
        shutil.copyfile(src, dst)
    bad = files[1]
    raw = bytearray(bad.read_bytes())
    if damage == "truncate":
        raw = raw[: len(raw) // 2]
    else:
        raw[8:2008] = b"\xff" * 2000
    bad.write_bytes(bytes(raw))
    sc = Spacecraft(m_wet_kg=250.0, m_dry_kg=220.0, thrust_max_kN=0.0, isp_s=0.0, g0_m_s2=0.0)
    with pytest.raises(IOSchemaError, match=f"{bad}: not a readable Parquet table"):
        run_selection(files, sc, "utopia", tmp_path / "front.parquet",
                      tmp_path / "sel.parquet")
    assert not (tmp_path / "front.parquet").exists() and not (tmp_path / "sel.parquet").exists()


# --------------------------------------------------------------------------------- killed mid-write
_WRITER = textwrap.dedent(
    """
    import sys
    import numpy as np, pandas as pd
    from hoplib.io import write_parquet
    path = sys.argv[1]
    rng = np.random.default_rng(0)
    base = rng.standard_normal(400_000)
    k = 0
    while True:
        k += 1
        df = pd.DataFrame({"version": np.full(base.size, k), "x": base + k})
        write_parquet(df, path, {"version": k}, {"version": "1", "x": "km"})
    """
)


def test_writer_killed_mid_write_leaves_nothing_or_a_complete_file(tmp_path):
    """Six writers (hoplib.io.write_parquet rewriting one file in a loop) SIGKILLed the moment a temporary
    file is seen (the k-th writer in its k-th write): afterwards the target is absent (first write) or a
    complete version (its own metadata, every row of one version); only hidden temporaries are left."""
    import hoplib
    from hoplib.io import read_parquet

    env = dict(os.environ, PYTHONPATH=str(Path(hoplib.__file__).parents[1]), NUMBA_NUM_THREADS="1")
    target = tmp_path / "t.parquet"
    for trial in range(6):
        old = {p.name for p in tmp_path.glob(".t.parquet.*.tmp")}  # left by the earlier kills
        proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(target)], env=env)
        try:
            seen = _wait_for_temporary(tmp_path, proc, skip=trial, old=old)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
        assert seen, "the writer exited before a temporary file was seen"
        if trial == 0:  # killed in its first write: nothing, unless the rename just made it
            assert not target.exists() or read_parquet(target)[1]["version"] == 1
        else:  # killed in write trial + 1: the previous version, or the new one if the rename made it
            df, md = read_parquet(target)
            assert md["version"] in (trial, trial + 1)
            assert len(df) == 400_000 and set(df["version"]) == {md["version"]}
        visible = [p.name for p in tmp_path.iterdir() if not p.name.startswith(".")]
        assert visible in ([], ["t.parquet"])


def _wait_for_temporary(folder: Path, proc: subprocess.Popen, skip: int, old: set[str]) -> bool:
    """Wait (polling) until the writer's (skip+1)-th temporary file is seen; ``old`` ones do not count."""
    seen = set(old)
    while proc.poll() is None:
        tmp = {p.name for p in folder.glob(".t.parquet.*.tmp")}
        new = tmp - seen
        if new:
            seen |= new
            if len(seen - old) > skip:
                return True
        time.sleep(0.002)
    return False


# ------------------------------------------------------------------------------------- the smoke DAG
TABLES_EXCLUDED = {"benchmarks.csv", "benchmarks.md", "overhead.csv"}  # wall-clock timings


def _core_targets() -> list[str]:
    """The optimization part of the smoke DAG as the default target lists it: every chain file (warm start,
    sweep points, front, selection), the catalog and the tables built from them; the studies are left out to
    keep the killed-and-resumed runs short."""
    cfg = yaml.safe_load((REPO / "config" / "smoke.yaml").read_text())
    from hoplib.mission.timegrid import tf_tag

    out = ["results/catalog.parquet", "results/sweep_points.parquet", "results/tables/table3.csv",
           "results/tables/summary.csv"]
    for m in cfg["missions"]:
        for s in cfg["seeds"]:
            out += [f"results/warmstart/{m}/seed{s}.parquet", f"results/pareto/{m}/seed{s}.parquet",
                    f"results/selected/{m}/seed{s}.parquet"]
            out += [f"results/sweep/{m}/seed{s}/tf{tf_tag(t)}.parquet" for t in cfg["tf_grid_h"]]
    return out


_CORE_TARGETS = _core_targets()


def _copy_repo(dest: Path) -> Path:
    dest.mkdir(parents=True)
    shutil.copy2(REPO / "Snakefile", dest / "Snakefile")
    shutil.copy2(REPO / "environment.lock", dest / "environment.lock")
    for d in ("config", "workflow"):
        shutil.copytree(REPO / d, dest / d, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def _snakemake(root: Path, *args: str, popen: bool = False):
    import hoplib

    env = dict(os.environ, PYTHONPATH=str(Path(hoplib.__file__).parents[1]), NUMBA_NUM_THREADS="1",
               HOPLIB_DATA_DIR=str(find_data("eros001708.tab").parent),
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    cmd = [str(Path(sys.executable).parent / "snakemake"), *(args or _CORE_TARGETS), "--profile",
           "workflow/profiles/default", "-j1", "--configfile", "config/smoke.yaml"]
    if popen:
        return subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
                                start_new_session=True)
    return subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)


def _tables(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((root / "results" / "tables").iterdir())
            if p.name not in TABLES_EXCLUDED}


@pytest.fixture(scope="module")
def smoke_done(tmp_path_factory):
    """The smoke DAG run once, uninterrupted, in a copy of the repository."""
    find_data("eros001708.tab")
    root = _copy_repo(tmp_path_factory.mktemp("smoke") / "repo")
    r = _snakemake(root)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return root


def test_smoke_dag_sigkilled_and_resumed_gives_identical_tables(smoke_done, tmp_path):
    """SIGKILL to Snakemake and its jobs (the whole process group) while the second optimize job (M03, its
    first seed) sweeps (-j1: M01's two seeds done, the third warm start file written, the third front not);
    the lock is left behind (a plain rerun is refused); after --unlock the rerun redoes the cut-off job
    whole and every table equals the uninterrupted run's byte for byte."""
    root = _copy_repo(tmp_path / "repo")
    proc = _snakemake(root, popen=True)
    results = root / "results"
    try:
        while proc.poll() is None and len(list((results / "warmstart").glob("*/*.parquet"))) < 3:
            time.sleep(0.5)
        assert proc.poll() is None, "the DAG ended before the second optimize job reached its sweep"
        time.sleep(3.0)  # inside the sweep: loading, the first SCP iterations
        assert len(list((results / "pareto").glob("*/*.parquet"))) == 2, "not killed inside the second job"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert list((root / ".snakemake" / "locks").iterdir()), "no lock left by the killed run"
    refused = _snakemake(root)
    assert refused.returncode != 0 and "locked" in (refused.stdout + refused.stderr).lower()
    assert _snakemake(root, "--unlock").returncode == 0
    r = _snakemake(root)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    ref, got = _tables(smoke_done), _tables(root)
    assert sorted(got) == sorted(ref)
    assert [k for k in ref if ref[k] != got[k]] == []


def test_truncated_front_fails_every_rerun_until_replaced(smoke_done, tmp_path):
    """A front of the finished run cut in half and touched: the next run fails in catalog naming it, the run
    after that fails the same way (Snakemake deleted the catalog, so it must not say "Nothing to be done"
    and exit 0); with the file removed, the dry run schedules its optimize job again.  (The sweep files are
    no longer read by another job of this DAG: warm start, sweep and selection are one job.)"""
    root = tmp_path / "repo"
    shutil.copytree(smoke_done, root, symlinks=True)
    bad = root / "results" / "pareto" / "M01" / "seed0.parquet"
    bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 2])
    os.utime(bad)
    name = "results/pareto/M01/seed0.parquet: not a readable Parquet table"
    for attempt in (1, 2):
        r = _snakemake(root)
        out = r.stdout + r.stderr
        assert r.returncode != 0 and "Error in rule catalog" in out and name in out, (attempt, out[-3000:])
    bad.unlink()
    dry = _snakemake(root, *_CORE_TARGETS, "-n")
    assert dry.returncode == 0 and "rule optimize:" in dry.stdout, dry.stdout[-3000:]
    assert "wildcards: mission=M01" in dry.stdout, dry.stdout[-3000:]
