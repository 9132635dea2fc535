# Warm start -> t_f sweep (one file per t_f) -> Pareto selection per (mission, seed), one job per mission -> catalog.


rule optimize:
    """Warm starts, t_f sweeps and Pareto selections of one mission, every seed in one process: per seed a BO
    warm start at the first t_f of the grid (paper Sec. III-A), SCP over the whole grid, each solve
    warm-started from the previous one (Sec. III-B), utopia-point selection (Sec. III-C).  Seeds whose BO
    lands on the same control point (most: GPSampler finds the same box corner) share one sweep
    (hoplib.steps.optimize.SolveShare); start-up and shape set-up are paid once per mission.  The outputs are
    those of the seeds in TARGET_SEEDS (seeds_only restricts them); the job reruns as a whole: a change to
    any of its config slices redoes the warm starts too."""
    input:
        shape_inputs(),
        solve_shape_inputs(),
        grid_input(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
    output:
        warmstart=[f"results/warmstart/{{mission}}/seed{s}.parquet" for s in TARGET_SEEDS],
        sweep=[f"results/sweep/{{mission}}/seed{s}/tf{t}.parquet" for s in TARGET_SEEDS for t in TF_TAGS],
        front=[f"results/pareto/{{mission}}/seed{s}.parquet" for s in TARGET_SEEDS],
        selected=[f"results/selected/{{mission}}/seed{s}.parquet" for s in TARGET_SEEDS],
    params:
        mission=mission_slice,
        tf_grid_h=TF_H,
        warmstart=config["warmstart"],
        scp=config["scp"],
        selection=config["selection"],
        spacecraft=config["spacecraft"],
        body=config["body"],
    log:
        "logs/optimize/{mission}.log",
    benchmark:
        "benchmarks/optimize/{mission}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=600,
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
