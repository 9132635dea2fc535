"""One (mission, seed) chain in one process (hoplib.run_chain, workflow rule optimize): the same
files as the three steps run one after the other, and the job timing per step in the front's metadata."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from conftest import STANDIN

from hoplib.config import (
    BodyParams,
    SCPSettings,
    SelectionSettings,
    Spacecraft,
    WarmStartSettings,
    validate_config,
)
from hoplib.io import copy_file, read_parquet
from hoplib.mission.solve import WarmStartInputs, compute_warmstart, solve_single
from hoplib.mission.timegrid import tf_tag
from hoplib.multistart.settings import PortfolioSettings
from hoplib.steps.optimize import (
    WARMSTART_UNITS,
    ChainFiles,
    ChainSettings,
    MissionJob,
    SolveShare,
    run_chain,
    run_mission,
    run_selection,
    run_sweep,
    run_warmstart,
)

N = 30
TF_GRID = [1.5, 2.0]
TIMING_COLUMNS = ["sweep_s", "solver_s"]  # front columns holding wall-clock timings
PHYSICS_META = ("mission", "seed", "tf_h", "fuel_kg", "m_final_kg", "iterations", "converged", "status",
                "min_clearance_km", "init", "p1_km", "j_bo", "clears", "selected_tf_h", "selected_index")


@pytest.fixture(scope="module")
def setup():
    """The stand-in body (every plate model), exact gravity, N = 30, a 4-trial BO, a 2-point sweep."""
    from hoplib.config import DEFAULT_CONFIG
    from hoplib.models.body import load_shape

    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["scp"].update(n_intervals=N, gravity_source="exact")
    cfg["warmstart"].update(n_nodes=N, n_trials=4, n_startup_trials=2)
    cfg = validate_config(cfg)
    shape = load_shape(STANDIN)
    a = int(np.argmax(shape.vertices[:, 2]))
    b = int(np.argmin(np.abs(np.linalg.norm(shape.vertices - shape.vertices[a], axis=1) - 8.0)))
    sites = {"A": shape.vertices[a].tolist(), "B": shape.vertices[b].tolist()}
    job = MissionJob(shape_path=STANDIN, grid_path=None,
                              mission={"id": "M01", "origin": "A", "target": "B", "sites_km": sites}, seed=0,
                              spacecraft=Spacecraft.from_config(cfg["spacecraft"]),
                              body=BodyParams.from_config(cfg["body"]), clearance_path=STANDIN,
                              audit_path=STANDIN)
    return cfg, job


def _files(folder) -> ChainFiles:
    return ChainFiles(folder / "warmstart.parquet",
                               [folder / f"tf{tf_tag(t)}.parquet" for t in TF_GRID],
                               folder / "front.parquet", folder / "selected.parquet")


def _all(files: ChainFiles) -> list:
    return [files.warmstart, *files.sweep, files.front, files.selected]


def _same(fa, fb) -> None:
    """Same table (timing columns aside) and the same physics metadata."""
    da, ma = read_parquet(fa)
    db, mb = read_parquet(fb)
    keep = [c for c in da.columns if c not in TIMING_COLUMNS]
    assert list(da.columns) == list(db.columns), fa
    assert da[keep].equals(db[keep]), fa
    assert {k: ma.get(k) for k in PHYSICS_META} == {k: mb.get(k) for k in PHYSICS_META}, fa



def _scp(cfg) -> SCPSettings:
    return SCPSettings.from_config(cfg["scp"])


def _ws(cfg) -> WarmStartSettings:
    return WarmStartSettings.from_config(cfg["warmstart"])


def _chain(cfg) -> ChainSettings:
    """The chain's settings (warm start, SCP, selection) of the config."""
    return ChainSettings(_ws(cfg), _scp(cfg), SelectionSettings.from_config(cfg["selection"]))


def _ws_inputs(cfg, job) -> WarmStartInputs:
    return WarmStartInputs(_ws(cfg), job.spacecraft, job.body)


def _study_job(cfg, job):
    """The StudyJob of the chain job ``job`` (its files, settings and mission)."""
    from hoplib.studies.job import StudyJob

    return StudyJob(shape_path=job.shape_path, grid_path=None, spacecraft=job.spacecraft, body=job.body,
                    scp=_scp(cfg), mission=job.mission, clearance_path=job.clearance_path,
                    audit_path=job.audit_path)


