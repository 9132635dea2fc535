# Multi-start portfolio (beyond the paper; config portfolio): per (mission, seed), SCP from more warm starts at
# the seed's selected t_f; then corridors across seeds and candidates and the best-of-portfolio catalog.
# portfolio.enabled: false keeps the paper's protocol alone (Table III is the paper-protocol catalog either way).

STUDY_TARGETS.extend(PORTFOLIO_FILES)  # PORTFOLIO, PORTFOLIO_FILES: common.smk (the seeds rule reads them)
_ps = config["portfolio"]["seeds"]
PORTFOLIO_SEEDS = SEEDS if _ps is None else [int(s) for s in _ps]
for _s in PORTFOLIO_SEEDS:
    if _s not in SEEDS:
        raise ValueError(f"portfolio.seeds: {_s} is not a seed of this config ({SEEDS})")
if config["corridor_sweep"]["selection"] == "utopia" and not CORRIDOR_SWEEP:
    raise ValueError("corridor_sweep.selection utopia needs portfolio.enabled and corridor_sweep.enabled")


rule portfolio_run:
    """The portfolio's candidates of every portfolio seed of one mission at each seed's selected t_f, each
    audited; one process per mission, so a start two seeds share (the line, a BO landing on the same
    control point) is solved once; with portfolio.screen_intervals each candidate is screened at that
    coarse N first and only the cheapest of each corridor not yet finished at that t_f is solved at
    scp.n_intervals (hoplib.multistart.screen)."""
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


rule corridor_sweep:
    """Every corridor of one mission's portfolio over the whole t_f grid, chained from its cheapest found
    hop (solved again from the same start); a corridor whose cheapest hop is a seed's selected hop takes
    that seed's own sweep; with corridor_sweep.paper_starts, one more solve at every grid t_f from the paper
    formulation's hop of the ablation seed at that t_f; with corridor_sweep.repair_rounds, the mission's front
    mended from its neighbours (config corridor_sweep; hoplib.studies.corridor_sweep)."""
    input:
        runs="results/portfolio/{mission}.parquet",
        selected=expand("results/selected/{{mission}}/seed{seed}.parquet", seed=PORTFOLIO_SEEDS),
        warmstart=expand("results/warmstart/{{mission}}/seed{seed}.parquet", seed=PORTFOLIO_SEEDS),
        sweeps=expand("results/sweep/{{mission}}/seed{seed}/tf{tag}.parquet", seed=PORTFOLIO_SEEDS, tag=TF_TAGS),
        reverse_hops=portfolio_reverse_files,
        paper_sweep=paper_start_files,
        labels=solve_shape_inputs(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        grid=grid_input(),
    output:
        "results/portfolio_sweep/{mission}.parquet",
    params:
        mission=mission_slice,
        body=config["body"],
        spacecraft=config["spacecraft"],
        scp=config["scp"],
        warmstart=config["warmstart"],
        portfolio=config["portfolio"],
        # the keys that change the sweeps (selection is the portfolio rule's alone: changing it reruns no sweep)
        corridor_sweep=CORRIDOR_SWEEP_SOLVES,
        tf_grid_h=TF_H,
    log:
        "logs/corridor_sweep/{mission}.log",
    benchmark:
        "benchmarks/corridor_sweep/{mission}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=60,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/corridor_sweep.py"


rule portfolio:
    """Corridors per mission over every seed and candidate, and the best-of-portfolio catalog; with the
    corridor sweeps, the multi-start front per mission (results/portfolio_envelope.parquet)."""
    input:
        runs=expand("results/portfolio/{mission}.parquet", mission=MISSIONS),
        selected=expand("results/selected/{mission}/seed{seed}.parquet", mission=MISSIONS, seed=SEEDS),
        sweeps=expand("results/portfolio_sweep/{mission}.parquet", mission=MISSIONS) if CORRIDOR_SWEEP else [],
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
        **(dict(envelope="results/portfolio_envelope.parquet",
                envelope_csv=report("results/tables/portfolio_envelope.csv", caption="../report/portfolio_envelope.rst",
                                    category=CAT_SEEDS, subcategory="Tables"),
                envelope_md="results/tables/portfolio_envelope.md") if CORRIDOR_SWEEP else {}),
    params:
        portfolio=config["portfolio"],
        scp=config["scp"],
        corridor_sweep=config["corridor_sweep"],
        masses_kg=[config["spacecraft"]["m_wet_kg"], config["spacecraft"]["m_dry_kg"]],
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
