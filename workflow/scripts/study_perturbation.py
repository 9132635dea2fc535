"""Rule perturbation_run: displaced arrival targets of every study seed of one mission, each re-optimized."""

from hoplib.config import PerturbationSettings
from hoplib.steps.session import script_session
from hoplib.studies.job import StudyJob
from hoplib.studies.perturbation import run_file

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], f"perturbation {sm.wildcards.mission}"):
    job = StudyJob.from_rule(sm)
    run_file(job, selected_files=list(sm.input.selected),
             settings=PerturbationSettings.from_config(sm.params.perturbation), out=sm.output[0])