def _settings(cfg, portfolio) -> tuple:
    """(warm-start settings, portfolio settings) of the config and a portfolio section."""
    return WarmStartSettings.from_config(cfg["warmstart"]), PortfolioSettings.from_config(portfolio)


def test_run_chain_writes_what_the_three_steps_write(setup, tmp_path):
    """run_chain against run_warmstart, run_sweep and run_selection called in turn (as the three former jobs
    did): every file equal; the front's job timing holds each step, the library's parts within them."""
    cfg, job = setup
    sections = _chain(cfg)
    one, three = _files(tmp_path / "one"), _files(tmp_path / "three")
    jt = run_chain(job, one, TF_GRID, sections, {"startup_s": 1.5})

    run_warmstart(job, TF_GRID[0], _ws(cfg), cfg["scp"]["gravity_source"], three.warmstart)
    run_sweep(job, three.warmstart, TF_GRID, _scp(cfg), three.sweep)
    run_selection(three.sweep, job.spacecraft, "utopia", three.front, three.selected)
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
    sections = _chain(cfg)
    first = _files(tmp_path / "first")
    run_chain(job, first, TF_GRID, sections)
    before = first.warmstart.read_bytes()
    again = _files(tmp_path / "again")
    again = ChainFiles(first.warmstart, again.sweep, again.front, again.selected)
    jt = run_chain(job, again, TF_GRID, dataclasses.replace(sections, warmstart=None), warm_start=False)
    assert first.warmstart.read_bytes() == before
    for fa, fb in zip(_all(first)[1:], _all(again)[1:], strict=True):
        _same(fa, fb)
    assert math.isnan(jt["warmstart_s"]) and math.isnan(jt["bo_s"]) and math.isnan(jt["startup_s"])


def _nudged_warmstart(src, dst, seed: int, dp1_km: float) -> None:
    """A copy of the warm start file ``src`` as seed ``seed``'s, its control point moved by dp1_km in x."""
    from hoplib.io import write_parquet

    df, md = read_parquet(src)
    md = {**md, "seed": seed, "p1_km": (np.asarray(md["p1_km"], float) + [dp1_km, 0.0, 0.0]).tolist()}
    dst.parent.mkdir(parents=True, exist_ok=True)
    write_parquet(df, dst, md, WARMSTART_UNITS)


def test_run_mission_shares_the_sweep_of_seeds_with_the_same_warm_start(setup, tmp_path):
    """Rule optimize runs every seed of a mission in one process.  A seed whose BO found seed 0's control
    point reuses seed 0's sweep: no solves, its files name seed 0 as the solver and carry their own seed,
    and they equal the sweep that seed gets alone (its own chain, as a seeds_only rerun would run it).  A
    control point 1 m away is solved anew."""
    cfg, job = setup
    sections = _chain(cfg)
    s0 = _files(tmp_path / "s0")
    run_chain(job, s0, TF_GRID, sections)
    files = {0: s0}
    for seed, dp in ((5, 0.0), (7, 1e-3)):
        f = _files(tmp_path / f"s{seed}")
        _nudged_warmstart(s0.warmstart, f.warmstart, seed, dp)
        files[seed] = f
    jts = run_mission(job, {s: files[s] for s in (5, 7)}, TF_GRID, sections, warm_start=False)
    # seed 5 alone in a fresh process state: the reference it would have without sharing
    a = _files(tmp_path / "alone")
    alone = ChainFiles(files[5].warmstart, a.sweep, a.front, a.selected)
    run_chain(dataclasses.replace(job, seed=5), alone, TF_GRID, sections, warm_start=False)

    assert jts[5]["n_solves"] == len(TF_GRID) and jts[7]["n_solves"] == len(TF_GRID)  # 5 first: solved
    jts2 = run_mission(job, files, TF_GRID, sections, warm_start=False)
    assert jts2[0]["n_solves"] == len(TF_GRID) and jts2[5]["n_solves"] == 0
    assert jts2[7]["n_solves"] == len(TF_GRID)
    for f5, fa in zip(files[5].sweep, alone.sweep, strict=True):
        d5, m5 = read_parquet(f5)
        da, ma = read_parquet(fa)
        assert m5["sweep_shared_from_seed"] == 0 and ma["sweep_shared_from_seed"] is None
        assert m5["seed"] == 5 and d5.equals(da)
        assert m5["fuel_kg"] == ma["fuel_kg"] and m5["iterations"] == ma["iterations"]
    _, m7 = read_parquet(files[7].sweep[0])
    assert m7["sweep_shared_from_seed"] is None
    _, m0 = read_parquet(files[0].sweep[0])
    d7 = read_parquet(files[7].sweep[0])[0]
    assert not d7[["x", "y", "z"]].equals(read_parquet(files[0].sweep[0])[0][["x", "y", "z"]])
    assert m0["seed"] == 0


