"""hoplib: fuel-optimal, collision-free powered hops between surface sites of small bodies.

The front door (:mod:`hoplib.api`): :class:`Body` (a mesh file with a density and a spin),
:func:`design_hop` (one hop -> :class:`Hop`), :func:`sweep_hop` (a t_f sweep and its utopia choice ->
:class:`HopSweep`), :func:`design_tour` (a multi-site tour with chained masses, by :mod:`hoplib.tour` ->
:class:`Tour`).  The names are loaded on first use, so ``import hoplib.config`` stays light.
Units: km, s, kg throughout (thrust in kg km/s^2 = kN).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = ["Body", "Hop", "HopSweep", "Tour", "ShapeError", "design_hop", "sweep_hop", "design_tour",
           "__version__"]



def kernel_digest(root: Path) -> str:
    """12 hex digits of a SHA-256 over the relative path and the bytes of every ``*.py`` file under
    ``root`` that uses numba: the key of the compiled-kernel cache (:func:`_key_numba_cache`)."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        data = p.read_bytes()
        if b"numba" in data:
            h.update(p.relative_to(root).as_posix().encode() + b"\0" + data + b"\0")
    return h.hexdigest()[:12]


def _key_numba_cache() -> None:
    """Point numba's on-disk cache at ``__pycache__/numba-<kernel_digest>`` beside the package, unless
    NUMBA_CACHE_DIR is set or numba is already imported.  numba checks a cached function against its own
    source file only, so a kernel that calls a changed kernel of another module would otherwise keep the
    old callee's compiled code; keyed by every kernel source, a change anywhere compiles them all afresh
    once, and the same sources always load the same code."""
    if "NUMBA_CACHE_DIR" in os.environ or "numba" in sys.modules:
        return
    root = Path(__file__).resolve().parent
    try:
        os.environ["NUMBA_CACHE_DIR"] = str(root / "__pycache__" / f"numba-{kernel_digest(root)}")
    except OSError:  # an unreadable source tree: numba's default cache
        pass


_key_numba_cache()

if TYPE_CHECKING:
    from hoplib.api import Body, Hop, HopSweep, ShapeError, Tour, design_hop, design_tour, sweep_hop


def __getattr__(name: str) -> Any:
    if name in __all__ and name != "__version__":
        from hoplib import api

        return getattr(api, name)
    raise AttributeError(f"module 'hoplib' has no attribute {name!r}")
