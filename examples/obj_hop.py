"""One hop on a body read from an OBJ file: the generated bilobed body examples/bilobed.obj (about 3.9 km
long; examples/make_bilobed_obj.py wrote it), density 2000 kg/m^3, spin period 4 h.

    python examples/obj_hop.py [OUT_DIR]      # writes OUT_DIR/obj_hop.parquet and obj_hop.html

Exits 1 unless the hop converged and passed its audit.
"""

import sys
from pathlib import Path

import yaml

from hoplib import Body, design_hop

HERE = Path(__file__).resolve().parent
out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "out"

body = Body.from_file(HERE / "bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
settings = yaml.safe_load((HERE / "bilobed.yaml").read_text())
# from the top of one lobe to the top of the other, across the neck (body-fixed km, projected on the surface)
hop = design_hop(body, (-0.95, 0.0, 1.0), (0.75, 0.0, 0.9), tf_h=1.0, settings=settings, seed=0)
flown = hop.replay()  # u = T/m held first-order between nodes, on the exact gravity
print(f"{hop.status}: fuel {hop.fuel_kg:.4f} kg, {hop.iterations} iterations, min cruise clearance "
      f"{1000 * hop.min_clearance_km:.0f} m, replay miss {1e6 * flown.attrs['miss_km']:.1f} mm")
print(hop.to_parquet(out / "obj_hop.parquet"), hop.show(out / "obj_hop.html"))
sys.exit(0 if hop.converged and hop.audit["audit_ok"] else 1)
