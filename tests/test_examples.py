"""Every script under examples/ runs and writes what it says: the OBJ-body hop (which must converge), the t_f
sweep with its Pareto plot, the three-site tour (by the tour planner), and the Eros hop with its viewer (that
one needs the NEAR shape file, so it skips without it, as the other tests of NEAR data do)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import find_data

from hoplib.io import read_trajectory

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"


def _run(script: str, out: Path, env: dict | None = None) -> str:
    env = {**os.environ, **(env or {})}
    src = str(REPO / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    res = subprocess.run([sys.executable, str(EXAMPLES / script), str(out)], cwd=out.parent, env=env,
                         capture_output=True, text=True)
    tail = f"{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    assert res.returncode == 0, f"{script} exited {res.returncode}:\n{tail}"
    return res.stdout


def test_every_example_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py")} - {"make_bilobed_obj.py"}
    tested = {"obj_hop.py", "sweep_pareto.py", "tour.py", "eros_hop.py"}
    assert scripts == tested


def test_obj_hop_example_converges(tmp_path):
    out = tmp_path / "out"
    _run("obj_hop.py", out)
    tr = read_trajectory(out / "obj_hop.parquet")
    assert tr.meta["status"] == "converged" and tr.meta["audit_ok"] is True
    assert "plotly" in (out / "obj_hop.html").read_text()[:200000]


def test_sweep_example_writes_its_pareto_plot(tmp_path):
    out = tmp_path / "out"
    _run("sweep_pareto.py", out)
    front = pd.read_csv(out / "pareto.csv")
    assert list(front["tf_h"]) == sorted(front["tf_h"]) and front["selected"].sum() == 1
    assert front.loc[front["selected"], "converged"].all()
    assert (out / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tour_example_chains_the_masses(tmp_path):
    out = tmp_path / "out"
    _run("tour.py", out)
    table = pd.read_csv(out / "tour.csv")  # one row per order re-flown by the tour planner
    assert len(table) == 2 and table["fuel_kg"].is_monotonic_increasing and table["converged"].all()
    assert sorted(table["order"]) == ["A-B-C", "A-C-B"] and (table["catalog_fuel_kg"] > 0).all()
    per_leg = pd.read_csv(out / "tour_legs.csv")  # hoplib.tour.tables.tour_frame
    assert len(per_leg) == 4 and set(per_leg["hop_source"]) == {"computed"}
    legs = [read_trajectory(out / f"tour_leg{i}.parquet") for i in (1, 2)]
    assert legs[1].m[0] == pytest.approx(legs[0].m[-1])  # leg 2 starts with the mass leg 1 left
    assert table["fuel_kg"].iloc[0] == pytest.approx(legs[0].m[0] - legs[1].m[-1])


def test_eros_example_with_its_viewer(tmp_path):
    data = find_data("eros001708.tab").parent
    out = tmp_path / "out"
    _run("eros_hop.py", out, {"HOPLIB_DATA_DIR": str(data)})
    tr = read_trajectory(out / "eros_hop.parquet")
    assert tr.meta["body"]["name"] == "eros001708" and len(tr.t) == 101
    assert "plotly" in (out / "eros_hop.html").read_text()[:200000]
