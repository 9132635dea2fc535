"""``hoplib hop --body MESH ...`` on the API: no config file, the body's own density and spin; bad input is
one line on exit 2 with nothing written; the tool no longer introduces itself as one asteroid's."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from hoplib.cli import build_parser, main
from hoplib.io import read_trajectory

REPO = Path(__file__).resolve().parents[1]
OBJ = REPO / "examples" / "bilobed.obj"
BODY = ["--body", str(OBJ), "--density", "2000", "--spin-period-h", "4", "--n-intervals", "60"]
SITES = ["--", "-0.95,0,1", "0.75,0,0.9"]


def test_help_is_not_for_one_asteroid(capsys):
    assert "hops between surface sites of small bodies" in " ".join(build_parser().format_help().split())
    with pytest.raises(SystemExit):
        main(["hop", "--help"])
    assert "--body MESH" in capsys.readouterr().out


def test_hop_on_an_obj_body_without_a_config(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # no config/config.yaml here
    monkeypatch.delenv("HOPLIB_DATA_DIR", raising=False)
    out = tmp_path / "hop.parquet"
    rc = main(["hop", "--tf", "1", *BODY, "--init", "line", "-o", str(out), *SITES])
    assert rc == 0, capsys.readouterr().out
    tr = read_trajectory(out)
    assert tr.meta["status"] == "converged" and tr.meta["audit_ok"] is True
    assert tr.control_interpolation == "acceleration_foh"
    assert tr.meta["body"]["density_kg_m3"] == 2000.0
    assert tr.meta["body"]["omega_rad_s"] == pytest.approx(2 * np.pi / (4 * 3600))
    assert len(tr.t) == 61
    # drawn on the same mesh with the hop's own sites (not the config's Eros sites)
    assert main(["show", str(out), "--shape", str(OBJ), "-o", str(tmp_path / "hop.html")]) == 0
    html = (tmp_path / "hop.html").read_text()
    assert "plotly" in html and "(-0.95, 0, 1)" in html and "(0.75, 0, 0.9)" in html


def _bad_mesh(tmp_path: Path, kind: str) -> Path:
    spec = importlib.util.spec_from_file_location("make_bilobed", REPO / "tests" / "data" / "make_bilobed.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    v, f = mod.bilobed()
    if kind == "open":
        f = f[:-1]
    elif kind == "inverted":
        f = f[:, ::-1]
    elif kind == "metres":
        v = v * 1000.0
    p = tmp_path / f"{kind}.obj"
    p.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a + 1} {b + 1} {c + 1}\n"
                                                                          for a, b, c in f))
    return p


@pytest.mark.parametrize(("case", "what"), [
    ("open", "not closed"), ("inverted", "inward"), ("metres", "scale=1e-3"), ("far", "outside the surface"),
    ("nodensity", "needs --density"), ("nobody", "give --body"), ("badsite", "with --body give"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, case, what):
    out = tmp_path / "sub" / "hop.parquet"
    body, sites = list(BODY), list(SITES)
    if case in ("open", "inverted", "metres"):
        body[1] = str(_bad_mesh(tmp_path, case))
    elif case == "far":
        sites[2] = "9,0,0"
    elif case == "nodensity":
        body = [b for b in body if b not in ("--density", "2000")]
    elif case == "nobody":
        body = ["--density", "2000"]
        sites = ["P1", "P3"]
    elif case == "badsite":
        sites[2] = "north"
    with pytest.raises(SystemExit) as exc:
        main(["hop", "--tf", "1", *body, "-o", str(out), *sites])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert what in err and err.count("\n") == 1, err
    assert not out.exists() and not out.parent.exists()


@pytest.mark.parametrize("command", ["hop", "sweep"])
def test_the_paper_config_path_goes_through_the_api(tmp_path, monkeypatch, command):
    """Without --body the config's Eros is a :meth:`hoplib.api.Body.from_config` body (gravity on the
    1708-plate mesh, clearance and audit on the 22540-plate one) and the solve is the API's design_hop /
    sweep_hop, the sites the snapped vertices (needs the PDS files)."""
    from conftest import find_data

    import hoplib.api as api

    monkeypatch.setenv("HOPLIB_DATA_DIR", str(find_data("eros022540.tab").parent))
    find_data("eros001708.tab")
    seen = {}

    class Stop(Exception):
        pass

    def fake(body, a, b, *args, **kw):
        seen.update(body=body, sites=(a, b), args=args, kw=kw)
        raise Stop

    monkeypatch.setattr(api, "design_hop" if command == "hop" else "sweep_hop", fake)
    argv = ["hop", "P1", "P3", "--tf", "1.5"] if command == "hop" else ["sweep", "P1", "P3"]
    with pytest.raises(Stop):
        main([*argv, "-o", str(tmp_path / "out"), "--config", str(REPO / "config" / "config.yaml")])
    body = seen["body"]
    assert isinstance(body, api.Body) and len(body.shape.faces) == 1708 and len(body.audit.faces) == 22540
    assert body.clearance is body.audit and body.baseline == (4.463e-4, 8.43)
    assert [s["name"] for s in seen["sites"]] == ["P1", "P3"] and all("vertex" in s for s in seen["sites"])
    assert seen["args"][2]["scp"]["formulation"] == "safe"  # settings: the config's sections
