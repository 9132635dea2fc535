"""The compiled-kernel cache is keyed by the kernel sources (hoplib/__init__.py).

numba checks a cached function against its own source file only: a kernel that calls a kernel of
another module keeps the callee's old compiled code after the callee changes.  The cache folder is
therefore named after a digest of every numba-using source file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from hoplib import kernel_digest

SRC = Path(__file__).resolve().parents[1] / "src"


def _tree(tmp_path: Path) -> Path:
    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "a.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    (root / "sub" / "b.py").write_text("import numba\n\nC = 2.0\n")
    (root / "plain.py").write_text("X = 1\n")
    return root


def test_digest_follows_the_kernel_sources_only(tmp_path):
    root = _tree(tmp_path)
    d0 = kernel_digest(root)
    assert len(d0) == 12 and kernel_digest(root) == d0
    (root / "plain.py").write_text("X = 2\n")  # no numba in it: the compiled code cannot depend on it
    assert kernel_digest(root) == d0
    (root / "sub" / "b.py").write_text("import numba\n\nC = 3.0\n")  # a kernel module changed
    d1 = kernel_digest(root)
    assert d1 != d0
    (root / "sub" / "b.py").rename(root / "b.py")  # the same bytes under another path
    assert kernel_digest(root) not in (d0, d1)


def _cache_dir_in_fresh_process(env: dict) -> str:
    code = "import hoplib, os; print(os.environ.get('NUMBA_CACHE_DIR', ''))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_import_keys_the_cache_unless_the_user_set_it():
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(SRC)
    got = _cache_dir_in_fresh_process(env)
    assert Path(got) == SRC / "hoplib" / "__pycache__" / f"numba-{kernel_digest(SRC / 'hoplib')}"
    env["NUMBA_CACHE_DIR"] = "/elsewhere"
    assert _cache_dir_in_fresh_process(env) == "/elsewhere"
