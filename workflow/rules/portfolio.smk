# Multi-start portfolio (beyond the paper; config portfolio): per (mission, seed), SCP from more warm starts at
# the seed's selected t_f; then corridors across seeds and candidates and the best-of-portfolio catalog.
# portfolio.enabled: false keeps the paper's protocol alone (Table III is the paper-protocol catalog either way).

STUDY_TARGETS.extend(PORTFOLIO_FILES)  # PORTFOLIO, PORTFOLIO_FILES: common.smk (the seeds rule reads them)
_ps = config["portfolio"]["seeds"]
PORTFOLIO_SEEDS = SEEDS if _ps is None else [int(s) for s in _ps]
for _s in PORTFOLIO_SEEDS:
    if _s not in SEEDS:
        raise ValueError(f"portfolio.seeds: {_s} is not a seed of this config ({SEEDS})")


rule portfolio_run:
    """The portfolio's candidates of every portfolio seed of one mission at each seed's selected t_f, each
    audited; one process per mission, so a start two seeds share (the line, a BO landing on the same
    control point) is solved once."""
    input:
        selected=expand("results/selected/{{mission}}/seed{seed}.parquet", seed=PORTFOLIO_SEEDS),
        warmstart=expand("results/warmstart/{{mission}}/seed{seed}.parquet", seed=PORTFOLIO_SEEDS),
        reverse_hops=portfolio_reverse_files,
        labels=solve_shape_inputs(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        grid=grid_input(),
    output:
        "results/portfolio/{mission}.parquet",
    params:
        mission=mission_slice,
        body=config["body"],
        spacecraft=config["spacecraft"],
        scp=config["scp"],
        warmstart=config["warmstart"],
        portfolio=config["portfolio"],
    log:
        "logs/portfolio/{mission}.log",
    benchmark:
        "benchmarks/portfolio/{mission}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=60,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/portfolio_run.py"


rule portfolio:
    """Corridors per mission over every seed and candidate, and the best-of-portfolio catalog."""
    input:
        runs=expand("results/portfolio/{mission}.parquet", mission=MISSIONS),
        selected=expand("results/selected/{mission}/seed{seed}.parquet", mission=MISSIONS, seed=SEEDS),
    output:
        best="results/portfolio.parquet",
        corridors="results/portfolio_corridors.parquet",
        runs="results/portfolio_runs.parquet",
        csv=report("results/tables/portfolio.csv", caption="../report/portfolio.rst",
                   category=CAT_SEEDS, subcategory="Tables"),
        md="results/tables/portfolio.md",
        corridors_csv=report("results/tables/portfolio_corridors.csv", caption="../report/portfolio_corridors.rst",
                             category=CAT_SEEDS, subcategory="Tables"),
        corridors_md="results/tables/portfolio_corridors.md",
    params:
        portfolio=config["portfolio"],
        scp=config["scp"],
    log:
        "logs/portfolio.log",
    benchmark:
        "benchmarks/portfolio.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/portfolio.py"
