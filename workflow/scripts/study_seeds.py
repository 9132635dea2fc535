"""Rule seeds: seed sensitivity, basins and the multi-start catalog."""

from pathlib import Path

from hoplib.steps.session import script_session
from hoplib.studies.seeds import run_files

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "seeds"):
    tables = str(Path(sm.output[2]).parent)
    portfolio = list(sm.input.portfolio)
    run_files(selected_files=list(sm.input.selected), out=sm.output[0], out_totals=sm.output[1],
              tables_dir=tables, paper=sm.params.paper,
              portfolio_files=tuple(portfolio) if portfolio else None)
