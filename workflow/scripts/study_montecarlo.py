"""Rule montecarlo_mission: closed-loop Monte Carlo of one mission's selected trajectories."""

import logging
import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.steps.session import script_session  # noqa: E402
from hoplib.studies.job import StudyJob  # noqa: E402
from hoplib.studies.montecarlo import run_files  # noqa: E402

with script_session(sm.log[0], f"montecarlo {sm.wildcards.mission}"):
    job = StudyJob(
        shape_path=sm.input.shape,
        grid_path=sm.input.grid,
        spacecraft=sm.params.spacecraft,
        body=sm.params.body,
        scp=sm.params.scp,
        audit_path=sm.input.audit,
    )
    run_files(
        job,
        selected_files=list(sm.input.selected),
        mc_cfg=sm.params.montecarlo,
        outputs={"summary": sm.output.summary, "runs": sm.output.runs},
        exact_seeds=tuple(sm.params.exact_seeds),
        log=logging.getLogger("hoplib.studies"),
    )