def test_portfolio_over_a_missions_seeds_solves_a_shared_start_once(setup, tmp_path):
    """Rule portfolio_run runs the candidates of every seed of a mission in one process.  Two seeds whose
    selected t_f agree share the straight-line candidate (it does not depend on the seed): seed 1's line
    row is seed 0's solve (shared_from_seed 0, the same fuel, clearance and mid-arc point), and only
    distinct starts are solved."""
    import pandas as pd

    from hoplib.steps.multistart import run_files, seed_files

    cfg, job = setup
    sections = _chain(cfg)
    files = {s: _files(tmp_path / f"s{s}") for s in (0, 1)}
    run_chain(job, files[0], TF_GRID, sections)
    _nudged_warmstart(files[0].warmstart, files[1].warmstart, 1, 0.0)  # seed 1's BO found seed 0's point
    run_mission(job, {1: files[1]}, TF_GRID, sections, warm_start=False)
    sjob = _study_job(cfg, job)
    pcfg = {**cfg["portfolio"], "candidates": ["line"], "seeds": None}
    out = tmp_path / "portfolio.parquet"
    run_files(sjob, seed_files([files[s].selected for s in (0, 1)], [files[s].warmstart for s in (0, 1)]),
              *_settings(cfg, pcfg), out)
    df, md = read_parquet(out)
    assert list(df["seed"]) == [0, 1] and list(df["candidate"]) == ["line", "line"]
    assert list(df["shared_from_seed"]) == [-1, 0] and md["solves"] == 1
    cols = ["tf_h", "fuel_kg", "audit_cruise_km", "mid_x", "mid_y", "mid_z", "iterations"]
    pd.testing.assert_series_equal(df.loc[0, cols], df.loc[1, cols], check_names=False)
    # seed 1 at another t_f (its own selection moved): nothing to share, two solves
    _, fm = read_parquet(files[1].front)
    other = [f for f in files[1].sweep if read_parquet(f)[1]["tf_h"] != fm["selected_tf_h"]][0]
    copy_file(other, files[1].selected)
    run_files(sjob, seed_files([files[s].selected for s in (0, 1)], [files[s].warmstart for s in (0, 1)]),
              *_settings(cfg, pcfg), out)
    df, md = read_parquet(out)
    assert list(df["shared_from_seed"]) == [-1, -1] and md["solves"] == 2 and df["tf_h"].nunique() == 2


def test_warm_starts_of_a_mission_load_shape_and_gravity_once(setup, tmp_path):
    """Seeds of one mission in one process reuse the shape, gravity and mission of the first seed's warm
    start; the warm start written equals the one computed from freshly loaded inputs."""
    cfg, job = setup
    share = SolveShare()
    src = cfg["scp"]["gravity_source"]
    for seed in (0, 1):
        run_warmstart(dataclasses.replace(job, seed=seed), TF_GRID[0], _ws(cfg), src,
                               tmp_path / f"shared{seed}.parquet", share=share)
    assert len(share.warm_inputs) == 1
    run_warmstart(dataclasses.replace(job, seed=1), TF_GRID[0], _ws(cfg), src,
                           tmp_path / "fresh1.parquet")
    d_shared, m_shared = read_parquet(tmp_path / "shared1.parquet")
    d_fresh, m_fresh = read_parquet(tmp_path / "fresh1.parquet")
    assert d_shared.equals(d_fresh)
    assert m_shared["p1_km"] == m_fresh["p1_km"] and m_shared["j_bo"] == m_fresh["j_bo"]


