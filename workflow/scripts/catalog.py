"""Rule catalog: one row per (mission, seed) at its selected t_f, and every sweep solve."""

from hoplib.steps.catalog import build_catalog
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "catalog"):
    build_catalog(
        front_files=list(sm.input),
        catalog_out=sm.output.catalog,
        points_out=sm.output.points,
        meta={
            "missions_config": sm.params.missions,
            "seeds": sm.params.seeds,
            "tf_grid_h": sm.params.tf_grid_h,
        },
    )
