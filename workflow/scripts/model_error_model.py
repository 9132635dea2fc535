"""Rule model_error_model: fly the selected trajectories on one truth model (closed and open loop)."""

import logging
import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.config import BodyParams, SCPSettings, Spacecraft  # noqa: E402
from hoplib.dynamics.tracker import TrackerSettings  # noqa: E402
from hoplib.steps.session import script_session  # noqa: E402
from hoplib.studies.model_error.config import ModelErrorSettings  # noqa: E402
from hoplib.studies.model_error.flight import ModelInputs, ModelRunSettings, run_model  # noqa: E402

with script_session(sm.log[0], f"model_error {sm.wildcards.truth_model}"):
    inputs = ModelInputs(
        selected=tuple(sm.input.selected),
        shape=sm.input.shape,
        grid=sm.input.grid,
        clearance_shape=sm.input.clearance_shape,
        truth_shape=sm.input.get("truth_shape"),
        near15a=sm.input.get("near15a"),
    )
    settings = ModelRunSettings(
        body=BodyParams.from_config(sm.params.body),
        spacecraft=Spacecraft.from_config(sm.params.spacecraft),
        tracker=TrackerSettings.from_config(sm.params.montecarlo),
        scp=SCPSettings.from_config(sm.params.scp),
        model_error=ModelErrorSettings.from_config(sm.params.model_error),
    )
    run_model(
        sm.params.model,
        inputs,
        settings,
        out_table=sm.output.table,
        out_runs=sm.output.runs,
        log=logging.getLogger("hoplib.studies"),
    )
