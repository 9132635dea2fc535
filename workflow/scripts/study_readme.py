"""Rule results_readme: index of the result tables and figures."""

from hoplib.report.figures import write_results_readme
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "results README"):
    write_results_readme(sm.output[0])
