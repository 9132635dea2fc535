"""Rule warmstart: physics-informed BO warm start of one (mission, seed)."""

import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.campaign import run_warmstart, script_session  # noqa: E402

with script_session(sm.log[0], f"warmstart {sm.wildcards.mission} seed {sm.wildcards.seed}"):
    grid = next((f for f in sm.input if str(f).endswith("gravity_grid.parquet")), None)
    run_warmstart(
        sm.input[0],
        grid,
        sm.params.mission,
        int(sm.wildcards.seed),
        "bo",
        sm.params.tf_h,
        sm.params.warmstart,
        sm.params.spacecraft,
        sm.params.body,
        sm.params.gravity_source,
        sm.output[0],
    )
