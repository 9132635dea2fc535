"""Rule portfolio: corridors and the best-of-portfolio catalog over every (mission, seed)."""

from pathlib import Path

from hoplib.multistart.settings import CorridorSweepSettings, PortfolioSettings
from hoplib.steps.multistart import aggregate_files
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "portfolio"):
    aggregate_files(
        list(sm.input.runs),
        selected_files=list(sm.input.selected),
        st=PortfolioSettings.from_config(sm.params.portfolio),
        outputs={"best": sm.output.best, "corridors": sm.output.corridors, "runs": sm.output.runs,
                 "envelope": sm.output.get("envelope"), "tables_dir": str(Path(sm.output.csv).parent)},
        sweep_files=list(sm.input.sweeps),
        cs=CorridorSweepSettings.from_config(sm.params.corridor_sweep),
        masses_kg=tuple(sm.params.masses_kg),
    )
