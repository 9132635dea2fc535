"""Rules optimize (every seed of one mission) and paper_optimize (one (mission, seed)): warm start, t_f sweep
and Pareto selection per seed, in one process.  A rule with `warmstart` outputs computes the warm starts;
with `warmstart` inputs, reads them.  The seeds are those of the rule's warm-start files (seed<k>.parquet),
not a param, so that a seeds_only rerun leaves the params of the other seeds' files as they were."""

import os
import re

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.config import (  # noqa: E402
    BodyParams,
    SCPSettings,
    SelectionSettings,
    Spacecraft,
    WarmStartSettings,
)
from hoplib.steps.optimize import ChainFiles, ChainSettings, MissionJob, run_mission  # noqa: E402
from hoplib.steps.session import script_session  # noqa: E402


def _files(x):
    return [x] if isinstance(x, str) else list(x)


compute = "warmstart" in sm.output.keys()
ws_files = _files(sm.output.warmstart if compute else sm.input.warmstart)
seeds = [int(re.search(r"seed(\d+)\.parquet$", str(f)).group(1)) for f in ws_files]
n_tf = len(sm.params.tf_grid_h)
sweep, fronts, selected = _files(sm.output.sweep), _files(sm.output.front), _files(sm.output.selected)
if not (len(sweep) == n_tf * len(seeds) and len(fronts) == len(selected) == len(seeds)):
    raise ValueError(f"rule {sm.rule}: outputs do not match {len(seeds)} seeds x {n_tf} flight times")
label = f"{sm.rule} {sm.wildcards.mission} seed{'s' if len(seeds) > 1 else ''} {','.join(map(str, seeds))}"
with script_session(sm.log[0], label) as timing:
    job = MissionJob(
        shape_path=sm.input.shape,
        grid_path=next((f for f in sm.input if str(f).endswith("gravity_grid.parquet")), None),
        mission=sm.params.mission,
        seed=seeds[0],
        spacecraft=Spacecraft.from_config(sm.params.spacecraft),
        body=BodyParams.from_config(sm.params.body),
        clearance_path=sm.input.clearance,
        audit_path=sm.input.audit,
    )
    files = {s: ChainFiles(warmstart=ws_files[i], sweep=sweep[i * n_tf:(i + 1) * n_tf], front=fronts[i],
                           selected=selected[i]) for i, s in enumerate(seeds)}
    ws_params = sm.params.get("warmstart")  # absent when the rule reads its warm starts
    settings = ChainSettings(
        warmstart=None if ws_params is None else WarmStartSettings.from_config(ws_params),
        scp=SCPSettings.from_config(sm.params.scp),
        selection=SelectionSettings.from_config(sm.params.selection),
    )
    run_mission(job, files, sm.params.tf_grid_h, settings, timing, warm_start=compute)
