"""Rules optimize and paper_optimize: warm start, t_f sweep and Pareto selection of one (mission, seed) in
one process.  A rule with a `warmstart` output computes the warm start; with a `warmstart` input, reads it."""

import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.campaign import ChainFiles, MissionJob, run_chain, script_session  # noqa: E402

with script_session(sm.log[0], f"{sm.rule} {sm.wildcards.mission} seed {sm.wildcards.seed}") as timing:
    job = MissionJob(
        shape_path=sm.input.shape,
        grid_path=next((f for f in sm.input if str(f).endswith("gravity_grid.parquet")), None),
        mission=sm.params.mission,
        seed=int(sm.wildcards.seed),
        spacecraft=sm.params.spacecraft,
        body=sm.params.body,
        clearance_path=sm.input.clearance,
        audit_path=sm.input.audit,
    )
    compute = "warmstart" in sm.output.keys()
    files = ChainFiles(
        warmstart=sm.output.warmstart if compute else sm.input.warmstart,
        sweep=list(sm.output.sweep),
        front=sm.output.front,
        selected=sm.output.selected,
    )
    sections = {k: sm.params.get(k) for k in ("warmstart", "scp", "selection")}
    run_chain(job, files, sm.params.tf_grid_h, sections, timing, warm_start=compute)
