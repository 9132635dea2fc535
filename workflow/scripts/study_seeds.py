"""Rule seeds: seed sensitivity, basins and the multi-start catalog."""

from hoplib.campaign import script_session
from hoplib.studies.seeds import run_files

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "seeds"):
    run_files(list(sm.input), sm.output[0], sm.output[1], sm.params.tables, sm.params.paper)
