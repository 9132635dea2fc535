"""hoplib: fuel-optimal, collision-free powered hops between surface sites of small bodies.

The front door (:mod:`hoplib.api`): :class:`Body` (a mesh file with a density and a spin),
:func:`design_hop` (one hop -> :class:`Hop`), :func:`sweep_hop` (a t_f sweep and its utopia choice ->
:class:`HopSweep`), :func:`design_tour` (a multi-site tour with chained masses, by :mod:`hoplib.tour` ->
:class:`Tour`).  The names are loaded on first use, so ``import hoplib.config`` stays light.
Units: km, s, kg throughout (thrust in kg km/s^2 = kN).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = ["Body", "Hop", "HopSweep", "Tour", "ShapeError", "design_hop", "sweep_hop", "design_tour",
           "__version__"]

if TYPE_CHECKING:
    from hoplib.api import Body, Hop, HopSweep, ShapeError, Tour, design_hop, design_tour, sweep_hop


def __getattr__(name: str) -> Any:
    if name in __all__ and name != "__version__":
        from hoplib import api

        return getattr(api, name)
    raise AttributeError(f"module 'hoplib' has no attribute {name!r}")
