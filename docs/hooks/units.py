"""MkDocs hook: replace ``<!-- units-tables -->`` with the column units of every table the library writes,
read from the writers' ``*_UNITS`` dictionaries (so the page cannot drift from the files)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))  # this checkout's library

MODULES = ("hoplib.io", "hoplib.steps.optimize", "hoplib.steps.catalog", "hoplib.studies.ablation",
           "hoplib.studies.seeds", "hoplib.studies.reprojection", "hoplib.studies.montecarlo",
           "hoplib.studies.perturbation", "hoplib.studies.safety", "hoplib.studies.model_error.flight",
           "hoplib.tour.tables", "hoplib.multistart.rows")
MARKER = "<!-- units-tables -->"


def units_markdown() -> str:
    out = []
    for name in MODULES:
        mod = importlib.import_module(name)
        for attr in sorted(a for a in vars(mod) if a.endswith("_UNITS")):
            units = getattr(mod, attr)
            if not isinstance(units, dict) or not all(isinstance(v, str) for v in units.values()):
                continue
            out.append(f"### `{name}.{attr}`\n\n| column | unit |\n|---|---|")
            out += [f"| `{c}` | {u or '(label)'} |" for c, u in units.items()]
            out.append("")
    return "\n".join(out)


def on_page_markdown(markdown: str, page, config, files) -> str:
    return markdown.replace(MARKER, units_markdown()) if MARKER in markdown else markdown