def test_portfolio_reverse_candidate_flies_the_reverse_missions_hop_backwards(setup, tmp_path):
    """Candidate reverse: the reverse mission's selected hop (B -> A), flown backwards, is the reference of
    one solve of A -> B at the forward seed's selected t_f; the row equals that solve done by hand, and a
    hop that is not the reverse mission's (the forward hop itself) is refused by name."""
    from hoplib.io import read_trajectory
    from hoplib.mission.solve import solve_single
    from hoplib.multistart.starts import reverse_start
    from hoplib.steps.multistart import run_files, seed_files

    cfg, job = setup
    sections = _chain(cfg)
    fwd, back = _files(tmp_path / "fwd"), _files(tmp_path / "back")
    run_chain(job, fwd, TF_GRID, sections)
    m = job.mission
    rjob = dataclasses.replace(job, mission={**m, "id": "M02", "origin": m["target"], "target": m["origin"]})
    run_chain(rjob, back, TF_GRID, sections)
    sjob = _study_job(cfg, job)
    pcfg = {**cfg["portfolio"], "candidates": ["reverse"], "seeds": None}
    out = tmp_path / "portfolio.parquet"
    run_files(sjob, seed_files([fwd.selected], [fwd.warmstart], [back.selected]), *_settings(cfg, pcfg), out)
    df, md = read_parquet(out)
    assert list(df["candidate"]) == ["reverse"] and md["solves"] == 1
    setup_ = sjob.setup()
    tf_h = read_trajectory(fwd.selected).meta["tf_h"]
    st = reverse_start(read_trajectory(back.selected), setup_.mission.origin.position,
                       setup_.mission.target.position, tf_h)
    sol = solve_single(setup_, st, tf_h, _scp(cfg), job.spacecraft, job.body, 0)
    assert df.loc[0, "tf_h"] == pytest.approx(tf_h, abs=1e-12)
    assert df.loc[0, "fuel_kg"] == sol.fuel_kg and df.loc[0, "converged"] == sol.converged
    assert df.loc[0, "iterations"] == sol.iterations
    # with sobol on too: the design's best point at the seed's t_f is one more solve, a Bezier in the box
    pcfg2 = {**pcfg, "candidates": ["reverse", "sobol"], "sobol_points": 8, "sobol_minima": 1}
    run_files(sjob, seed_files([fwd.selected], [fwd.warmstart], [back.selected]), *_settings(cfg, pcfg2),
              out)
    df2, md2 = read_parquet(out)
    assert list(df2["candidate"]) == ["reverse", "sobol_1"] and md2["solves"] == 2
    assert df2.loc[0, "fuel_kg"] == sol.fuel_kg
    p1 = df2.loc[1, ["p1_x", "p1_y", "p1_z"]].to_numpy(float)
    assert np.all(np.abs(p1) <= cfg["warmstart"]["control_box_km"])
    assert df2.loc[1, "tf_h"] == df.loc[0, "tf_h"]
    with pytest.raises(ValueError, match="does not end at this mission's origin"):
        run_files(sjob, seed_files([fwd.selected], [fwd.warmstart], [fwd.selected]), *_settings(cfg, pcfg),
                  out)


def _seeds(files):
    """One seed's files, with its catalog sweep."""
    from hoplib.steps.multistart import seed_files

    return seed_files([files.selected], [files.warmstart], sweeps=[files.sweep])


def _no_extra():
    from hoplib.steps.multistart import SweepSolves

    return SweepSolves((), 0)


def _line_portfolio(cfg, job, tmp_path):
    """One seed's chain, then its portfolio with the straight line alone (corridors split at 1e-6 km):
    (chain files, StudyJob, portfolio settings, run file)."""
    from hoplib.steps.multistart import run_files, seed_files

    files = _files(tmp_path / "s0")
    run_chain(job, files, TF_GRID, _chain(cfg))
    sjob = _study_job(cfg, job)
    pcfg = {**cfg["portfolio"], "candidates": ["line"], "seeds": None, "corridor_km": 1e-6}
    run = tmp_path / "portfolio.parquet"
    run_files(sjob, seed_files([files.selected], [files.warmstart]), *_settings(cfg, pcfg), run)
    return files, sjob, pcfg, run


