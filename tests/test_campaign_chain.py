"""One (mission, seed) chain in one process (hoplib.campaign.run_chain, workflow rule optimize): the same
files as the three steps run one after the other, and the job timing per step in the front's metadata."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from conftest import STANDIN

from hoplib import campaign
from hoplib.io import read_parquet

N = 30
TF_GRID = [1.5, 2.0]
TIMING_COLUMNS = ["sweep_s", "solver_s"]  # front columns holding wall-clock timings
PHYSICS_META = ("mission", "seed", "tf_h", "fuel_kg", "m_final_kg", "iterations", "converged", "status",
                "min_clearance_km", "init", "p1_km", "j_bo", "clears", "selected_tf_h", "selected_index")


@pytest.fixture(scope="module")
def setup():
    """The stand-in body (every plate model), exact gravity, N = 30, a 4-trial BO, a 2-point sweep."""
    from hoplib.body import load_shape
    from hoplib.config import DEFAULT_CONFIG

    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["scp"].update(n_intervals=N, gravity_source="exact")
    cfg["warmstart"].update(n_nodes=N, n_trials=4, n_startup_trials=2)
    shape = load_shape(STANDIN)
    a = int(np.argmax(shape.vertices[:, 2]))
    b = int(np.argmin(np.abs(np.linalg.norm(shape.vertices - shape.vertices[a], axis=1) - 8.0)))
    sites = {"A": shape.vertices[a].tolist(), "B": shape.vertices[b].tolist()}
    job = campaign.MissionJob(shape_path=STANDIN, grid_path=None,
                              mission={"id": "M01", "origin": "A", "target": "B", "sites_km": sites}, seed=0,
                              spacecraft=cfg["spacecraft"], body=cfg["body"], clearance_path=STANDIN,
                              audit_path=STANDIN)
    return cfg, job


def _files(folder) -> campaign.ChainFiles:
    return campaign.ChainFiles(folder / "warmstart.parquet",
                               [folder / f"tf{campaign.tf_tag(t)}.parquet" for t in TF_GRID],
                               folder / "front.parquet", folder / "selected.parquet")


def _all(files: campaign.ChainFiles) -> list:
    return [files.warmstart, *files.sweep, files.front, files.selected]


def _same(fa, fb) -> None:
    """Same table (timing columns aside) and the same physics metadata."""
    da, ma = read_parquet(fa)
    db, mb = read_parquet(fb)
    keep = [c for c in da.columns if c not in TIMING_COLUMNS]
    assert list(da.columns) == list(db.columns), fa
    assert da[keep].equals(db[keep]), fa
    assert {k: ma.get(k) for k in PHYSICS_META} == {k: mb.get(k) for k in PHYSICS_META}, fa


def test_run_chain_writes_what_the_three_steps_write(setup, tmp_path):
    """run_chain against run_warmstart, run_sweep and run_selection called in turn (as the three former jobs
    did): every file equal; the front's job timing holds each step, the library's parts within them."""
    cfg, job = setup
    sections = {k: cfg[k] for k in ("warmstart", "scp", "selection")}
    one, three = _files(tmp_path / "one"), _files(tmp_path / "three")
    jt = campaign.run_chain(job, one, TF_GRID, sections, {"startup_s": 1.5})

    campaign.run_warmstart(job, TF_GRID[0], cfg["warmstart"], cfg["scp"]["gravity_source"], three.warmstart)
    campaign.run_sweep(job, three.warmstart, TF_GRID, cfg["scp"], three.sweep)
    campaign.run_selection(three.sweep, cfg["spacecraft"], "utopia", three.front, three.selected)
    for fa, fb in zip(_all(one), _all(three), strict=True):
        _same(fa, fb)

    _, md = read_parquet(one.front)
    assert md["job_timing"] == pytest.approx(jt)
    assert jt["startup_s"] == 1.5 and jt["n_solves"] == len(TF_GRID)
    assert 0 < jt["bo_s"] <= jt["warmstart_s"]
    assert 0 < jt["sweep_s"] <= jt["sweep_step_s"] and jt["load_s"] < jt["sweep_step_s"]
    assert 0 <= jt["select_s"] < jt["sweep_step_s"]
    _, md3 = read_parquet(three.front)
    assert set(md3["job_timing"]) == {"select_s"}  # a selection alone records only itself


def test_run_chain_from_a_given_warm_start_reads_it(setup, tmp_path):
    """warm_start=False (rule paper_optimize): the warm start file is read, not rewritten, and the sweep
    from it equals the one of the chain that wrote it; no warm-start step in the timing."""
    cfg, job = setup
    sections = {k: cfg[k] for k in ("warmstart", "scp", "selection")}
    first = _files(tmp_path / "first")
    campaign.run_chain(job, first, TF_GRID, sections)
    before = first.warmstart.read_bytes()
    again = _files(tmp_path / "again")
    again = campaign.ChainFiles(first.warmstart, again.sweep, again.front, again.selected)
    jt = campaign.run_chain(job, again, TF_GRID, {**sections, "warmstart": None}, warm_start=False)
    assert first.warmstart.read_bytes() == before
    for fa, fb in zip(_all(first)[1:], _all(again)[1:], strict=True):
        _same(fa, fb)
    assert math.isnan(jt["warmstart_s"]) and math.isnan(jt["bo_s"]) and math.isnan(jt["startup_s"])
