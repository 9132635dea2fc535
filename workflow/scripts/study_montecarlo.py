"""Rule montecarlo_mission: closed-loop Monte Carlo of one mission's selected trajectories."""

import logging
import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.config import BodyParams, SCPSettings, Spacecraft  # noqa: E402
from hoplib.dynamics.tracker import TrackerSettings  # noqa: E402
from hoplib.steps.session import script_session  # noqa: E402
from hoplib.studies.job import StudyJob  # noqa: E402
from hoplib.studies.montecarlo import run_files  # noqa: E402

with script_session(sm.log[0], f"montecarlo {sm.wildcards.mission}"):
    job = StudyJob(
        shape_path=sm.input.shape,
        grid_path=sm.input.grid,
        spacecraft=Spacecraft.from_config(sm.params.spacecraft),
        body=BodyParams.from_config(sm.params.body),
        scp=SCPSettings.from_config(sm.params.scp),
        audit_path=sm.input.audit,
    )
    run_files(
        job,
        selected_files=list(sm.input.selected),
        settings=TrackerSettings.from_config(sm.params.montecarlo),
        outputs={"summary": sm.output.summary, "runs": sm.output.runs},
        exact_seeds=tuple(sm.params.exact_seeds),
        log=logging.getLogger("hoplib.studies"),
    )
