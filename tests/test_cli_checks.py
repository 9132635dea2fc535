"""hoplib.cli refuses bad input before any work: a FROM/TO far from the surface (distance checked against
trimesh's closest point, an independent implementation), an output path under a file or onto a folder, and a
t_f grid whose flight times share a file tag (hoplib.tf_tag).  Each exits 2 with one line naming the
problem and the value, and writes nothing.  "Before any work" is checked by making the first step of the
work (gravity set-up, warm start) fail loudly if reached.  The body is the committed stand-in mesh, so these
tests need no PDS files."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from hoplib.cli import main
from hoplib.config import DEFAULT_CONFIG
from hoplib.models.body import load_shape

STANDIN = Path(__file__).resolve().parent / "data" / "standin_eros320.tab"


class WorkStarted(AssertionError):
    """Raised by the stand-ins of the first steps of a solve."""


@pytest.fixture()
def env(tmp_path, monkeypatch):
    """A config on the stand-in body (sites P1, P3 on two of its vertices), cwd in an empty folder, and the
    first steps of any solve replaced by WorkStarted."""
    from hoplib.mission import solve
    from hoplib.steps import optimize

    body = load_shape(STANDIN)
    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["data"]["shape"] = STANDIN.name
    cfg["data"]["files"] = {STANDIN.name: {"url": "file:///none", "sha256": hashlib.sha256(
        STANDIN.read_bytes()).hexdigest()}}
    cfg["data"]["audit_shape"] = cfg["data"]["clearance_shape"] = STANDIN.name
    cfg["sites_km"] = {"P1": body.vertices[0].tolist(), "P3": body.vertices[3].tolist()}
    cfg["missions"] = {"M01": ["P1", "P3"]}
    cp = tmp_path / "c.yaml"
    cp.write_text(yaml.safe_dump(cfg))
    monkeypatch.setenv("HOPLIB_DATA_DIR", str(STANDIN.parent))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)

    def refuse(*a, **k):
        raise WorkStarted("the solve was set up although the input is bad")

    monkeypatch.setattr(optimize, "load_gravity", refuse)
    monkeypatch.setattr(solve, "compute_warmstart", refuse)
    return {"cfg": cfg, "config": cp, "work": work, "body": body}


def _fails(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    return err


def _hop(env, target, out, *extra):
    return ["hop", "P1", target, "--tf", "1.5", "--seed", "0", "-o", str(out), "--config", str(env["config"]),
            *extra]


def test_far_coordinate_refused_with_its_distance(env, capsys):
    """100,0,0 is ~84 km from the stand-in; the message gives the distance trimesh finds."""
    p = np.array([[100.0, 0.0, 0.0]])
    tm = trimesh.Trimesh(env["body"].vertices, env["body"].faces, process=False)
    ref = float(trimesh.proximity.closest_point(tm, p)[1][0])
    out = env["work"] / "hop.parquet"
    err = _fails(_hop(env, "100,0,0", out), capsys)
    assert f"{ref:.3f} km outside the surface" in err and "'100,0,0'" in err and "--surface-tol 0.5" in err
    assert not out.exists() and list(env["work"].iterdir()) == []


def test_surface_tolerance_option(env, capsys):
    """A point 0.3 km off a vertex (along its normal) passes the default 0.5 km, not --surface-tol 0.2."""
    b = env["body"]
    k = int(np.argmax(b.vertices[:, 0]))  # x > 0: the argument does not start with "-"
    xyz = ",".join(f"{c:.9f}" for c in b.vertices[k] + 0.3 * b.vertex_normals[k])
    out = env["work"] / "hop.parquet"
    with pytest.raises(WorkStarted):
        main(_hop(env, xyz, out))
    err = _fails(_hop(env, xyz, out, "--surface-tol", "0.2"), capsys)
    assert "km outside the surface (more than --surface-tol 0.2 km)" in err
    with pytest.raises(SystemExit) as e:  # argparse's own error: usage, then the one-line reason
        main(_hop(env, xyz, out, "--surface-tol", "-1"))
    assert e.value.code == 2 and "--surface-tol must be a non-negative distance in km, got '-1'" in (
        capsys.readouterr().err.strip().splitlines()[-1]
    )
    assert not out.exists()


def test_output_under_a_file_or_onto_a_folder(env, capsys):
    """-o below a regular file (hop and sweep), -o onto an existing folder (hop), sweep -o onto a file."""
    blocker = env["work"] / "afile"
    blocker.write_text("x")
    err = _fails(_hop(env, "P3", blocker / "hop.parquet"), capsys)
    assert "afile is a file, not a folder" in err
    err = _fails(_hop(env, "P3", env["work"]), capsys)
    assert "is an existing folder" in err
    sweep = ["sweep", "P1", "P3", "--seed", "0", "--config", str(env["config"]), "-o"]
    assert "exists and is not a folder" in _fails([*sweep, str(blocker)], capsys)
    assert "afile is a file, not a folder" in _fails([*sweep, str(blocker / "sub")], capsys)
    assert sorted(p.name for p in env["work"].iterdir()) == ["afile"] and blocker.read_text() == "x"


def test_sweep_refuses_colliding_tf_tags(env, tmp_path, capsys):
    """1.501 h and 1.504 h share the file tag 1.50 (hoplib.tf_tag): refused like the workflow."""
    from hoplib.mission.timegrid import tf_tag

    assert tf_tag(1.501) == tf_tag(1.504)
    cfg = dict(env["cfg"], tf_grid_h=[1.501, 1.504, 2.0])
    cp = tmp_path / "tags.yaml"
    cp.write_text(yaml.safe_dump(cfg))
    out = env["work"] / "sw"
    err = _fails(["sweep", "P1", "P3", "--seed", "0", "--config", str(cp), "-o", str(out)], capsys)
    assert "collide" in err and "1.501" in err and "1.504" in err
    assert not out.exists()


def test_console_error_is_one_line_without_traceback(tmp_path):
    """The real console: exit 2, a single stderr line, no traceback, nothing written."""
    (tmp_path / "afile").write_text("x")
    import hoplib

    envv = dict(os.environ, PYTHONPATH=str(Path(hoplib.__file__).parents[1]))  # the hoplib under test
    r = subprocess.run([sys.executable, "-m", "hoplib.cli", "hop", "P1", "P3", "--tf", "1", "--seed", "0",
                        "-o", str(tmp_path / "afile" / "h.parquet")], capture_output=True, text=True,
                       cwd=tmp_path, env=envv)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    f = tmp_path / "afile"
    want = f"hoplib hop: error: -o {f / 'h.parquet'}: {f} is a file, not a folder"
    assert r.stderr.strip().splitlines() == [want]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
