"""hoplib.report.tables on a small synthetic catalog; references are hand-computed means, sample standard
deviations (ddof = 1) and the paper's bare-value rule (Table III prints the bare mean when the spread rounds
to zero at the printed precision)."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from hoplib.config import Spacecraft, schema_defaults
from hoplib.io import write_parquet
from hoplib.report.tables import (
    benchmark_table,
    format_pm,
    mean_std,
    render_latex,
    render_markdown,
    summary,
    table3,
    write_tables,
)
from hoplib.steps.catalog import CATALOG_COLUMNS

#: the spacecraft of these tables: the schema's, with a 30 kg fuel budget
_SC = Spacecraft.from_config({**schema_defaults("spacecraft"), "m_wet_kg": 250.0, "m_dry_kg": 220.0})


def _catalog() -> pd.DataFrame:
    rows = []
    # M01: t_f identical, fuel spread 2e-4 kg -> both printed bare
    for s, f in zip(range(3), [1.434, 1.4342, 1.4338], strict=True):
        rows.append(("M01", "P1->P2", s, 17.6, 4.0, f, 12.4, 21.0, -41.0, 2, True, "converged", 0.0505))
    # M02: two corridors
    for s, (tf, f) in enumerate([(1.5, 1.3), (2.0, 1.3), (2.0, 2.08)]):
        rows.append(
            ("M02", "P1->P3", s, 15.2, tf, f, 11.0 + s, 19.5, -40.0 + s, 3 + s, True, "converged", 0.2)
        )
    return pd.DataFrame(rows, columns=CATALOG_COLUMNS)


def _points() -> pd.DataFrame:
    it = [2, 2, 25, 3, 4, 25, 5, 6]
    return pd.DataFrame(
        {"mission": ["M01"] * 4 + ["M02"] * 4, "tf_h": [1.5, 2.0, 2.0, 4.0] * 2, "iterations": it}
    )


def test_mean_std_sample():
    """Sample std (ddof = 1): [1.5, 2, 2] -> 0.288675...; a single value has std 0."""
    m, s = mean_std([1.5, 2.0, 2.0])
    assert m == pytest.approx(11 / 6) and s == pytest.approx(math.sqrt(1 / 12))
    assert mean_std([3.0]) == (3.0, 0.0)


def test_bare_value_rule():
    assert format_pm(1.434, 0.0002, 3) == "1.434"
    assert format_pm(1.779, 0.0009, 3) == "1.779 ± 0.001"
    assert format_pm(1.88, 0.24, 2, latex=True) == "$1.88\\pm0.24$"


def test_table3_values_and_rendering():
    """Hand-computed: M02 t_f 1.8333 +- 0.2887, fuel 1.56 +- 0.45033 (ddof 1); M01 bare."""
    t3 = table3(_catalog())
    m1, m2 = t3.iloc[0], t3.iloc[1]
    assert list(t3["mission"]) == ["M01", "M02"]
    assert m1["fuel_mean_kg"] == pytest.approx(1.434) and m1["fuel_std_kg"] == pytest.approx(2e-4)
    assert m2["tf_mean_h"] == pytest.approx(11 / 6) and m2["tf_std_h"] == pytest.approx(0.2886751346)
    assert m2["fuel_mean_kg"] == pytest.approx(1.56) and m2["fuel_std_kg"] == pytest.approx(0.4503332099)
    assert m2["dv_scp_ms"] == pytest.approx(12.0) and m2["iterations"] == pytest.approx(4.0)
    md = render_markdown(t3)
    assert "| M01 | P1→P2 | 17.6 | 4.00 | 1.434 | 12.4 | 21.0 | -41.0 | 2.0 |" in md
    assert "| M02 | P1→P3 | 15.2 | 1.83 ± 0.29 | 1.560 ± 0.450 | 12.0 | 19.5 | -39.0 | 4.0 |" in md
    tex = render_latex(t3)
    assert (
        "M02 & P1$\\to$P3 & 15.2 & $1.83\\pm0.29$ & $1.560\\pm0.450$ & 12.0 & 19.5 & $-39.0$ & 4.0 \\\\"
        in tex
    )
    assert "Across 3 Seeds (6 Runs)" in tex


def test_summary_figures():
    """Totals per seed 2.734, 2.7342, 3.5138: mean 2.994, std 0.4509...; cap share 2/8; M01 active."""
    paper = {"catalog": {"mean_fuel_per_hop_kg": 1.50, "total_fuel_kg": 29.98, "iterations_max": 19,
                         "tour_missions": ["M01", "M05", "M08", "M10"], "missions_cheaper_than_ballistic": 3},
             "table3": {f"M{i:02d}": {} for i in range(1, 5)}}
    sm = summary(_catalog(), _points(), paper, _SC, 0.05, 25).set_index("figure")
    totals = [1.434 + 1.3, 1.4342 + 1.3, 1.4338 + 2.08]
    m, s = sum(totals) / 3, pd.Series(totals).std(ddof=1)
    assert sm.loc["total_fuel_kg", "value"] == pytest.approx(m)
    assert sm.loc["total_fuel_std_kg", "value"] == pytest.approx(s)
    assert sm.loc["total_fuel_kg", "difference"] == pytest.approx(m - 29.98)
    assert sm.loc["mean_fuel_per_hop_kg", "value"] == pytest.approx(sum(totals) / 6)
    assert sm.loc["at_cap_pct", "value"] == pytest.approx(25.0)
    assert "M01 at 2 h, M02 at 2 h" in sm.loc["at_cap_pct", "description"]
    assert sm.loc["iterations_median", "value"] == pytest.approx(4.5)
    assert sm.loc["iterations_max", "difference"] == pytest.approx(6.0)
    assert sm.loc["active_clearance_missions", "value"] == 1
    assert sm.loc["min_clearance_m", "value"] == pytest.approx(50.5)
    assert sm.loc["missions_cheaper_than_ballistic", "value"] == 2
    assert sm.loc["deterministic_missions", "value"] == 1
    assert math.isnan(sm.loc["tour_fuel_kg", "value"])  # tour missions M05, M08, M10 absent
    # the paper's share is over its own Table III (3 of its 4 missions here), ours over this catalog's 2
    assert sm.loc["share_cheaper_pct", "paper"] == pytest.approx(75.0)
    assert sm.loc["share_cheaper_pct", "value"] == pytest.approx(100.0)
    bare = summary(_catalog(), _points(), {}, _SC, 0.05, 25)
    assert "tour_fuel_kg" not in set(bare["figure"])  # no tour named by the paper: no tour figures
    assert pd.isna(bare.set_index("figure").loc["share_cheaper_pct", "paper"])


def test_write_tables_and_benchmarks(tmp_path):
    cat = _catalog()
    units = {c: "" for c in cat.columns}
    write_parquet(cat, tmp_path / "catalog.parquet", {}, units)
    write_parquet(_points(), tmp_path / "points.parquet", {}, {"mission": "", "tf_h": "h", "iterations": "1"})
    out = {
        k: str(tmp_path / "t" / n)
        for k, n in [
            ("csv", "table3.csv"),
            ("md", "table3.md"),
            ("tex", "table3.tex"),
            ("summary", "summary.csv"),
            ("summary_md", "summary.md"),
        ]
    }
    write_tables(
        tmp_path / "catalog.parquet",
        tmp_path / "points.parquet",
        {"table3": {"M01": {"fuel_kg": 1.434, "tf_h": 4.0}}},
        _SC,
        0.05,
        25,
        out,
    )
    vs = pd.read_csv(tmp_path / "t" / "table3_vs_paper.csv").set_index("mission")
    assert vs.loc["M01", "diff_fuel_mean_kg"] == pytest.approx(0.0, abs=1e-12)
    assert pd.read_csv(out["csv"]).shape[0] == 2
    bdir = tmp_path / "bench"
    (bdir / "sweep" / "M01").mkdir(parents=True)
    head = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    for i, s in enumerate([10.0, 30.0]):
        (bdir / "sweep" / "M01" / f"seed{i}.tsv").write_text(
            head + f"{s}\t0:00:10\t100\t1\t1\t1\t0\t0\t50\t{s}\n"
        )
    (bdir / "catalog.tsv").write_text(head + "2.0\t0:00:02\t50\t1\t1\t1\t0\t0\t50\t1.0\n")
    bt = benchmark_table(bdir).set_index("rule")
    assert bt.loc["sweep", "jobs"] == 2 and bt.loc["sweep", "total_s"] == pytest.approx(40.0)
    assert bt.loc["sweep", "share_pct"] == pytest.approx(40 / 42 * 100)
    assert bt.loc["catalog", "max_rss_mb"] == pytest.approx(50.0)


def test_optimize_job_steps_and_overhead(tmp_path):
    """Per optimize job (one mission, its seeds summed), from the fronts' job_timing and the benchmark file,
    by hand: bench 20 s = start-up 2 + warm starts 5 + 3 + sweeps 7 + 2 + selects 0.3 + 0.2 + other 0.5;
    library BO 4.5 + 2.5 s and sweeps 5 + 1 s -> overhead 7 s = 35 %; seed 1's sweep was shared (no
    solves).  A mission whose front lacks job_timing (an earlier run) gives nan, not an error; the md lists
    each step."""
    from hoplib.report.tables import overhead_table, step_table, write_benchmark_report

    head = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    bench = tmp_path / "bench" / "optimize"
    bench.mkdir(parents=True)
    (bench / "M01.tsv").write_text(head + "20.0\t0:00:20\t100\t1\t1\t1\t0\t0\t50\t19\n")
    jts = [{"startup_s": 2.0, "warmstart_s": 5.0, "bo_s": 4.5, "sweep_step_s": 7.0, "sweep_s": 5.0,
            "select_s": 0.3, "n_solves": 9},
           {"startup_s": 0.0, "warmstart_s": 3.0, "bo_s": 2.5, "sweep_step_s": 2.0, "sweep_s": 1.0,
            "select_s": 0.2, "n_solves": 0}]
    fronts = [tmp_path / f"f{i}.parquet" for i in range(3)]
    for i, jt in enumerate(jts):
        write_parquet(pd.DataFrame({"tf_h": [1.5]}), fronts[i],
                      {"mission": "M01", "seed": i, "job_timing": jt}, {"tf_h": "h"})
    write_parquet(pd.DataFrame({"tf_h": [1.5]}), fronts[2], {"mission": "M02", "seed": 0}, {"tf_h": "h"})
    ov = overhead_table(tmp_path / "bench", fronts).set_index("mission")
    assert ov.loc["M01", "seeds"] == 2 and ov.loc["M01", "solved"] == 1
    m1 = ov.loc["M01"]
    assert m1["warmstart_s"] == pytest.approx(8.0) and m1["other_s"] == pytest.approx(0.5)
    assert m1["overhead_s"] == pytest.approx(7.0) and m1["overhead_pct"] == pytest.approx(35.0)
    assert math.isnan(ov.loc["M02", "bench_s"]) and math.isnan(ov.loc["M02", "sweep_s"])
    st = step_table(ov.reset_index()).set_index("step")
    assert list(st.index) == ["start-up", "warm start", "sweep", "select", "other"]
    assert st.loc["warm start", "total_s"] == pytest.approx(8.0) and st.loc["warm start", "jobs"] == 1
    assert st.loc["sweep", "share_pct"] == pytest.approx(45.0)
    t = tmp_path / "t"
    write_benchmark_report(tmp_path / "bench", fronts, t / "benchmarks.csv", t / "benchmarks.md",
                           t / "overhead.csv")
    md = (t / "benchmarks.md").read_text()
    assert "Per step of the 2 optimize jobs" in md and "| warm start |" in md and "35.0%" in md
    assert "3 seeds, 1 sweeps solved" in md


def _sweep_file(path, tf_h, m_f, converged, seed=0):
    meta = {
        "mission": "M01",
        "pair": "P1->P2",
        "seed": seed,
        "tf_h": tf_h,
        "fuel_kg": 250.0 - m_f,
        "m_final_kg": m_f,
        "iterations": 3,
        "converged": converged,
        "status": "converged" if converged else "max_iterations",
        "min_clearance_km": 0.06,
        "dv_scp_ms": 12.0,
        "dv_bal_ms": 21.0,
        "delta_pct": -42.0,
        "d_km": 17.6,
        "log": [{"solve_s": 0.5}, {"solve_s": 0.25}],
        "job_timing": {"sweep_s": 9.0},
    }
    write_parquet(pd.DataFrame({"t": [0.0, tf_h * 3600]}), path, meta, {"t": "s"})


def test_selection_and_catalog(tmp_path):
    """Utopia selection over converged points only, by hand: t_f (1.5, 2, 4) h, m_f (248.2, 248.5, 248.6) kg,
    w_m = 250/30 -> d = (2.887, 0.749, 1.000): 2.0 h; the non-converged 4.5 h point (m_f 249) is ignored
    (it would change the normalization).  The catalog takes the selected row."""
    from hoplib.io import read_parquet
    from hoplib.steps.catalog import build_catalog
    from hoplib.steps.optimize import run_selection

    files = []
    for tf, m, ok in [(1.5, 248.2, True), (2.0, 248.5, True), (4.0, 248.6, True), (4.5, 249.0, False)]:
        files.append(tmp_path / f"tf{tf:.2f}.parquet")
        _sweep_file(files[-1], tf, m, ok)
    sel = run_selection(
        files,
        _SC,
        "utopia",
        tmp_path / "front.parquet",
        tmp_path / "selected.parquet",
    )
    assert sel["tf_h"] == 2.0
    front, md = read_parquet(tmp_path / "front.parquet")
    assert md["selected_tf_h"] == 2.0 and list(front["selected"]) == [False, True, False, False]
    w = 250.0 / 30.0
    assert front["utopia_d"].iloc[0] == pytest.approx(math.sqrt(w))
    assert front["utopia_d"].iloc[1] == pytest.approx(math.sqrt(0.2**2 + w * 0.25**2))
    assert math.isnan(front["utopia_d"].iloc[3]) and front["solver_s"].iloc[0] == pytest.approx(0.75)
    assert (tmp_path / "selected.parquet").read_bytes() == files[1].read_bytes()
    with pytest.raises(ValueError, match="not supported"):
        run_selection(
            files,
            _SC,
            "knee",
            tmp_path / "f.parquet",
            tmp_path / "s.parquet",
        )
    cat = build_catalog(
        [tmp_path / "front.parquet"], tmp_path / "catalog.parquet", tmp_path / "points.parquet"
    )
    assert len(cat) == 1 and cat["tf_h"].iloc[0] == 2.0 and cat["fuel_kg"].iloc[0] == pytest.approx(1.5)
    with pytest.raises(ValueError, match="duplicate"):
        build_catalog([tmp_path / "front.parquet"] * 2, tmp_path / "c2.parquet", tmp_path / "p2.parquet")
