"""Generate a bilobed stand-in body for the SCP merit tests: a small contact-binary asteroid that is not Eros.

The mesh is generated: an icosahedron subdivided three times (642 vertices, 1280 plates) on the unit sphere,
each vertex direction u scaled to the radius of the smooth union of two ellipsoids seen from the origin,

    r(u) = (t_a(u)^p + t_b(u)^p)^(1/p),   p = 8,

t_a, t_b the distances along u to the surfaces of the lobes (centres (-0.95, 0, 0) and (0.75, 0, 0.1) km,
semi-axes (1.2, 1.0, 0.9) and (0.95, 0.8, 0.75) km; the origin lies inside both).  The p-norm is a smooth
maximum, so the neck between the lobes has no crease.  Body: about 3.9 km long, the neck about 1.2 km
wide; the tests give it a density of 2000 kg/m^3 and a spin period of 4 h about +z.  A radial graph
r(u) > 0 over the sphere is a closed, non-self-intersecting, outward-oriented genus-0 surface.  Written in
the PDS plate-model format that load_shape (hoplib.models.body) reads (``v x y z`` km, then
``f i j k``, 0-based), with this provenance in '#' lines.

    python tests/data/make_bilobed.py PATH     # writes the file; the output is deterministic
"""

from __future__ import annotations

import functools
import importlib.util
import sys
from pathlib import Path
from typing import Any

import numpy as np

LOBES_KM = (((-0.95, 0.0, 0.0), (1.2, 1.0, 0.9)), ((0.75, 0.0, 0.1), (0.95, 0.8, 0.75)))
SMOOTH_P = 8.0
LEVELS = 3
DENSITY_KG_M3 = 2000.0
SPIN_PERIOD_H = 4.0


@functools.cache
def _standin() -> Any:
    """The module tests/data/make_standin.py (its icosphere and its file writer)."""
    spec = importlib.util.spec_from_file_location("make_standin", Path(__file__).with_name("make_standin.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _icosphere(levels: int) -> tuple[np.ndarray, np.ndarray]:
    """The unit icosphere of tests/data/make_standin.py."""
    return _standin().icosphere(levels)


def lobe_distance(u: np.ndarray, centre: tuple, semi_axes: tuple) -> np.ndarray:
    """(n,) distance t > 0 from the origin along unit directions u (n,3) to the surface of the ellipsoid
    |(x - c) / a| = 1 (km; the origin must be inside it): the positive root of the quadratic in t."""
    c, a = np.asarray(centre, float), np.asarray(semi_axes, float)
    ua, ca = u / a, c / a
    A = (ua * ua).sum(1)
    B = -2.0 * (ua * ca).sum(1)
    C = float(ca @ ca) - 1.0
    if C >= 0:
        raise ValueError("the origin must lie inside every lobe")
    return (-B + np.sqrt(B * B - 4.0 * A * C)) / (2.0 * A)


def bilobed() -> tuple[np.ndarray, np.ndarray]:
    """Vertices (km) and faces of the bilobed body."""
    u, f = _icosphere(LEVELS)
    t = np.stack([lobe_distance(u, c, a) for c, a in LOBES_KM])
    r = (t**SMOOTH_P).sum(0) ** (1.0 / SMOOTH_P)
    return u * r[:, None], f


def text() -> str:
    """The file's content: provenance comments, then ``v`` and ``f`` lines."""
    v, f = bilobed()
    lines = [f"# {h.strip()}".rstrip() for h in (__doc__ or "").strip().splitlines()]
    lines += [f"v {x:16.9E} {y:16.9E} {z:16.9E}" for x, y, z in v]
    lines += [f"f {a:6d} {b:6d} {c:6d}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def ensure(path: Path) -> Path:
    """Write the body to ``path`` unless it already holds exactly this content; returns path."""
    return _standin().write_if_changed(path, text())


if __name__ == "__main__":
    out = ensure(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("standin_bilobed.tab"))
    print(f"{out}: written")
