"""Rule provision_data: a NEAR PDS file from the search path or the archive, sha256-verified."""

from pathlib import Path

from hoplib.steps.body import provision
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "provision_data"):
    out = Path(sm.output[0])
    provision(name=out.name, data_cfg=sm.params.data, dest_dir=out.parent)
