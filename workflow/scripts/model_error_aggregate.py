"""Rule model_error: gather the truth-model tables; statistics beside the design model and the nominal MC."""

from pathlib import Path

from hoplib.steps.session import script_session
from hoplib.studies.model_error.summary import aggregate_files

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "aggregate model_error"):
    aggregate_files(
        list(sm.input.tables),
        list(sm.input.runs),
        montecarlo_file=sm.input.montecarlo,
        out=sm.output.table,
        out_runs=sm.output.runs,
        tables_dir=str(Path(sm.output.md).parent),
    )
