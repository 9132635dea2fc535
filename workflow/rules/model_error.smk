# Model error (issue 15): the selected trajectories flown closed loop (PD tracker) and open loop on truth models
# (config montecarlo.truth_models, one job each, plus the design model 'nominal'), and the constant-density
# polyhedron's spherical-harmonic coefficients and accelerations beside the measured NEAR15A field.

from hoplib.studies.model_error.config import check_data_files, label_files, truth_model_files

TRUTH_MODELS = {m["name"]: m for m in config["montecarlo"].get("truth_models") or []}
if "nominal" in TRUTH_MODELS:
    raise ValueError("montecarlo.truth_models: the name 'nominal' is reserved for the design model")
TRUTH_NAMES = ["nominal"] + list(TRUTH_MODELS)
ME = config["model_error"]
ME_FLIGHT = {k: v for k, v in ME.items() if k != "gravity_table"}
ME_SEEDS = [int(s) for s in ME["seeds"] if int(s) in SEEDS]
check_data_files(config)  # every shape named here and NEAR15A are data.files entries


wildcard_constraints:
    truth_model="|".join(re.escape(n) for n in TRUTH_NAMES),


STUDY_TARGETS.extend(
    [
        "results/model_error.parquet",
        "results/tables/model_error_summary.md",
        "results/tables/gravity_vs_near15a.md",
    ]
)


rule model_error_model:
    """One truth model: the model_error.seeds' selected trajectories of every mission, model_error.runs closed-loop
    runs each (the nominal Monte Carlo's first draws) and the open-loop replay, clearance on model_error.clearance_shape."""
    input:
        unpack(lambda w: truth_model_files(TRUTH_MODELS.get(w.truth_model), DATA_FILES)),
        selected=expand("results/selected/{mission}/seed{seed}.parquet", mission=MISSIONS, seed=ME_SEEDS),
        shape=SHAPE,
        grid=GRID,
        clearance_shape=f"resources/{ME['clearance_shape']}",
        clearance_shape_lbl=label_files(ME["clearance_shape"], DATA_FILES),
    output:
        table="results/model_error/{truth_model}.parquet",
        runs="results/model_error/{truth_model}_runs.parquet",
    params:
        model=lambda w: TRUTH_MODELS.get(w.truth_model),
        body=config["body"],
        spacecraft=config["spacecraft"],
        montecarlo={k: v for k, v in config["montecarlo"].items() if k != "truth_models"},
        scp=config["scp"],
        model_error=ME_FLIGHT,
    log:
        "logs/model_error/{truth_model}.log",
    benchmark:
        "benchmarks/model_error/{truth_model}.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(always=True) + 1000,
        runtime=60,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/model_error_model.py"


rule model_error:
    """All truth models' rows, per-model statistics beside the design model and the nominal Monte Carlo."""
    input:
        tables=expand("results/model_error/{truth_model}.parquet", truth_model=TRUTH_NAMES),
        runs=expand("results/model_error/{truth_model}_runs.parquet", truth_model=TRUTH_NAMES),
        montecarlo="results/montecarlo.parquet",
    output:
        table="results/model_error.parquet",
        runs="results/model_error_runs.parquet",
        csv=report("results/tables/model_error.csv", caption="../report/model_error.rst", category="Beyond the paper",
                   subcategory="Model error"),
        md="results/tables/model_error.md",
        summary_csv=report("results/tables/model_error_summary.csv", caption="../report/model_error_summary.rst",
                           category="Beyond the paper", subcategory="Model error"),
        summary_md="results/tables/model_error_summary.md",
    log:
        "logs/model_error.log",
    benchmark:
        "benchmarks/model_error.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/model_error_aggregate.py"


rule gravity_sh_table:
    """Spherical-harmonic coefficients (degree <= model_error.gravity_table.max_degree) of the constant-density
    polyhedra beside NEAR15A with its sigmas, and acceleration differences outside the Brillouin sphere."""
    input:
        shapes=[f"resources/{s}" for s in ME["gravity_table"]["shapes"]],
        labels=[label_files(s, DATA_FILES) for s in ME["gravity_table"]["shapes"]],
        near15a="resources/n15acoeff.tab",
        near15a_lbl="resources/n15acoeff.lbl",
    output:
        coefficients="results/gravity_vs_near15a.parquet",
        accelerations="results/gravity_vs_near15a_accel.parquet",
        md="results/tables/gravity_vs_near15a.md",
        csv=report("results/tables/gravity_vs_near15a.csv", caption="../report/gravity_vs_near15a.rst", category="Beyond the paper",
                   subcategory="Model error"),
        accel_md="results/tables/gravity_vs_near15a_accel.md",
        accel_csv=report("results/tables/gravity_vs_near15a_accel.csv",
                         caption="../report/gravity_vs_near15a_accel.rst", category="Beyond the paper", subcategory="Model error"),
    params:
        density_kg_m3=config["body"]["density_kg_m3"],
        table=ME["gravity_table"],
    log:
        "logs/gravity_sh_table.log",
    benchmark:
        "benchmarks/gravity_sh_table.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=20,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/gravity_sh_table.py"
