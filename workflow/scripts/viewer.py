"""Rule viewer: the self-contained 3-D viewer of the selected trajectories."""

from hoplib.report.viewer import write_viewer_files
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "viewer"):
    write_viewer_files(list(sm.input.selected), sm.input.shape, dict(sm.params.sites_km), sm.output[0],
                       sm.params.color_by, int(sm.params.initial_seed))
