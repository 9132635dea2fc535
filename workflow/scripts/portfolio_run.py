"""Rule portfolio_run: the multi-start candidates of every portfolio seed of one mission, each at the seed's
selected t_f."""

import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.config import WarmStartSettings  # noqa: E402
from hoplib.multistart.settings import PortfolioSettings  # noqa: E402
from hoplib.steps.multistart import run_files, seed_files  # noqa: E402
from hoplib.steps.session import script_session  # noqa: E402
from hoplib.studies.job import StudyJob  # noqa: E402


def _files(x):
    return [x] if isinstance(x, str) else list(x)


with script_session(sm.log[0], f"portfolio {sm.wildcards.mission}"):
    job = StudyJob.from_rule(sm)
    run_files(
        job,
        seeds=seed_files(_files(sm.input.selected), _files(sm.input.warmstart),
                         _files(sm.input.reverse_hops)),
        warmstart=WarmStartSettings.from_config(sm.params.warmstart),
        st=PortfolioSettings.from_config(sm.params.portfolio),
        out=sm.output[0],
    )
