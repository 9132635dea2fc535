"""hoplib: fuel-optimal, collision-free powered hops on asteroid 433 Eros.

Layers (data flows one way): body -> gravity / gravity_grid / geometry -> dynamics -> warmstart -> scp
-> sweep -> studies -> report.  Units: km, s, kg throughout (thrust in kg km/s^2 = kN).
"""

__version__ = "0.1.0"
