"""A three-site tour on the bilobed OBJ body with the tour planner (``hoplib.tour`` through
``hoplib.design_tour``): every hop between the sites solved at the wet mass (the cost matrix), the visiting
orders from site A ranked on it, and each re-flown leg by leg with the mass the previous leg left (chained).

    python examples/tour.py [OUT_DIR]      # writes OUT_DIR/tour.csv, tour_legs.csv and the best tour's legs
"""

import sys
from pathlib import Path

import pandas as pd
import yaml

from hoplib import Body, design_tour

HERE = Path(__file__).resolve().parent
out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "out"

body = Body.from_file(HERE / "bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
settings = yaml.safe_load((HERE / "bilobed.yaml").read_text())
settings["tour"] = {"k": 2}  # re-fly both orders from A (there are (3 - 1)! = 2)
sites = {"A": (-2.2, 0.0, 0.0), "B": (-0.95, 0.0, 1.0), "C": (0.75, 0.0, 0.9)}  # body-fixed km
tour = design_tour(body, sites, start="A", tf_grid_h=[1.0], settings=settings, seed=0)  # t_f grid in h
orders = pd.DataFrame([{"order": "-".join(c.order), "catalog_fuel_kg": csum, "fuel_kg": c.fuel_kg,
                        "tf_h": c.tf_total_h, "converged": c.converged}
                       for _, csum, c in tour.plan.chains]).sort_values("fuel_kg")  # fuel kg, t_f h
print(orders.to_string(index=False))
print(f"best {'-'.join(tour.order)}: {tour.fuel_kg:.4f} kg in {tour.tf_h:g} h, converged {tour.converged}")
out.mkdir(parents=True, exist_ok=True)
orders.to_csv(out / "tour.csv", index=False)
tour.table.to_csv(out / "tour_legs.csv", index=False)  # one row per leg of every order
for i, hop in enumerate(tour.hops(), 1):
    print(hop.to_parquet(out / f"tour_leg{i}.parquet"))
sys.exit(0 if tour.converged else 1)
