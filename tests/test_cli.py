"""hoplib.cli: argument parsing, site parsing (names, coordinates, snapping) and bad-input errors; one small
end-to-end hop whose file is checked against independent relations (T = m u in kN, m_0 = m_wet,
fuel = m_wet - m_N, endpoints on the snapped vertices, clearance =
hoplib.models.geometry.signed_clearance)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from hoplib.cli import CLIError, build_parser, main, parse_site
from hoplib.config import DEFAULT_CONFIG

SITES = {"P1": [-0.116, -3.076, 0.942], "P3": [15.032, -3.657, 0.466]}


def test_parse_site_name_and_coordinates():
    s = parse_site("P3", SITES)
    assert s.named and s.name == "P3" and np.allclose(s.xyz_km, SITES["P3"])
    c = parse_site("15.032,-3.657, 0.466", SITES)
    assert not c.named and np.allclose(c.xyz_km, [15.032, -3.657, 0.466])


@pytest.mark.parametrize("bad", ["P9", "1,2", "1,2,3,4", "a,b,c", "", "nan,0,0"])
def test_parse_site_rejects(bad):
    with pytest.raises(CLIError, match="site"):
        parse_site(bad, SITES)


def test_parser_forms():
    p = build_parser()
    a = p.parse_args(["hop", "P1", "P3", "--tf", "1.5", "--seed", "2", "--init", "line", "-o", "x.parquet"])
    assert (a.command, a.origin, a.target, a.tf, a.seed, a.init, str(a.output)) == (
        "hop",
        "P1",
        "P3",
        1.5,
        2,
        "line",
        "x.parquet",
    )
    a = p.parse_args(["sweep", "P1", "15.032,-3.657,0.466", "--seed", "0", "-o", "out"])
    assert a.command == "sweep" and a.target == "15.032,-3.657,0.466"
    assert p.parse_args(["bench", "scp"]).topic == "scp"


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["hop", "P1", "P3", "--tf", "0", "--seed", "0", "-o", "x.parquet"], "positive hours"),
        (["hop", "P1", "P3", "--tf", "abc", "--seed", "0", "-o", "x.parquet"], "number of hours"),
        (["hop", "P1", "P3", "--tf", "1", "--seed", "-1", "-o", "x.parquet"], "non-negative integer"),
        (
            ["hop", "P1", "P3", "--tf", "1", "--seed", "0", "--init", "zz", "-o", "x.parquet"],
            "invalid choice",
        ),
        (["hop", "P1", "P3", "--seed", "0", "-o", "x.parquet"], "--tf"),
        (["bench", "nothing"], "invalid choice"),
    ],
)
def test_bad_arguments_exit_2(argv, msg, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert msg in capsys.readouterr().err


def test_unknown_site_and_bad_config_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["hop", "P1", "Q7", "--tf", "1", "--seed", "0", "-o", str(tmp_path / "x.parquet")])
    assert e.value.code == 2 and "'Q7' is neither a configured site" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(
            [
                "hop",
                "P1",
                "P3",
                "--tf",
                "1",
                "--seed",
                "0",
                "-o",
                "x.parquet",
                "--config",
                str(tmp_path / "no.yaml"),
            ]
        )
    assert e.value.code == 2 and "config file not found" in capsys.readouterr().err


def test_small_hop_end_to_end(tmp_path, data_dir, shape, monkeypatch, capsys):
    """P1 -> coordinates near P4 with N = 40 on exact gravity; the file obeys T = m u, m_0 = m_wet, ..."""
    from hoplib.io import read_parquet, read_units
    from hoplib.models.body import snap_site
    from hoplib.models.geometry import signed_clearance

    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["scp"].update(n_intervals=40, gravity_source="exact")
    cfg["warmstart"]["n_nodes"] = 40
    cp = tmp_path / "c.yaml"
    cp.write_text(yaml.safe_dump(cfg))
    monkeypatch.setenv("HOPLIB_DATA_DIR", str(data_dir))
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "hop.parquet"
    rc = main(
        [
            "hop",
            "P1",
            "8.3,-2.5,5.9",
            "--tf",
            "1.5",
            "--seed",
            "0",
            "--init",
            "line",
            "-o",
            str(out),
            "--config",
            str(cp),
        ]
    )
    text = capsys.readouterr().out
    assert "gravity: exact polyhedral gravity" in text and "snapped" in text and "formulation safe" in text
    df, md = read_parquet(out)
    units = read_units(out)
    assert units["Tx"] == "kN" and units["x"] == "km" and units["vx"] == "km/s" and units["t"] == "s"
    assert len(df) == 41 and md["init"] == "line" and md["seed"] == 0 and md["mission"] == "custom"
    assert rc == (0 if md["converged"] else 3)
    T = df[["Tx", "Ty", "Tz"]].to_numpy()
    u = df[["ux", "uy", "uz"]].to_numpy()
    np.testing.assert_allclose(T, df["m"].to_numpy()[:, None] * u, rtol=1e-9, atol=1e-15)
    assert df["m"].iloc[0] == pytest.approx(250.0) and md["fuel_kg"] == pytest.approx(
        250.0 - df["m"].iloc[-1]
    )
    r = df[["x", "y", "z"]].to_numpy()
    # safe formulation: the snapped vertices projected onto the clearance shape, clearance measured on it
    from hoplib.models.body import load_shape
    from hoplib.models.geometry import project_site

    fine = load_shape(data_dir / "eros022540.tab")
    rad = cfg["scp"]["site_normal_radius_km"]
    a = project_site(fine, snap_site(shape, "a", cfg["sites_km"]["P1"]), rad)
    b = project_site(fine, snap_site(shape, "b", [8.3, -2.5, 5.9]), rad)
    assert md["formulation"] == "safe"
    np.testing.assert_allclose(r[0], a.position, atol=1e-6)
    np.testing.assert_allclose(r[-1], b.position, atol=1e-6)
    np.testing.assert_allclose(df["clearance"], signed_clearance(fine, r), atol=1e-12)
    assert df["t"].iloc[-1] == pytest.approx(1.5 * 3600) and len(md["log"]) >= md["iterations"] >= 1


def test_bench_dispatch(monkeypatch):
    """`hoplib bench TOPIC ARGS...` calls hoplib.bench.TOPIC.main(ARGS); a stand-in module records it."""
    import sys
    import types

    calls = []
    fake = types.ModuleType("hoplib.bench.geometry")
    fake.main = lambda argv=None: calls.append(argv)
    monkeypatch.setitem(sys.modules, "hoplib.bench.geometry", fake)
    assert main(["bench", "geometry", "--quick"]) == 0
    assert calls == [["--quick"]]
