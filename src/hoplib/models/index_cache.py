"""On-disk cache of the surface acceleration structures (:class:`hoplib.models.geometry.SurfaceIndex`).

Building the index of a large mesh (its BVH and the grid of exact signed distances, km, at the cell
centres) costs seconds in every process that queries the mesh; the arrays depend only on the mesh, the
grid resolution and the code that builds them.  They are kept, like numba's compiled kernels, in the
package's ``__pycache__`` folder, one ``.npz`` file per key: the mesh content, the grid resolution and the
source of the building module, with the numpy and numba versions.  A file name starts with the mesh and
grid part of its key, so storing an index removes the files of the same mesh and grid made by other code
or versions (the folder holds one index per mesh and grid, not one per edit).  A folder that cannot be
written, or a file that cannot be read, only means the index is built again.  The loaded arrays are the
built ones, bit for bit.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numba
import numpy as np

__all__ = ["index_key", "load_index", "store_index", "CACHE_DIR"]

#: where the index files are kept (beside the package's numba cache)
CACHE_DIR = Path(__file__).resolve().parent / "__pycache__"


def _digest(parts: tuple[str, ...], size: int) -> str:
    h = hashlib.blake2b(digest_size=size)
    for part in parts:
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def index_key(content_key: str, grid_cells: int, source: str) -> str:
    """The cache key of one index, ``<mesh>-<build>``: the mesh part from the mesh ``content_key`` and
    ``grid_cells``, the build part from those with the building module's ``source`` text and the numpy
    and numba versions."""
    mesh = (content_key, str(int(grid_cells)))
    return f"{_digest(mesh, 8)}-{_digest(mesh + (source, np.__version__, numba.__version__), 16)}"


def _path(key: str) -> Path:
    return CACHE_DIR / f"surface_index-{key}.npz"


def load_index(key: str) -> dict[str, np.ndarray] | None:
    """The arrays stored under ``key``, or None (no file, or one that cannot be read)."""
    p = _path(key)
    if not p.is_file():
        return None
    try:
        with np.load(p, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception:  # noqa: BLE001 - an unreadable cache file is rebuilt
        return None


def store_index(key: str, arrays: dict[str, np.ndarray]) -> None:
    """Store ``arrays`` under ``key`` (written to a temporary file, then renamed into place) and remove
    the files of the same mesh and grid under other keys; any failure is ignored."""
    try:
        CACHE_DIR.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=CACHE_DIR, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)
            os.replace(tmp, _path(key))
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        mesh = key.split("-", 1)[0]
        for old in CACHE_DIR.glob(f"surface_index-{mesh}-*.npz"):
            if old != _path(key):
                old.unlink(missing_ok=True)
    except OSError:
        pass
