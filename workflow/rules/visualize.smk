# Report figures (every mission's Pareto fronts, the Monte Carlo miss distribution, every clearance
# profile), the interactive 3-D viewer and its headless-browser screenshot, and the run's software versions
# and effective config; all marked for `snakemake --report` (captions in workflow/report/).
import sys

from hoplib.report.browser import BrowserUnavailable, find_browser

VIEW_SELECTED = expand("results/selected/{mission}/seed{seed}.parquet", mission=MISSIONS, seed=SEEDS)
VIEW_SEED = SEEDS[0]
try:
    find_browser()
    HAVE_BROWSER = True
except BrowserUnavailable as _exc:
    HAVE_BROWSER = False
    print(f"note: results/figures/viewer.png is skipped ({_exc})", file=sys.stderr)

STUDY_TARGETS.extend(
    [
        "results/figures/pareto_grid.png",
        "results/figures/viewer.html",
        "results/versions.txt",
    ]
    + (["results/figures/viewer.png"] if HAVE_BROWSER else [])
)


rule report_figures:
    """Pareto fronts of every mission, the Monte Carlo miss histogram, every selected clearance profile."""
    input:
        selected=VIEW_SELECTED,
        fronts=expand("results/pareto/{mission}/seed{seed}.parquet", mission=MISSIONS, seed=SEEDS),
        runs=expand("results/montecarlo/{mission}_runs.parquet", mission=MISSIONS),
        paper_reference=PAPER_FILE,
    output:
        pareto_grid=report("results/figures/pareto_grid.png", caption="../report/pareto_grid.rst",
                           category="1 Catalog (Sec. IV-A)", subcategory="Figures"),
        miss_histogram=report("results/figures/miss_histogram.png", caption="../report/miss_histogram.rst",
                              category="4 Robustness (Sec. IV-D)", subcategory="Monte Carlo"),
        clearance_grid=report("results/figures/clearance_grid.png", caption="../report/clearance_grid.rst",
                              category="1 Catalog (Sec. IV-A)", subcategory="Figures"),
    params:
        d_safe_km=config["scp"]["d_safe_km"],
        paper={k: PAPER.get(k, {}) for k in ("table3", "montecarlo", "catalog")},
    log:
        "logs/report_figures.log",
    benchmark:
        "benchmarks/report_figures.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/report_figures.py"


rule viewer:
    """Self-contained interactive 3-D viewer of every selected trajectory (plotly.js inline)."""
    input:
        selected=VIEW_SELECTED,
        shape=SHAPE,
    output:
        report("results/figures/viewer.html", caption="../report/viewer.rst", category="1 Catalog (Sec. IV-A)",
               subcategory="3-D viewer"),
    params:
        sites_km=config["sites_km"],
        initial_seed=VIEW_SEED,
        color_by="clearance",
    log:
        "logs/viewer.log",
    benchmark:
        "benchmarks/viewer.tsv"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/viewer.py"


# Only where a headless browser is found: a rule whose report() output cannot be made would make
# `snakemake --report` fail ("marked for report but does not exist") on a machine without one.
if HAVE_BROWSER:

    rule viewer_screenshot:
        """The viewer opened headless in Chromium (no network): screenshot; fails on a JavaScript error, a blank
        centre or a trajectory count other than the missions of the first seed."""
        input:
            "results/figures/viewer.html",
        output:
            report("results/figures/viewer.png", caption="../report/viewer_screenshot.rst",
                   category="1 Catalog (Sec. IV-A)", subcategory="3-D viewer"),
        params:
            initial_seed=VIEW_SEED,
            expected_shown=len(MISSIONS),
            min_drawn_fraction=0.05,
        log:
            "logs/viewer_screenshot.log",
        benchmark:
            "benchmarks/viewer_screenshot.tsv"
        threads: 1
        resources:
            mem_mb=2500,  # chromium: 1.4 GB peak measured on the smoke viewer
            runtime=10,
        conda:
            "../envs/hoplib.yaml"
        script:
            "../scripts/viewer_screenshot.py"


rule versions:
    """Software versions of the run and the effective (validated) config, for the report."""
    input:
        "environment.lock",
    output:
        versions=report("results/versions.txt", caption="../report/versions.rst", category="6 Workflow",
                        subcategory="Provenance"),
        config=report("results/config.yaml", caption="../report/config.rst", category="6 Workflow",
                      subcategory="Provenance"),
    params:
        config=config,
    log:
        "logs/versions.log",
    benchmark:
        "benchmarks/versions.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/versions.py"
