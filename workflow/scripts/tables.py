"""Rule tables: Table III (CSV, Markdown, LaTeX) and the Sec. IV-A summary beside the paper."""

from hoplib.config import Spacecraft
from hoplib.report.tables import write_tables
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "tables"):
    write_tables(
        catalog_path=sm.input.catalog,
        points_path=sm.input.points,
        paper=sm.params.paper,
        spacecraft=Spacecraft.from_config(sm.params.spacecraft),
        d_safe_km=sm.params.d_safe_km,
        max_iterations=sm.params.max_iterations,
        outputs=dict(sm.output),
    )
