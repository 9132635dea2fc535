# Validation studies (paper Sec. IV-B to IV-D) on the selected trajectories: closed-loop Monte Carlo, warm-start
# ablation, seed sensitivity, target perturbation, re-projection pass; figures and the results index.
# Per-mission (or per-(mission, seed)) jobs write partial tables; one aggregation job per study writes
# results/<study>.parquet and results/tables/<study>{,_summary}.{csv,md} beside the paper's values (config paper:).

ABLATION_SEED = int(config["ablation"]["seed"])
STUDY_MISSIONS = MISSIONS
STUDY_SEEDS = SEEDS


wildcard_constraints:
    study_mission=r"M[0-9]{2}",


ALL_SELECTED = expand("results/selected/{mission}/seed{seed}.parquet", mission=STUDY_MISSIONS, seed=STUDY_SEEDS)


# report categories (snakemake --report); the catalog's and the workflow's are in report.smk
CAT_ABLATION = "2 Warm-start ablation (Sec. IV-B)"
CAT_SEEDS = "3 Seed sensitivity (Sec. IV-C)"
CAT_ROBUST = "4 Robustness (Sec. IV-D)"
CAT_REPROJ = "5 Clearance re-projection"


STUDY_TARGETS.extend(
    [
        "results/montecarlo.parquet",
        "results/ablation.parquet",
        "results/seeds.parquet",
        "results/perturbation.parquet",
        "results/reprojection.parquet",
        "results/figures/catalog_seed0.png",
        "results/README.md",
    ]
)


rule montecarlo_mission:
    """Closed-loop Monte Carlo (Sec. IV-D) of every seed's selected trajectory of one mission, on the grid;
    the first montecarlo.exact_gravity_runs runs of the ablation seed re-flown on exact polyhedral gravity."""
    input:
        selected=lambda w: expand("results/selected/{m}/seed{s}.parquet", m=w.mission, s=STUDY_SEEDS),
        shape=SHAPE,
        audit=AUDIT_SHAPE,
        grid=GRID,
    output:
        summary="results/montecarlo/{mission}.parquet",
        runs="results/montecarlo/{mission}_runs.parquet",
    params:
        body=config["body"],
        spacecraft=config["spacecraft"],
        montecarlo={k: v for k, v in config["montecarlo"].items() if k != "truth_models"},  # model_error.smk's
        scp=config["scp"],
        exact_seeds=[ABLATION_SEED],
    log:
        "logs/montecarlo/{mission}.log",
    benchmark:
        "benchmarks/montecarlo/{mission}.tsv"
    threads: 2
    resources:
        mem_mb=grid_mem_mb(always=True),
        runtime=60,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_montecarlo.py"


rule montecarlo:
    """All Monte Carlo rows, campaign statistics and tables beside the paper."""
    input:
        summaries=expand("results/montecarlo/{mission}.parquet", mission=STUDY_MISSIONS),
        runs=expand("results/montecarlo/{mission}_runs.parquet", mission=STUDY_MISSIONS),
        paper_reference=PAPER_FILE,
    output:
        "results/montecarlo.parquet",
        report("results/tables/montecarlo.csv", caption="../report/montecarlo.rst",
               category=CAT_ROBUST, subcategory="Monte Carlo"),
        report("results/tables/montecarlo_summary.csv", caption="../report/montecarlo_summary.rst",
               category=CAT_ROBUST, subcategory="Monte Carlo"),
        "results/tables/montecarlo.md",
        "results/tables/montecarlo_summary.md",
    params:
        paper=PAPER.get("montecarlo", {}),
    log:
        "logs/montecarlo.log",
    benchmark:
        "benchmarks/montecarlo.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_aggregate.py"


