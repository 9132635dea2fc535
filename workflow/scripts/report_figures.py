"""Rule report_figures: every mission's Pareto fronts, the Monte Carlo miss histogram, the clearance
profiles."""

from hoplib.report.figures import render_report_figures
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "report figures"):
    render_report_figures(list(sm.input.selected), list(sm.input.fronts), list(sm.input.runs),
                          dict(sm.output), float(sm.params.d_safe_km), dict(sm.params.paper))
