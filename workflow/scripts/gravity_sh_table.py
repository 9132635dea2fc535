"""Rule gravity_sh_table: constant-density polyhedra against the NEAR15A spherical-harmonic field."""

from pathlib import Path

from hoplib.models.body import load_shape
from hoplib.models.gravity.sh import read_near15a
from hoplib.steps.session import script_session
from hoplib.studies.model_error.near import gravity_comparison, write_gravity_tables

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "gravity_sh_table"):
    t = sm.params.table
    shapes = {Path(f).stem: load_shape(f) for f in sm.input.shapes}
    coef, acc, info = gravity_comparison(
        shapes,
        read_near15a(sm.input.near15a, sm.input.near15a_lbl),
        density_kg_m3=float(sm.params.density_kg_m3),
        degree=int(t["max_degree"]),
        radius_factors=list(t["radius_factors"]),
        n_points=int(t["points"]),
    )
    write_gravity_tables(
        coef,
        acc,
        info,
        out_coef=sm.output.coefficients,
        out_acc=sm.output.accelerations,
        tables_dir=str(Path(sm.output.md).parent),
    )
