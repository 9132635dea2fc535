"""Rule reprojection_mission: one more SCP pass per selected trajectory, clearance before/after."""

from hoplib.steps.session import script_session
from hoplib.studies.job import StudyJob
from hoplib.studies.reprojection import run_files

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], f"reprojection {sm.wildcards.mission}"):
    job = StudyJob.from_rule(sm)
    run_files(
        job,
        selected_files=list(sm.input.selected),
        trust_km=sm.params.trust_km,
        out=sm.output[0],
    )
