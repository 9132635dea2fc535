"""Rule corridor_sweep: every portfolio corridor of one mission over the whole t_f grid."""

import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.config import WarmStartSettings  # noqa: E402
from hoplib.multistart.settings import PortfolioSettings  # noqa: E402
from hoplib.steps.multistart import SweepSolves, seed_files, sweep_files  # noqa: E402
from hoplib.steps.session import script_session  # noqa: E402
from hoplib.studies.job import StudyJob  # noqa: E402


def _files(x):
    return [x] if isinstance(x, str) else list(x)


selected = _files(sm.input.selected)
sweeps = _files(sm.input.sweeps)
n_tf = len(sm.params.tf_grid_h)
if len(sweeps) != n_tf * len(selected):
    raise ValueError(f"rule corridor_sweep: {len(sweeps)} sweep files for {len(selected)} seeds x {n_tf} "
                     "flight times")
paper = _files(sm.input.paper_sweep)
solves = sm.params.corridor_sweep
want, repair_rounds = bool(solves["paper_starts"]), int(solves["repair_rounds"])
if want != bool(paper) or (paper and len(paper) != n_tf):
    raise ValueError(f"rule corridor_sweep: corridor_sweep.paper_starts is {want} with {len(paper)} "
                     f"paper-formulation sweep files for {n_tf} flight times")
with script_session(sm.log[0], f"corridor_sweep {sm.wildcards.mission}"):
    job = StudyJob.from_rule(sm)
    sweep_files(
        job,
        run_file=sm.input.runs,
        seeds=seed_files(selected, _files(sm.input.warmstart), _files(sm.input.reverse_hops),
                         [sweeps[i * n_tf:(i + 1) * n_tf] for i in range(len(selected))]),
        warmstart=WarmStartSettings.from_config(sm.params.warmstart),
        st=PortfolioSettings.from_config(sm.params.portfolio),
        tf_grid_h=sm.params.tf_grid_h,
        out=sm.output[0],
        solves=SweepSolves(tuple(paper), repair_rounds),
    )
