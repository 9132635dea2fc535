"""Every public name of the front door has a docstring that states units, and the API reference page names
it; the documentation site builds in strict mode (skipped where mkdocs is not installed)."""

from __future__ import annotations

import inspect
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hoplib
from hoplib import api

REPO = Path(__file__).resolve().parents[1]
UNIT = re.compile(r"\b(km|kg|s|h|deg|rad/s|kg/m\^3|km/s\^2|kN|m/s|km\^3/s\^2|km\^3)\b")


def _public_members(obj) -> list[tuple[str, object]]:
    return [(n, m) for n, m in vars(obj).items() if not n.startswith("_") and (
        inspect.isfunction(m) or isinstance(m, (property, classmethod)))]


def test_top_level_names_are_the_api():
    for name in hoplib.__all__:
        if name != "__version__":
            assert getattr(hoplib, name) is getattr(api, name)
    with pytest.raises(AttributeError):
        hoplib.no_such_name  # noqa: B018


def test_every_public_name_has_a_docstring_with_units_and_is_in_the_reference():
    reference = (REPO / "docs" / "api.md").read_text()
    for name in [n for n in api.__all__ if n not in ("SiteLike", "ShapeError")]:
        obj = getattr(api, name)
        doc = inspect.getdoc(obj) or ""
        assert UNIT.search(doc), f"hoplib.api.{name}: its docstring states no unit"
        assert name in reference, f"hoplib.api.{name} is not in docs/api.md"
        if inspect.isclass(obj):
            for member, m in _public_members(obj):
                f = m.fget if isinstance(m, property) else getattr(m, "__func__", m)
                assert (f.__doc__ or "").strip(), f"hoplib.api.{name}.{member} has no docstring"
    assert "SiteLike" in reference and "ShapeError" in reference


@pytest.mark.skipif(shutil.which("mkdocs", path=str(Path(sys.executable).parent)) is None,
                    reason="mkdocs is not installed in this environment")
def test_docs_build_strict(tmp_path):
    mkdocs = shutil.which("mkdocs", path=str(Path(sys.executable).parent))
    res = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=REPO,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-3000:]
    api_html = (tmp_path / "site" / "api" / "index.html").read_text()
    for name in ("hoplib.api.Body.from_file", "hoplib.api.design_hop", "hoplib.api.Hop.control_at",
                 "hoplib.api.sweep_hop"):
        assert name in api_html
    units_html = (tmp_path / "site" / "units" / "index.html").read_text()
    assert "TRAJECTORY_UNITS" in units_html and "km/s^2" in units_html
