"""Rule catalog: one row per (mission, seed) at its selected t_f, and every sweep solve."""

from hoplib.campaign import build_catalog, script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "catalog"):
    build_catalog(
        list(sm.input),
        sm.output.catalog,
        sm.output.points,
        {"missions_config": sm.params.missions, "seeds": sm.params.seeds, "tf_grid_h": sm.params.tf_grid_h},
    )
