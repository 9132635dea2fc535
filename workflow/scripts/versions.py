"""Rule versions: software versions of the run and the effective config."""

from hoplib.report.provenance import write_config, write_versions
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "versions"):
    write_versions(sm.output.versions, sm.input[0])
    write_config(sm.output.config, dict(sm.params.config))
