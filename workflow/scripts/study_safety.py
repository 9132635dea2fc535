"""Rule safety: the audit of every solve, the sites on the clearance shape, the price of safety."""

from hoplib.config import SCPSettings
from hoplib.steps.session import script_session
from hoplib.studies.safety import run_files

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "safety"):
    run_files(
        inputs={k: sm.input[k] for k in ("sweeps", "selected", "paper_selected")},
        tables={k: sm.input[k] for k in ("ablation", "perturbation", "montecarlo")},
        shapes={"shape": sm.input.shape, "clearance": sm.input.clearance},
        scp=SCPSettings.from_config(sm.params.scp),
        sites_km=sm.params.sites_km,
        outputs=dict(sm.output.items()),
    )
