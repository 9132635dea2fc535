"""Rule viewer_screenshot: open the viewer headless in Chromium, save the screenshot, check the page."""

import logging

from hoplib.report.browser import verify_viewer
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "viewer screenshot"):
    res = verify_viewer(sm.input[0], sm.output[0], int(sm.params.expected_shown),
                        float(sm.params.min_drawn_fraction))
    logging.getLogger("hoplib").info(
        "viewer: %s trajectories shown, centre %.1f %% drawn, no JavaScript error",
        res.dataset.get("hoplibShown"), 100 * res.centre_drawn_fraction)
