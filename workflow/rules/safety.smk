# Safety on the real shape (beyond the paper): the paper formulation re-run for the ablation seed (the price of
# safety), the sites on the clearance shape, and the audit of every solve on the finest plate model.

PAPER_SCP = {**config["scp"], "formulation": "paper"}

STUDY_TARGETS.extend(["results/safety.parquet", "results/tables/safety.md", "results/tables/price_of_safety.md",
                      "results/tables/sites.md"])


rule paper_optimize:
    """The t_f sweep and utopia selection of one (mission, ablation seed) in the paper formulation
    (scp.formulation: paper), from that chain's warm start; one process, as rule optimize."""
    input:
        shape_inputs(),
        solve_shape_inputs(),
        grid_input(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        warmstart="results/warmstart/{mission}/seed{seed}.parquet",
    output:
        sweep=[f"results/paper_formulation/sweep/{{mission}}/seed{{seed}}/tf{t}.parquet" for t in TF_TAGS],
        front="results/paper_formulation/pareto/{mission}/seed{seed}.parquet",
        selected="results/paper_formulation/selected/{mission}/seed{seed}.parquet",
    params:
        mission=mission_slice,
        tf_grid_h=TF_H,
        scp=PAPER_SCP,
        selection=config["selection"],
        spacecraft=config["spacecraft"],
        body=config["body"],
    log:
        "logs/paper_optimize/{mission}/seed{seed}.log",
    benchmark:
        "benchmarks/paper_optimize/{mission}/seed{seed}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=130,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/optimize.py"


rule safety:
    """Audit of every solve on the audit shape (sweeps, selections, ablation, perturbation, Monte Carlo), the
    sites on the clearance shape, and the price of safety against the paper formulation."""
    input:
        sweeps=expand("results/sweep/{mission}/seed{seed}/tf{t}.parquet", mission=MISSIONS, seed=SEEDS, t=TF_TAGS),
        selected=ALL_SELECTED,
        paper_selected=expand("results/paper_formulation/selected/{mission}/seed{seed}.parquet", mission=MISSIONS,
                              seed=[ABLATION_SEED]),
        ablation="results/ablation.parquet",
        perturbation="results/perturbation_runs.parquet",
        montecarlo="results/montecarlo.parquet",
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
    output:
        audit="results/safety.parquet",
        csv=report("results/tables/safety.csv", caption="../report/safety.rst", category="Safety on the real shape"),
        md="results/tables/safety.md",
        price_csv=report("results/tables/price_of_safety.csv", caption="../report/price_of_safety.rst",
                         category="Safety on the real shape"),
        price_md="results/tables/price_of_safety.md",
        sites_csv=report("results/tables/sites.csv", caption="../report/sites.rst",
                         category="Safety on the real shape"),
        sites_md="results/tables/sites.md",
    params:
        scp=config["scp"],
        sites_km=config["sites_km"],
    log:
        "logs/safety.log",
    benchmark:
        "benchmarks/safety.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/study_safety.py"