def test_corridor_sweep_flies_each_corridor_over_the_grid(setup, tmp_path):
    """Rule corridor_sweep: a corridor whose cheapest found hop is a candidate (here the straight line) is
    solved again from the same start (the run file's fuel, to 1e-9 kg) and swept over the other grid
    times, each row equal to a solve chained by hand (rescaled reference, same audit); a corridor whose
    cheapest hop is the seed's selected one takes that seed's own sweep.  A run file that the config does
    not reproduce is refused by name."""
    from hoplib.io import read_trajectory, write_parquet
    from hoplib.mission.sweep import rescale_reference
    from hoplib.multistart.rows import RUN_UNITS, SWEEP_UNITS
    from hoplib.scp import Reference, solve_hop
    from hoplib.steps.multistart import sweep_files

    cfg, job = setup
    files, sjob, pcfg, run = _line_portfolio(cfg, job, tmp_path)
    cand, _ = read_parquet(run)
    assert bool(cand.loc[0, "found"]), "the stand-in line hop must be found for this test to mean anything"
    out = tmp_path / "sweep.parquet"
    df = sweep_files(sjob, run, _seeds(files), *_settings(cfg, pcfg), TF_GRID, out, _no_extra())
    assert list(df.columns) == list(SWEEP_UNITS) and read_parquet(out)[0].equals(df)
    sel = read_trajectory(files.selected)
    t_star = float(sel.meta["tf_h"])
    other = [t for t in TF_GRID if t != t_star]
    line = df[df["start_candidate"] == "line"]
    assert list(line["candidate"]) == ["corridor_sweep"] * len(other)
    assert list(line["tf_h"]) == pytest.approx(other)
    # by hand: the line start at t*, then one chained solve to the other time
    setup_ = sjob.setup()
    ws = compute_warmstart(setup_.shape, setup_.models.gravity, setup_.coarse_mission, 0, "line",
                                    t_star, _ws_inputs(cfg, job))
    sol = solve_single(setup_, ws, t_star, _scp(cfg), job.spacecraft, job.body, 0)
    assert sol.fuel_kg == cand.loc[0, "fuel_kg"]
    r, v, z = rescale_reference(sol, other[0] * 3600.0)
    prob = setup_.problem(other[0], N, job.spacecraft, job.body.omega_rad_s, 0)
    hand = solve_hop(prob, Reference(r, v, z, "corridor+sweep"), setup_.models, _scp(cfg))
    assert line["fuel_kg"].iloc[0] == hand.fuel_kg and line["iterations"].iloc[0] == hand.iterations
    # the selected hop's corridor: the seed's own sweep at the other times, as written by the chain
    prim = df[df["start_candidate"] == "primary"]
    assert list(prim["candidate"]) == ["catalog_sweep"] * len(other)
    sweep_fuel = {m["tf_h"]: m["fuel_kg"] for m in (read_trajectory(f).meta for f in files.sweep)}
    assert [sweep_fuel[t] for t in prim["tf_h"]] == list(prim["fuel_kg"])
    # a run file the config does not reproduce
    bad = cand.copy()
    bad.loc[0, "fuel_kg"] -= 0.01
    write_parquet(bad, tmp_path / "bad.parquet", {}, RUN_UNITS)
    with pytest.raises(ValueError, match="solved again it takes"):
        sweep_files(sjob, tmp_path / "bad.parquet", _seeds(files), *_settings(cfg, pcfg), TF_GRID,
                    tmp_path / "bad_sweep.parquet", _no_extra())


def test_paper_starts_solve_from_the_paper_formulations_sweep(setup, tmp_path):
    """corridor_sweep.paper_starts: at every grid t_f, one solve in the job's formulation from the paper
    formulation's hop at that t_f (its flown path as the reference), equal to that solve done by hand, with
    the same audit as every row; a sweep of another formulation or a time off the grid is refused by name."""
    from hoplib.io import read_trajectory
    from hoplib.multistart.rows import PAPER_START_CORRIDOR, SWEEP_UNITS, candidate_row
    from hoplib.multistart.starts import PathStart
    from hoplib.steps.multistart import SweepSolves, sweep_files

    cfg, job = setup
    files, sjob, pcfg, run = _line_portfolio(cfg, job, tmp_path)
    paper = _files(tmp_path / "paper")
    run_chain(job, paper, TF_GRID,
              dataclasses.replace(_chain(cfg), scp=dataclasses.replace(_scp(cfg), formulation="paper")))
    df = sweep_files(sjob, run, _seeds(files), *_settings(cfg, pcfg), TF_GRID, tmp_path / "sweep.parquet",
                     SweepSolves(tuple(paper.sweep), 3))
    assert list(df.columns) == list(SWEEP_UNITS)
    ps = df[df["candidate"] == "paper_start"]
    assert list(ps["tf_h"]) == pytest.approx(TF_GRID)
    assert set(ps["corridor"]) == {PAPER_START_CORRIDOR}
    assert set(ps["start_candidate"]) == {"paper_formulation"}
    # the repair never redoes a chain's solve: the catalog's (t_f ascending from the first grid time, the
    # selected hop among them) nor the line corridor's (from its hop at t*)
    rep = df[df["candidate"] == "front_repair"]
    t_star = float(read_trajectory(files.selected).meta["tf_h"])
    lo, hi = TF_GRID
    chained = {("line", t_star), ("primary" if t_star == lo else "catalog_sweep", lo)}
    assert not {(c, t) for c, t in zip(rep["start_candidate"], rep["start_tf_h"], strict=True)} & chained
    assert len(rep) >= 1  # the front's long hop at the short time: no chain went downward
    assert not rep.duplicated(["start_candidate", "start_tf_h", "tf_h", "seed"]).any()
    setup_ = sjob.setup()
    for f, (_, row) in zip(paper.sweep, ps.iterrows(), strict=True):
        tr = read_trajectory(f)
        assert tr.meta["formulation"] == "paper"
        t = float(tr.meta["tf_h"])
        hand = solve_single(setup_, PathStart(np.asarray(tr.r), t * 3600.0, "paper_start"), t,
                                     _scp(cfg), job.spacecraft, job.body, 0)
        want = candidate_row(hand, "M01", 0, "paper_start", None, 0.0)
        assert row["fuel_kg"] == hand.fuel_kg and row["iterations"] == hand.iterations
        for k in ("found", "status", "audit_cruise_km", "replay_miss_km"):
            assert row[k] == want[k], k
    # the safe formulation's own sweep is not a paper sweep; one paper hop per grid time
    with pytest.raises(ValueError, match="formulation 'safe'"):
        sweep_files(sjob, run, _seeds(files), *_settings(cfg, pcfg), TF_GRID, tmp_path / "bad.parquet",
                    SweepSolves(tuple(files.sweep), 0))
    with pytest.raises(ValueError, match="a second hop at that time"):
        sweep_files(sjob, run, _seeds(files), *_settings(cfg, pcfg), TF_GRID, tmp_path / "bad.parquet",
                    SweepSolves((paper.sweep[0], paper.sweep[0]), 0))


