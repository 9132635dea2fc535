# Lists, paths, parameter slices and resources shared by the rules.  Functions only: no rules here.
import re
from os.path import exists
from pathlib import Path

import yaml

from hoplib.mission.timegrid import tf_tag
from hoplib.config import load_paper_reference, validate_config
from hoplib.multistart.settings import CorridorSweepSettings
from hoplib.multistart.starts import reverse_mission

# cross-field checks the JSON schema cannot express (sites of every mission exist, t_f ascending, masses)
validate_config(config)

MISSIONS = list(config["missions"])
SEEDS = [int(s) for s in config["seeds"]]
TF_H = [float(t) for t in config["tf_grid_h"]]
TF_TAGS = [tf_tag(t) for t in TF_H]
if len(set(TF_TAGS)) != len(TF_TAGS):
    raise ValueError(f"tf_grid_h values {TF_H} collide at two decimals (file tags {TF_TAGS})")

TARGET_MISSIONS = list(config.get("missions_only") or MISSIONS)
TARGET_SEEDS = [int(s) for s in (config.get("seeds_only") or SEEDS)]
for _m in TARGET_MISSIONS:
    if _m not in config["missions"]:
        raise ValueError(f"missions_only: {_m} is not a mission of this config ({', '.join(MISSIONS)})")
for _s in TARGET_SEEDS:
    if _s not in SEEDS:
        raise ValueError(f"seeds_only: {_s} is not a seed of this config ({SEEDS})")
PARTIAL = bool(config.get("missions_only") or config.get("seeds_only"))

SHAPE_FILE = config["data"]["shape"]
SHAPE = f"resources/{SHAPE_FILE}"
CLEARANCE_SHAPE = f"resources/{config['data']['clearance_shape']}"
AUDIT_SHAPE = f"resources/{config['data']['audit_shape']}"
GRID = "resources/gravity_grid.parquet"
DATA_FILES = list(config["data"]["files"])

# The published numbers are reference data, not run settings: config/paper.yaml, an input of every rule that
# prints a comparison with the paper.
PAPER_FILE = "config/paper.yaml"
PAPER = load_paper_reference(PAPER_FILE)

# Multi-start portfolio (workflow/rules/portfolio.smk): its outputs feed the seed study when enabled.
PORTFOLIO = bool(config["portfolio"]["enabled"])
PORTFOLIO_FILES = ["results/portfolio.parquet", "results/portfolio_corridors.parquet"] if PORTFOLIO else []
# Corridor sweeps (workflow/rules/portfolio.smk): each portfolio corridor over the t_f grid.
CORRIDOR_SWEEP = PORTFOLIO and bool(config["corridor_sweep"]["enabled"])
# the corridor_sweep keys that change the sweeps' solves (rule corridor_sweep's params)
CORRIDOR_SWEEP_SOLVES = CorridorSweepSettings.from_config(config["corridor_sweep"]).solve_options()

# Study rules (workflow/rules/studies.smk) append their final outputs here to join the default target.
STUDY_TARGETS = []


wildcard_constraints:
    mission=r"M[0-9]{2}",
    seed=r"[0-9]+",
    tf=r"[0-9]+\.[0-9]{2}",
    datafile="|".join(re.escape(f) for f in DATA_FILES),


def sweep_files(mission, seed):
    """The per-t_f trajectory files of one (mission, seed) sweep."""
    return [f"results/sweep/{mission}/seed{seed}/tf{t}.parquet" for t in TF_TAGS]


def solve_shape_inputs():
    """The clearance and audit shapes with their PDS labels (when declared)."""
    out = []
    for tab in dict.fromkeys([config["data"]["clearance_shape"], config["data"]["audit_shape"]]):
        lbl = tab.rsplit(".", 1)[0] + ".lbl"
        out += [f"resources/{tab}"] + ([f"resources/{lbl}"] if lbl in config["data"]["files"] else [])
    return out


def shape_inputs():
    """The shape model and, when declared, its PDS label (row-count check in load_shape)."""
    lbl = SHAPE_FILE.rsplit(".", 1)[0] + ".lbl"
    return [SHAPE] + ([f"resources/{lbl}"] if lbl in config["data"]["files"] else [])


def mission_slice(wildcards):
    """Everything one mission needs from the config: its id, site names and the two sites' coordinates."""
    a, b = config["missions"][wildcards.mission]
    return {"id": wildcards.mission, "origin": a, "target": b,
            "sites_km": {a: list(config["sites_km"][a]), b: list(config["sites_km"][b])}}