rule ablation_mission:
    """Warm-start ablation (Sec. IV-B) of one mission at the ablation seed's selected t_f."""
    input:
        selected=f"results/selected/{{mission}}/seed{ABLATION_SEED}.parquet",
        warmstart=f"results/warmstart/{{mission}}/seed{ABLATION_SEED}.parquet",
        labels=solve_shape_inputs(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        grid=grid_input(),
    output:
        "results/ablation/{mission}.parquet",
    params:
        mission=mission_slice,
        body=config["body"],
        spacecraft=config["spacecraft"],
        scp=config["scp"],
        warmstart=config["warmstart"],
    log:
        "logs/ablation/{mission}.log",
    benchmark:
        "benchmarks/ablation/{mission}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=60,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_ablation.py"


rule ablation:
    input:
        files=expand("results/ablation/{mission}.parquet", mission=STUDY_MISSIONS),
        paper_reference=PAPER_FILE,
    output:
        "results/ablation.parquet",
        report("results/tables/ablation.csv", caption="../report/ablation.rst",
               category=CAT_ABLATION, subcategory="Tables"),
        report("results/tables/ablation_summary.csv", caption="../report/ablation_summary.rst",
               category=CAT_ABLATION, subcategory="Tables"),
        "results/tables/ablation.md",
        "results/tables/ablation_summary.md",
    params:
        paper={k: PAPER.get(k, {}) for k in ("ablation", "warmstart")},
    log:
        "logs/ablation.log",
    benchmark:
        "benchmarks/ablation.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_aggregate.py"


rule seeds:
    """Seed sensitivity (Sec. IV-C): spreads, deterministic missions, basins from the trajectories,
    per-seed totals and the multi-start catalog; with the portfolio (config portfolio.enabled), the
    corridors of every candidate and the best-of-portfolio catalog."""
    input:
        selected=ALL_SELECTED,
        portfolio=PORTFOLIO_FILES,
        paper_reference=PAPER_FILE,
    output:
        "results/seeds.parquet",
        "results/seeds_totals.parquet",
        report("results/tables/seeds.csv", caption="../report/seeds.rst",
               category=CAT_SEEDS, subcategory="Tables"),
        report("results/tables/seeds_summary.csv", caption="../report/seeds_summary.rst",
               category=CAT_SEEDS, subcategory="Tables"),
        "results/tables/seeds.md",
        "results/tables/seeds_summary.md",
        report("results/tables/seeds_totals.csv", caption="../report/seeds_totals.rst",
               category=CAT_SEEDS, subcategory="Tables"),
        "results/tables/seeds_totals.md",
    params:
        paper={"seeds": PAPER.get("seeds", {})},
    log:
        "logs/seeds.log",
    benchmark:
        "benchmarks/seeds.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_seeds.py"


rule perturbation_run:
    """Target perturbation (Sec. IV-D) of every study seed of one mission: perturbation.n_targets mini-SCPs
    per seed, in one process (start-up and shape set-up once per mission)."""
    input:
        selected=lambda w: expand("results/selected/{m}/seed{s}.parquet", m=w.mission, s=STUDY_SEEDS),
        labels=solve_shape_inputs(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        grid=grid_input(),
    output:
        "results/perturbation/{mission}.parquet",
    params:
        mission=mission_slice,
        body=config["body"],
        spacecraft=config["spacecraft"],
        scp=config["scp"],
        perturbation=config["perturbation"],
    log:
        "logs/perturbation/{mission}.log",
    benchmark:
        "benchmarks/perturbation/{mission}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=120,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_perturbation.py"


rule perturbation:
    input:
        files=expand("results/perturbation/{mission}.parquet", mission=STUDY_MISSIONS),
        paper_reference=PAPER_FILE,
    output:
        "results/perturbation.parquet",
        "results/perturbation_runs.parquet",
        report("results/tables/perturbation.csv", caption="../report/perturbation.rst",
               category=CAT_ROBUST, subcategory="Target perturbation"),
        report("results/tables/perturbation_summary.csv", caption="../report/perturbation_summary.rst",
               category=CAT_ROBUST, subcategory="Target perturbation"),
        "results/tables/perturbation.md",
        "results/tables/perturbation_summary.md",
    params:
        paper={"perturbation": PAPER.get("perturbation", {})},
    log:
        "logs/perturbation.log",
    benchmark:
        "benchmarks/perturbation.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_aggregate.py"


rule reprojection_mission:
    """One more SCP pass (facets recomputed from the final geometry) of every seed's selected trajectory of
    one mission; exact clearance before/after on the optimization mesh and the finer audit mesh."""
    input:
        selected=lambda w: expand("results/selected/{m}/seed{s}.parquet", m=w.mission, s=STUDY_SEEDS),
        labels=solve_shape_inputs(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        grid=grid_input(),
    output:
        "results/reprojection/{mission}.parquet",
    params:
        mission=mission_slice,
        body=config["body"],
        spacecraft=config["spacecraft"],
        scp=config["scp"],
        trust_km=config["perturbation"]["trust_km"],
    log:
        "logs/reprojection/{mission}.log",
    benchmark:
        "benchmarks/reprojection/{mission}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb() + 1000,
        runtime=60,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_reprojection.py"


rule reprojection:
    input:
        files=expand("results/reprojection/{mission}.parquet", mission=STUDY_MISSIONS),
        paper_reference=PAPER_FILE,
    output:
        "results/reprojection.parquet",
        report("results/tables/reprojection.csv", caption="../report/reprojection.rst",
               category=CAT_REPROJ, subcategory="Tables"),
        report("results/tables/reprojection_summary.csv", caption="../report/reprojection_summary.rst",
               category=CAT_REPROJ, subcategory="Tables"),
        "results/tables/reprojection.md",
        "results/tables/reprojection_summary.md",
    params:
        paper={"reprojection": PAPER.get("reprojection", {})},
    log:
        "logs/reprojection.log",
    benchmark:
        "benchmarks/reprojection.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_aggregate.py"


rule study_figures:
    """The paper's result figures (matplotlib Agg PNG) from the selected trajectories and fronts."""
    input:
        selected=ALL_SELECTED,
        fronts=expand("results/pareto/{mission}/seed{seed}.parquet", mission=STUDY_MISSIONS, seed=STUDY_SEEDS),
        warmstart=[f"results/warmstart/{m}/seed{ABLATION_SEED}.parquet" for m in STUDY_MISSIONS],
        shape=SHAPE,
    output:
        catalog=report("results/figures/catalog_seed0.png", caption="../report/catalog_seed0.rst",
                       category=CAT_CATALOG, subcategory="Figures"),
        p2=report("results/figures/p2_departures.png", caption="../report/p2_departures.rst",
                  category=CAT_CATALOG, subcategory="Figures"),
        basins=report("results/figures/m02_basins_xz.png", caption="../report/m02_basins_xz.rst",
                      category=CAT_SEEDS, subcategory="Figures"),
        pareto=report("results/figures/m02_pareto.png", caption="../report/m02_pareto.rst",
                      category=CAT_SEEDS, subcategory="Figures"),
        clearance=report("results/figures/m13_clearance.png", caption="../report/m13_clearance.rst",
                         category=CAT_CATALOG, subcategory="Figures"),
        ablation=report("results/figures/m02_line_vs_bezier.png", caption="../report/m02_line_vs_bezier.rst",
                        category=CAT_ABLATION, subcategory="Figures"),
    params:
        seed=ABLATION_SEED,
        scp=config["scp"],
        sites_km=config["sites_km"],
        missions=config["missions"],
    log:
        "logs/study_figures.log",
    benchmark:
        "benchmarks/study_figures.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_figures.py"


rule results_readme:
    """results/README.md: index of the tables and figures."""
    input:
        "results/montecarlo.parquet",
        "results/ablation.parquet",
        "results/seeds.parquet",
        "results/perturbation.parquet",
        "results/reprojection.parquet",
        rules.study_figures.output,
    output:
        "results/README.md",
    log:
        "logs/results_readme.log",
    benchmark:
        "benchmarks/results_readme.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_readme.py"