def test_repair_front_carries_each_front_hop_to_its_neighbouring_times(setup, tmp_path):
    """corridor_sweep.repair_rounds (hoplib.studies.corridor_sweep.repair_front): every hop of the front is
    solved at the neighbouring grid times from its own solution, time-rescaled (a row equal to that chained
    solve done by hand), except where a chain already made that solve; no (hop, t_f) pair is solved twice,
    and a round with nothing new to solve ends the repair."""
    from hoplib.mission.sweep import rescale_reference
    from hoplib.multistart.front import repair_front
    from hoplib.multistart.rows import TIE_KG, candidate_row
    from hoplib.scp import Reference, solve_hop

    cfg, job = setup
    sjob = _study_job(cfg, job)
    setup_ = sjob.setup()
    sections = _ws_inputs(cfg, job)
    sols = {}
    for t in TF_GRID:
        ws = compute_warmstart(setup_.shape, setup_.models.gravity, setup_.coarse_mission, 0, "line",
                                        t, sections)
        sols[t] = solve_single(setup_, ws, t, _scp(cfg), job.spacecraft, job.body, 0)
    rows = {t: {**candidate_row(s, "M01", 0, "line", None, 0.0), "corridor": 0,
                "start_candidate": "line", "start_tf_h": t} for t, s in sols.items()}
    assert all(r["found"] for r in rows.values()), "both stand-in line hops must be found for this test"
    lo, hi = TF_GRID
    pool = [(rows[t], sols[t]) for t in TF_GRID]
    done = {(id(sols[lo]), hi)}  # as if a chain had carried the short hop to the long time
    assert repair_front(setup_, sjob, list(pool), set(done), TF_GRID, 0) == ([], 0)
    mended, ran = repair_front(setup_, sjob, pool, done, TF_GRID, 3)
    first = mended[0]
    assert (first["tf_h"], first["start_tf_h"], first["candidate"]) == (lo, hi, "front_repair")
    r, v, z = rescale_reference(sols[hi], lo * 3600.0)
    prob = setup_.problem(lo, N, job.spacecraft, job.body.omega_rad_s, 0)
    hand = solve_hop(prob, Reference(r, v, z, "repair+sweep"), setup_.models, _scp(cfg))
    assert first["fuel_kg"] == hand.fuel_kg and first["iterations"] == hand.iterations
    assert first["found"] == candidate_row(hand, "M01", 0, "x", None, 0.0)["found"]
    # on two grid times each round has one new pair: the hop that just improved the front at its time (by
    # more than TIE_KG: solver noise does not count), carried to the other time; a solve that does not
    # improve the front ends the repair
    best = {t: rows[t]["fuel_kg"] for t in TF_GRID}
    for k, row in enumerate(mended):
        if k:
            prev = mended[k - 1]
            assert row["start_tf_h"] == prev["tf_h"] and row["tf_h"] != prev["tf_h"]
        improved = row["found"] and row["fuel_kg"] < best[row["tf_h"]] - TIE_KG
        if improved:
            best[row["tf_h"]] = row["fuel_kg"]
        assert improved or k == len(mended) - 1, "a solve that did not improve the front was carried on"
    assert ran == len(mended) <= 3
    assert len(done) == 1 + len(mended) and len(pool) == 2 + len(mended)
    if ran < 3:  # it stopped with nothing left to solve
        assert repair_front(setup_, sjob, pool, done, TF_GRID, 3) == ([], 0)


