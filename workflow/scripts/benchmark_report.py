"""Rule benchmark_report: per-rule time from the benchmark files; the optimize jobs' steps and overhead."""

from hoplib.report.tables import write_benchmark_report
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "benchmark_report"):
    write_benchmark_report(
        bench_dir=sm.params.bench_dir,
        front_files=list(sm.input.fronts),
        csv_out=sm.output.csv,
        md_out=sm.output.md,
        overhead_out=sm.output.overhead,
    )
