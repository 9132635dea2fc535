"""A three-site tour on the bilobed OBJ body: from site A visit B and C in the cheaper order, each leg flown
with the mass the previous one left (chained), every leg a designed hop.

    python examples/tour.py [OUT_DIR]      # writes OUT_DIR/tour.csv and the best tour's legs as Parquet
"""

import sys
from pathlib import Path

import pandas as pd
import yaml

from hoplib import Body, design_hop
from hoplib.config import schema_defaults

HERE = Path(__file__).resolve().parent
out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "out"

body = Body.from_file(HERE / "bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
settings = yaml.safe_load((HERE / "bilobed.yaml").read_text())
sites = {"A": (-2.2, 0.0, 0.0), "B": (-0.95, 0.0, 1.0), "C": (0.75, 0.0, 0.9)}  # body-fixed km
spacecraft = schema_defaults("spacecraft")  # masses kg, thrust kN, Isp s
rows, legs = [], {}
for order in (("A", "B", "C"), ("A", "C", "B")):
    mass, hops = spacecraft["m_wet_kg"], []
    for a, b in zip(order[:-1], order[1:], strict=True):
        hop = design_hop(body, sites[a], sites[b], tf_h=1.0, settings=settings,
                         spacecraft={**spacecraft, "m_wet_kg": mass}, seed=0)
        mass -= hop.fuel_kg
        hops.append(hop)
    legs[order] = hops
    rows.append({"order": "-".join(order), "fuel_kg": spacecraft["m_wet_kg"] - mass,
                 "converged": all(h.converged for h in hops), "tf_h": sum(h.tf_h for h in hops)})
table = pd.DataFrame(rows).sort_values("fuel_kg")
print(table.to_string(index=False))
best = tuple(table.iloc[0]["order"].split("-"))
out.mkdir(parents=True, exist_ok=True)
table.to_csv(out / "tour.csv", index=False)
for i, hop in enumerate(legs[best], 1):
    print(hop.to_parquet(out / f"tour_leg{i}.parquet"))
sys.exit(0 if table.iloc[0]["converged"] else 1)