def test_portfolio_screen_finishes_a_new_corridor_and_not_the_primarys(setup, tmp_path):
    """portfolio.screen_intervals: the candidate is solved at the coarse N first.  In a corridor of its own
    (corridor_km 1e-6) its coarse solution is finished at N, interpolated onto the N grid, and rebuilt
    from the same start to the same fuel; in the primary's corridor (corridor_km 1e3) it is not solved at N
    again: a row of status screened with its coarse fuel, not found, no fuel."""
    from hoplib.multistart.screen import SCREEN_UNITS, SCREENED
    from hoplib.multistart.starts import rebuild_solution
    from hoplib.steps.multistart import read_seed, run_files, seed_files

    cfg, job = setup
    files = _files(tmp_path / "s0")
    run_chain(job, files, TF_GRID, _chain(cfg))
    sjob = _study_job(cfg, job)
    seeds = seed_files([files.selected], [files.warmstart])
    out = tmp_path / "portfolio.parquet"
    own = {**cfg["portfolio"], "candidates": ["line"], "seeds": None, "corridor_km": 1e-6,
           "screen_intervals": N // 2, "screen_finish": "coarse"}
    run_files(sjob, seeds, *_settings(cfg, own), out)
    df, md = read_parquet(out)
    assert set(SCREEN_UNITS) <= set(df.columns) and len(df) == 1
    row = df.iloc[0]
    assert row["screen_status"] == "converged" and row["status"] != SCREENED and row["screen_by"] == "line"
    assert row["screen_iterations"] > 0 and row["iterations"] > 0 and row["finish_s"] > 0
    assert md["screen"]["fine_solves"] == 1 and md["screen"]["coarse_solves"] == 1
    assert md["screen"]["screen_intervals"] == N // 2 and md["screen"]["n_intervals"] == N
    sol = rebuild_solution(sjob.setup(), sjob, row, read_seed(seeds[0]), _settings(cfg, own)[1],
                           _ws(cfg))
    assert len(sol.r) == N + 1 and sol.fuel_kg == pytest.approx(float(row["fuel_kg"]), abs=1e-9)
    # finished from its own warm start: the very row of the protocol without a screen
    run_files(sjob, seeds, *_settings(cfg, {**own, "screen_finish": "start"}), out)
    started, _ = read_parquet(out)
    run_files(sjob, seeds, *_settings(cfg, {**own, "screen_intervals": None}), out)
    plain, _ = read_parquet(out)
    cols = ["status", "fuel_kg", "iterations", "found", "mid_x", "mid_y", "mid_z", "audit_cruise_km"]
    assert started[cols].equals(plain[cols])
    near = {**own, "corridor_km": 1e3}
    run_files(sjob, seeds, *_settings(cfg, near), out)
    df, md = read_parquet(out)
    row = df.iloc[0]
    assert row["status"] == SCREENED and not row["found"] and np.isnan(row["fuel_kg"])
    assert row["screen_by"] == "primary" and row["iterations"] == 0 and row["finish_s"] == 0.0
    assert md["screen"]["fine_solves"] == 0 and md["screen"]["screened"] == 1
    # the iteration table counts no screened row as a solve
    from hoplib.report.iterations import write_iteration_table

    paper = {"iterations_median": 4.0, "iterations_mean": 5.2, "iterations_max": 19, "at_cap_pct": 1.8,
             "sweep_solves": 1800}
    it = write_iteration_table({"sweeps": files.sweep, "portfolio": out}, paper, 25, tmp_path / "it.md")
    assert "portfolio candidates" not in set(it["study"]) and len(it) == len(files.sweep)
    # the default: no screen columns, no screen metadata (the rows of the protocol without a screen)
    run_files(sjob, seeds, *_settings(cfg, {**own, "screen_intervals": None}), out)
    df, md = read_parquet(out)
    assert not set(SCREEN_UNITS) & set(df.columns) and "screen" not in md


def test_portfolio_screen_does_not_solve_again_a_corridor_another_seed_finished(setup, tmp_path):
    """Two seeds of one mission at the same selected t_f: seed 0 finishes the straight line's corridor at N
    (corridor_km 1e-6: a corridor of its own); seed 1's line, the same start, reuses seed 0's coarse solve and
    lands in that corridor, already finished at this t_f: it is not solved at N again (screened, by seed 0's
    line), and the job solved one coarse and one fine hop in all."""
    from hoplib.multistart.screen import SCREENED
    from hoplib.steps.multistart import run_files, seed_files

    cfg, job = setup
    sections = _chain(cfg)
    files = {s: _files(tmp_path / f"s{s}") for s in (0, 1)}
    run_chain(job, files[0], TF_GRID, sections)
    _nudged_warmstart(files[0].warmstart, files[1].warmstart, 1, 0.0)
    run_mission(job, {1: files[1]}, TF_GRID, sections, warm_start=False)
    pcfg = {**cfg["portfolio"], "candidates": ["line"], "seeds": None, "corridor_km": 1e-6,
            "screen_intervals": N // 2}
    out = tmp_path / "portfolio.parquet"
    seeds = seed_files([files[s].selected for s in (0, 1)], [files[s].warmstart for s in (0, 1)])
    run_files(_study_job(cfg, job), seeds, *_settings(cfg, pcfg), out)
    df, md = read_parquet(out)
    assert list(df["seed"]) == [0, 1] and df.loc[0, "found"] and df.loc[0, "screen_by"] == "line"
    assert df.loc[1, "status"] == SCREENED and df.loc[1, "screen_by"] == "seed 0 line"
    assert list(df["shared_from_seed"]) == [-1, 0]
    assert df.loc[1, "screen_fuel_kg"] == df.loc[0, "screen_fuel_kg"]
    assert md["screen"]["coarse_solves"] == 1 and md["screen"]["fine_solves"] == 1 and md["solves"] == 2


def test_screened_portfolio_feeds_the_same_sweeps_and_catalog(setup, tmp_path):
    """With the screen on (finish from the warm start), a candidate that opens a corridor of its own is the
    protocol's own solve: the corridor sweep flies it to the same rows and the aggregate gives the same
    best-of-portfolio catalog and corridors as without the screen; the aggregate's run table keeps the
    screen's columns."""
    from hoplib.multistart.screen import SCREEN_UNITS
    from hoplib.multistart.settings import CorridorSweepSettings
    from hoplib.steps.multistart import aggregate_files, run_files, seed_files, sweep_files

    cfg, job = setup
    files, sjob, pcfg, run = _line_portfolio(cfg, job, tmp_path)
    screened = tmp_path / "screened.parquet"
    spcfg = {**pcfg, "screen_intervals": N // 2}
    run_files(sjob, seed_files([files.selected], [files.warmstart]), *_settings(cfg, spcfg), screened)
    cs = CorridorSweepSettings.from_config({**cfg["corridor_sweep"], "paper_starts": False,
                                            "repair_rounds": 0, "selection": "selected_tf"})
    out = {}
    for name, rf, p in (("plain", run, pcfg), ("screened", screened, spcfg)):
        sw = tmp_path / f"sweep_{name}.parquet"
        sweep_files(sjob, rf, _seeds(files), *_settings(cfg, p), TF_GRID, sw, _no_extra())
        d = tmp_path / name
        outputs = {"best": d / "best.parquet", "corridors": d / "corr.parquet", "runs": d / "runs.parquet",
                   "envelope": d / "env.parquet", "tables_dir": d / "tables"}
        aggregate_files([rf], [files.selected], _settings(cfg, p)[1], outputs, [sw], cs,
                        (job.spacecraft.m_wet_kg, job.spacecraft.m_dry_kg))
        out[name] = {k: read_parquet(outputs[k])[0] for k in ("best", "corridors", "envelope", "runs")}
        out[name]["sweep"] = read_parquet(sw)[0].drop(columns="wall_s")
    for k in ("best", "corridors", "envelope", "sweep"):
        assert out["plain"][k].equals(out["screened"][k]), k
    assert set(SCREEN_UNITS) <= set(out["screened"]["runs"].columns)
