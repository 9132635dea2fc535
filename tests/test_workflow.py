"""The Snakemake DAG: dry runs (-n, forced so the state of results/ does not matter) of the full and the
smoke config list the job counts implied by the configs (missions x seeds per rule), partial-rerun
overrides restrict the DAG to their missions/seeds, and ``snakemake --lint`` is clean."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = shutil.which("snakemake") or str(Path(sys.executable).with_name("snakemake"))
pytestmark = pytest.mark.skipif(not Path(SNAKEMAKE).exists(), reason="snakemake is not installed")


def _snakemake(*args: str) -> str:
    res = subprocess.run([SNAKEMAKE, *args], cwd=REPO, capture_output=True, text=True, timeout=300)
    out = res.stdout + res.stderr
    assert res.returncode == 0, out[-3000:]
    return out


def _job_counts(*args: str) -> dict[str, int]:
    out = _snakemake("-n", "-F", "--cores", "1", *args)
    block = out[out.index("Job stats:") :]
    counts = {}
    for line in block.splitlines()[3:]:
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not m:
            break
        counts[m.group(1)] = int(m.group(2))
    return counts


def _expected(cfg_path: Path) -> tuple[int, int, int]:
    cfg = yaml.safe_load(cfg_path.read_text())
    return len(cfg["missions"]), len(cfg["seeds"]), len(cfg["tf_grid_h"])


@pytest.mark.parametrize("configfile", [None, "config/smoke.yaml"])
def test_dry_run_job_counts(configfile):
    """Full: 20 missions x 10 seeds (warm start, sweep of 9 files, selection per seed: one optimize job per
    mission); smoke: 2 x 2."""
    args = ["--configfile", configfile] if configfile else []
    n_m, n_s, _ = _expected(REPO / (configfile or "config/config.yaml"))
    c = _job_counts(*args)
    assert c["optimize"] == n_m, c
    assert not {"warmstart", "sweep", "select"} & set(c), c  # no separate step jobs
    for rule in ("gravity_grid", "catalog", "tables", "benchmark_report", "all"):
        assert c[rule] == 1, (rule, c)
    assert c["provision_data"] >= 1
    if configfile is None:
        assert c["optimize"] == 20


def test_smoke_is_small_and_complete():
    """The smoke config is a complete config of the same schema, N kept at 300."""
    from hoplib.config import load_config

    cfg = load_config(REPO / "config" / "smoke.yaml")
    assert cfg["scp"]["n_intervals"] == 300 and cfg["warmstart"]["n_nodes"] == 300
    n_m, n_s, n_t = _expected(REPO / "config" / "smoke.yaml")
    assert n_m * n_s * n_t <= 12


def test_partial_rerun_restricts_targets():
    """missions_only / seeds_only: only that mission's (and seed's) chain, no catalog or tables."""
    c = _job_counts("--config", "missions_only=[M02]")
    assert c["optimize"] == 1
    assert "catalog" not in c and "tables" not in c
    c = _job_counts("--config", "missions_only=[M02]", "seeds_only=[3]")
    assert c["optimize"] == 1
    # the one mission job makes (and deletes before it runs) only seed 3's files
    out = _snakemake("-n", "-F", "--cores", "1", "--config", "missions_only=[M02]", "seeds_only=[3]")
    assert "results/selected/M02/seed3.parquet" in out, out[-3000:]
    assert "results/selected/M02/seed0.parquet" not in out and "results/warmstart/M02/seed4" not in out


def test_sweep_outputs_one_file_per_tf():
    out = _snakemake("-n", "-F", "--cores", "1", "--configfile", "config/smoke.yaml", "-p")
    n_t = _expected(REPO / "config" / "smoke.yaml")[2]
    files = set(re.findall(r"results/sweep/M01/seed0/tf[0-9.]+\.parquet", out))
    assert len(files) == n_t, files


def test_lint_clean():
    out = _snakemake("--lint")
    assert "Congratulations, your workflow is in a good condition!" in out, out[-3000:]


def test_every_rule_has_log_benchmark_and_resources():
    """Text check of workflow/rules/*.smk: each rule block declares log, benchmark, threads and resources."""
    missing = []
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        blocks = re.split(r"^rule ", smk.read_text(), flags=re.M)[1:]
        for b in blocks:
            name = b.split(":", 1)[0].strip()
            for key in ("log:", "benchmark:", "threads:", "resources:", "mem_mb=", "runtime="):
                if key not in b:
                    missing.append(f"{smk.name}:{name} lacks {key}")
    assert not missing, missing
