# Tables: Table III (CSV, Markdown, LaTeX), the Sec. IV-A summary beside the paper, and the benchmark report.
# Outputs marked report(...) go into `snakemake --report` with the caption in workflow/report/.

CAT_CATALOG = "1 Catalog (Sec. IV-A)"
CAT_WORKFLOW = "6 Workflow"


rule tables:
    """Table III and the Sec. IV-A summary figures, each beside the paper's published value."""
    input:
        catalog="results/catalog.parquet",
        points="results/sweep_points.parquet",
        paper_reference=PAPER_FILE,
    output:
        csv=report("results/tables/table3.csv", caption="../report/table3.rst", category=CAT_CATALOG,
                   subcategory="Tables"),
        md="results/tables/table3.md",
        tex="results/tables/table3.tex",
        summary=report("results/tables/summary.csv", caption="../report/summary.rst", category=CAT_CATALOG,
                       subcategory="Tables"),
        summary_md="results/tables/summary.md",
        vs_paper=report("results/tables/table3_vs_paper.csv", caption="../report/table3_vs_paper.rst",
                        category=CAT_CATALOG, subcategory="Tables"),
    params:
        paper=PAPER,
        spacecraft=config["spacecraft"],
        d_safe_km=config["scp"]["d_safe_km"],
        max_iterations=config["scp"]["max_iterations"],
    log:
        "logs/tables.log",
    benchmark:
        "benchmarks/tables.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/tables.py"


STUDY_TARGETS.append("results/tables/iterations.md")


rule iterations_table:
    """SCP iterations per solve for each study and formulation (histogram, statuses, share of time in
    rejected steps), beside the paper's figures (Sec. IV-A)."""
    input:
        unpack(iteration_inputs),
        paper_reference=PAPER_FILE,
    output:
        md="results/tables/iterations.md",
    params:
        paper=PAPER,
        max_iterations=config["scp"]["max_iterations"],
    log:
        "logs/iterations_table.log",
    benchmark:
        "benchmarks/iterations_table.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/iterations_table.py"


rule benchmark_report:
    """Where the campaign's time goes: the benchmark files of every other job, per rule; the optimize jobs
    per step (warm start, sweep, select) and their start-up overhead share (benchmark wall time vs the
    library's own timing in the fronts' metadata)."""
    input:
        catalog="results/catalog.parquet",
        fronts=pareto_files(),
        # run last, so that every other job's benchmark file exists
        after=lambda w: ["results/tables/table3.csv"] + STUDY_TARGETS,
    output:
        csv=report("results/tables/benchmarks.csv", caption="../report/benchmarks.rst", category=CAT_WORKFLOW,
                   subcategory="Timing"),
        md="results/tables/benchmarks.md",
        overhead=report("results/tables/overhead.csv", caption="../report/overhead.rst", category=CAT_WORKFLOW,
                        subcategory="Timing"),
    params:
        bench_dir="benchmarks",
    log:
        "logs/benchmark_report.log",
    benchmark:
        "benchmarks/benchmark_report.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/benchmark_report.py"
