"""Rule tour_report: the tour table beside the paper's fixed tour, and the best tour on the shape."""

from hoplib.report.tour_report import render_tour
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "tour report"):
    render_tour(sm.input.tour, sm.input.legs, sm.input.shape, dict(sm.output), sm.params.paper)
