# Warm start -> t_f sweep (one file per t_f) -> Pareto selection, one job per (mission, seed) -> catalog.


rule optimize:
    """Warm start, t_f sweep and Pareto selection of one (mission, seed) in one process: BO warm start at the
    first t_f of the grid (paper Sec. III-A), SCP over the whole grid, each solve warm-started from the
    previous one (Sec. III-B), utopia-point selection (Sec. III-C).  One job per chain, so the start-up
    (imports, numba cache loads, shape and surface-index set-up) is paid once, not three times.  The job
    reruns as a whole: a change to any of its config slices redoes the warm start too."""
    input:
        shape_inputs(),
        solve_shape_inputs(),
        grid_input(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
    output:
        warmstart="results/warmstart/{mission}/seed{seed}.parquet",
        sweep=[f"results/sweep/{{mission}}/seed{{seed}}/tf{t}.parquet" for t in TF_TAGS],
        front="results/pareto/{mission}/seed{seed}.parquet",
        selected="results/selected/{mission}/seed{seed}.parquet",
    params:
        mission=mission_slice,
        tf_grid_h=TF_H,
        warmstart=config["warmstart"],
        scp=config["scp"],
        selection=config["selection"],
        spacecraft=config["spacecraft"],
        body=config["body"],
    log:
        "logs/optimize/{mission}/seed{seed}.log",
    benchmark:
        "benchmarks/optimize/{mission}/seed{seed}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=160,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/optimize.py"


rule catalog:
    """One row per (mission, seed) at the selected t_f, and every sweep solve."""
    input:
        pareto_files(),
    output:
        catalog="results/catalog.parquet",
        points="results/sweep_points.parquet",
    params:
        missions=config["missions"],
        seeds=SEEDS,
        tf_grid_h=TF_H,
    log:
        "logs/catalog.log",
    benchmark:
        "benchmarks/catalog.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/catalog.py"
