"""Rule study_figures: the paper's result figures."""

from hoplib.config import SCPSettings
from hoplib.report.figures import render_all
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "study figures"):
    render_all(list(sm.input.selected), list(sm.input.fronts), list(sm.input.warmstart), sm.input.shape,
               dict(sm.output), int(sm.params.seed),
               SCPSettings.from_config(sm.params.scp))
