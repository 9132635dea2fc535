"""Checks of the smoke DAG's outputs: every table exists and holds finite numbers, the catalog is complete."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pandas as pd
import yaml

root = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
cfg = yaml.safe_load((root / "config" / "smoke.yaml").read_text())
problems: list[str] = []

cat = pd.read_parquet(root / "results" / "catalog.parquet")
want = len(cfg["missions"]) * len(cfg["seeds"])
if len(cat) != want:
    problems.append(f"catalog.parquet has {len(cat)} rows, expected {want}")
for col in ("tf_h", "fuel_kg", "dv_scp_ms", "iterations", "min_clearance_km"):
    if col not in cat or not cat[col].map(lambda x: isinstance(x, int | float) and math.isfinite(x)).all():
        problems.append(f"catalog.parquet column {col} missing or not finite")

tables = sorted((root / "results" / "tables").glob("*.csv"))
if not tables:
    problems.append("no tables in results/tables")
for t in ["table3.csv", "summary.csv"]:
    if not (root / "results" / "tables" / t).is_file():
        problems.append(f"results/tables/{t} missing")
t3 = pd.read_csv(root / "results" / "tables" / "table3.csv")
if len(t3) != len(cfg["missions"]):
    problems.append(f"table3.csv has {len(t3)} rows, expected {len(cfg['missions'])}")
for p in tables:
    df = pd.read_csv(p)
    num = df.select_dtypes("number")
    if num.size and not (num.stack().map(math.isfinite)).all():
        # allowed: blank paper/difference cells; any other non-finite value is a failure
        bad = [c for c in num if not num[c].dropna().map(math.isfinite).all()]
        if bad:
            problems.append(f"{p.name}: non-finite values in {bad}")
    if p.name in ("table3.csv", "summary.csv") and num.empty:
        problems.append(f"{p.name}: no numbers")
print(f"checked {len(tables)} tables and {len(cat)} catalog rows")
if problems:
    print("smoke check FAILED:\n  " + "\n  ".join(problems))
    sys.exit(1)
print("smoke check passed")
