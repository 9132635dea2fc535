"""Generate tests/data/standin_eros320.tab: a stand-in body for the tests that run without the NEAR PDS files.

The mesh is generated, not derived from any NEAR data: an icosahedron subdivided twice (162 vertices,
320 plates) projected on the unit sphere, each vertex direction u scaled radially by

    r(u) = 1 - 0.30 exp(-(u_x / 0.3)^2) ((1 - u_y) / 2)^2 + 0.04 sin(3 atan2(u_y, u_x)) (1 - u_z^2)

(a dent on the -y side at x = 0, where Eros has its saddle, and a three-lobed ripple), then stretched to the
semi-axes (16.3, 7.6, 5.45) km: Eros's length and about its volume (2500 km^3).  A radial graph r(u) > 0
over the sphere stays a closed, non-self-intersecting, outward-oriented genus-0 surface, and a positive
diagonal stretch keeps it so.
Written in the PDS plate-model format that hoplib.models.body.load_shape reads (``v x y z`` km, then ``f i j
k``, 0-based), with this provenance in '#' comment lines at the top.

    python tests/data/make_standin.py          # writes the file; the output is deterministic

The file is not tracked: tests/conftest.py writes it (``ensure``) before the tests are collected.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

OUT = Path(__file__).with_name("standin_eros320.tab")
SEMI_AXES_KM = (16.3, 7.6, 5.45)
LEVELS = 2


def _midpoint(verts: list[np.ndarray], cache: dict[tuple[int, int], int], i: int, j: int) -> int:
    """Index of the unit vector halfway between vertices i and j (appended on first use)."""
    key = (min(i, j), max(i, j))
    if key not in cache:
        p = verts[i] + verts[j]
        verts.append(p / np.linalg.norm(p))
        cache[key] = len(verts) - 1
    return cache[key]


def icosphere(levels: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: vertices (n, 3) and outward counter-clockwise faces (m, 3), 0-based."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
             (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        cache: dict[tuple[int, int], int] = {}
        new = []
        for a, b, c in faces:
            ab, bc, ca = (_midpoint(verts, cache, i, j) for i, j in ((a, b), (b, c), (c, a)))
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(verts), np.array(faces, dtype=np.int64)


def standin() -> tuple[np.ndarray, np.ndarray]:
    """Vertices (km) and faces of the stand-in body."""
    u, f = icosphere(LEVELS)
    ux, uy, uz = u.T
    r = (1.0 - 0.30 * np.exp(-((ux / 0.3) ** 2)) * ((1.0 - uy) / 2.0) ** 2
         + 0.04 * np.sin(3.0 * np.arctan2(uy, ux)) * (1.0 - uz**2))
    return u * r[:, None] * np.array(SEMI_AXES_KM), f


def text() -> str:
    """The file's content: provenance comments, then ``v`` and ``f`` lines."""
    v, f = standin()
    head = [line.strip() for line in (__doc__ or "").strip().splitlines()]
    lines = [f"# {h}".rstrip() for h in head]
    lines += [f"v {x:16.9E} {y:16.9E} {z:16.9E}" for x, y, z in v]
    lines += [f"f {a:6d} {b:6d} {c:6d}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def write_if_changed(path: Path, want: str) -> Path:
    """Write ``want`` to ``path`` (through a temporary file beside it) unless it already holds exactly this
    content; returns path.  The generated bodies' one writer (make_bilobed.py uses it too)."""
    if not path.is_file() or path.read_text() != want:
        tmp = path.with_suffix(".tmp")
        tmp.write_text(want)
        tmp.replace(path)
    return path


def ensure(path: Path = OUT) -> Path:
    """Write the stand-in to ``path`` unless it already holds exactly this content; returns path."""
    return write_if_changed(path, text())


def main() -> None:
    ensure()
    print(f"{OUT.name}: written")


if __name__ == "__main__":
    main()
