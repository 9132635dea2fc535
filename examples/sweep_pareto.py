"""A flight-time sweep of one hop on the bilobed OBJ body and its Pareto plot: fuel against t_f, each solve
warm-started from the previous one, the utopia point chosen (nearest to the best t_f and the best final mass).

    python examples/sweep_pareto.py [OUT_DIR]     # writes OUT_DIR/pareto.png and pareto.csv
"""

import sys
from pathlib import Path

import yaml

from hoplib import Body, sweep_hop

HERE = Path(__file__).resolve().parent
out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "out"

body = Body.from_file(HERE / "bilobed.obj", density_kg_m3=2000.0, spin_period_h=4.0)
settings = yaml.safe_load((HERE / "bilobed.yaml").read_text())
sweep = sweep_hop(body, (-2.2, 0.0, 0.0), (1.8, 0.0, 0.1), tf_grid_h=[0.75, 1.0, 1.25, 1.5, 2.0],
                  settings=settings, seed=0)
print(sweep.front.to_string(index=False))
print(f"utopia choice: t_f {sweep.best.tf_h:g} h, fuel {sweep.best.fuel_kg:.4f} kg")
out.mkdir(parents=True, exist_ok=True)
sweep.front.to_csv(out / "pareto.csv", index=False)
print(sweep.plot(out / "pareto.png"))
sys.exit(0 if sweep.front["converged"].any() else 1)
