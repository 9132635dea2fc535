"""The README's "From Python" example runs as printed, from a copy of the files it names, and returns a
converged, audited hop (no PDS file needed: the body is the committed examples/bilobed.obj)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from hoplib.io import read_trajectory

REPO = Path(__file__).resolve().parents[1]


def readme_example() -> str:
    """The first ```python block under the README's "## From Python" heading."""
    text = (REPO / "README.md").read_text()
    section = text.split("\n## From Python\n", 1)[1].split("\n## ", 1)[0]
    m = re.search(r"```python\n(.*?)```", section, flags=re.S)
    assert m, "README: no python block under 'From Python'"
    return m.group(1)


def test_readme_example_is_short():
    code = readme_example()
    assert len(code.strip().splitlines()) <= 15


def test_readme_example_runs_and_returns_a_converged_audited_hop(tmp_path, monkeypatch):
    (tmp_path / "examples").mkdir()
    shutil.copy(REPO / "examples" / "bilobed.obj", tmp_path / "examples" / "bilobed.obj")
    monkeypatch.chdir(tmp_path)
    env: dict = {}
    exec(compile(readme_example(), "README.md", "exec"), env)
    hop = env["hop"]
    assert hop.status == "converged" and hop.converged
    assert hop.audit["audit_ok"] is True
    tr = read_trajectory(tmp_path / "hop.parquet")
    assert tr.meta["status"] == "converged" and tr.control_interpolation == "acceleration_foh"
    html = (tmp_path / "hop.html").read_text()
    assert html.startswith("<html") or "plotly" in html[:5000]
