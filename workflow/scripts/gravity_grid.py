"""Rule gravity_grid: build and save the gravity interpolant of the polyhedron."""

import os

sm = snakemake  # noqa: F821  (injected by Snakemake)
os.environ.setdefault("NUMBA_NUM_THREADS", str(sm.threads))

from hoplib.config import GravityGridSettings  # noqa: E402
from hoplib.steps.body import build_gravity_grid  # noqa: E402
from hoplib.steps.session import script_session  # noqa: E402

with script_session(sm.log[0], "gravity_grid"):
    build_gravity_grid(
        shape_path=sm.input[0],
        density_kg_m3=sm.params.density_kg_m3,
        grid=GravityGridSettings.from_config(sm.params.grid),
        out=sm.output[0],
    )
