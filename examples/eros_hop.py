"""One hop on 433 Eros, the study's body: the NEAR 1708-plate shape (found through HOPLIB_DATA_DIR, or
downloaded from the PDS archive and checked against its sha256), the paper's density and spin (the schema's
``body`` defaults) and sites P1 -> P3 of config/config.yaml, with its 3-D viewer.  N = 100 intervals and a
short BO budget keep it to a minute; the paper uses N = 300.

    python examples/eros_hop.py [OUT_DIR]     # writes OUT_DIR/eros_hop.parquet and eros_hop.html
"""

import sys
from pathlib import Path

from hoplib import Body, design_hop
from hoplib.config import load_config, schema_defaults
from hoplib.data import locate

HERE = Path(__file__).resolve().parent
out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "out"

cfg = load_config(HERE.parent / "config" / "config.yaml")
shape_file = locate(cfg["data"]["shape"], cfg["data"]["files"])
eros = schema_defaults("body")  # density kg/m^3, spin rad/s (paper Table II)
body = Body.from_file(shape_file, density_kg_m3=eros["density_kg_m3"], omega_rad_s=eros["omega_rad_s"])
settings = {"scp": {"n_intervals": 100}, "warmstart": {"n_nodes": 100, "n_trials": 12, "n_startup_trials": 6}}
hop = design_hop(body, cfg["sites_km"]["P1"], cfg["sites_km"]["P3"], tf_h=2.0, settings=settings, seed=0)
print(f"P1 -> P3: {hop.status}, fuel {hop.fuel_kg:.3f} kg, {hop.iterations} iterations, "
      f"min cruise clearance {1000 * hop.min_clearance_km:.0f} m")
print(hop.to_parquet(out / "eros_hop.parquet"), hop.show(out / "eros_hop.html"))
sys.exit(0 if hop.converged else 1)