def grid_input(wildcards=None):
    """The gravity grid, only when the solvers use it."""
    return [GRID] if config["scp"]["gravity_source"] == "grid" else []


def grid_mem_mb(always=False):
    """Memory of a job holding the gravity grid, MB: a rough scale (6 GB at the paper's 0.1 km spacing,
    growing as spacing^-3 since the fine band dominates); refine per rule with --set-resources.
    Rules that load the grid only when the solvers use it pass always=False."""
    if not always and config["scp"]["gravity_source"] != "grid":
        return 1500
    return int(2000 + 4000 * (0.1 / float(config["gravity_grid"]["spacing_km"])) ** 3)  # 3.9 GB peak measured at 0.1 km


def pareto_files():
    return expand("results/pareto/{mission}/seed{seed}.parquet", mission=MISSIONS, seed=SEEDS)


def chain_files(missions, seeds):
    """Every file of the per-(mission, seed) chains: warm start, sweep (one file per t_f), front, selection
    (the outputs of rule optimize).

    The default target requests them all (no extra jobs: the tables need every chain) so that a missing one
    is rebuilt even when the tables look up to date: its optimize job runs again."""
    return [
        f
        for m in missions
        for s in seeds
        for f in [
            f"results/warmstart/{m}/seed{s}.parquet",
            *sweep_files(m, s),
            f"results/pareto/{m}/seed{s}.parquet",
            f"results/selected/{m}/seed{s}.parquet",
        ]
    ]


def all_targets():
    """Default target: the tables (the whole campaign), or only the per-(mission, seed) results of a
    partial rerun (missions_only / seeds_only), so that nothing else is touched; with every chain file and
    the catalog (a missing intermediate whose consumers look up to date is not rebuilt: after the catalog
    failed on a corrupt front, the next run would otherwise say "Nothing to be done")."""
    if PARTIAL:
        return chain_files(TARGET_MISSIONS, TARGET_SEEDS)
    return [
        "results/catalog.parquet",
        "results/sweep_points.parquet",
        "results/tables/table3.csv",
        "results/tables/summary.csv",
        "results/tables/benchmarks.csv",
    ] + STUDY_TARGETS + chain_files(MISSIONS, SEEDS)


def portfolio_reverse_files(wildcards):
    """Rule portfolio_run, candidate reverse: the selected hops of the mission flying the same two sites
    the other way round, one per portfolio seed (PORTFOLIO_SEEDS: portfolio.smk); none when the
    candidate is off or the config has no reverse mission."""
    if "reverse" not in config["portfolio"]["candidates"]:
        return []
    rev = reverse_mission(config["missions"], wildcards.mission)
    return [] if rev is None else [f"results/selected/{rev}/seed{s}.parquet" for s in PORTFOLIO_SEEDS]


def paper_start_files(wildcards):
    """Rule corridor_sweep, corridor_sweep.paper_starts: the paper formulation's sweep of the mission for the
    ablation seed (written by paper_optimize in safety.smk; ABLATION_SEED: studies.smk), one file per grid t_f;
    none when the paper starts are off."""
    if not CORRIDOR_SWEEP_SOLVES["paper_starts"]:
        return []
    return [f"results/paper_formulation/sweep/{wildcards.mission}/seed{ABLATION_SEED}/tf{t}.parquet"
            for t in TF_TAGS]


def iteration_inputs(wildcards):
    """The solves of the iteration table: the t_f sweeps' trajectory files (their metadata keeps the
    iteration log) and, with the studies, the paper formulation's sweeps, the perturbation re-solves, the
    portfolio candidates and the corridor sweeps."""
    files = {"sweeps": expand("results/sweep/{mission}/seed{seed}/tf{t}.parquet", mission=MISSIONS, seed=SEEDS,
                              t=TF_TAGS)}
    if exists("workflow/rules/studies.smk"):
        files["paper_sweeps"] = expand("results/paper_formulation/sweep/{mission}/seed{seed}/tf{t}.parquet",
                                       mission=MISSIONS, seed=[ABLATION_SEED], t=TF_TAGS)
        files["perturbation"] = "results/perturbation_runs.parquet"
        if PORTFOLIO:
            files["portfolio"] = "results/portfolio_runs.parquet"
        if CORRIDOR_SWEEP:
            files["corridor_sweeps"] = expand("results/portfolio_sweep/{mission}.parquet", mission=MISSIONS)
    return files
