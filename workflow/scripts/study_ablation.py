"""Rule ablation_mission: straight line vs BO warm start at the selected t_f."""

from hoplib.config import WarmStartSettings
from hoplib.steps.session import script_session
from hoplib.studies.ablation import run_files
from hoplib.studies.job import StudyJob

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], f"ablation {sm.wildcards.mission}"):
    job = StudyJob.from_rule(sm)
    run_files(
        job,
        selected_file=sm.input.selected,
        warmstart_file=sm.input.warmstart,
        warmstart=WarmStartSettings.from_config(sm.params.warmstart),
        out=sm.output[0],
    )
