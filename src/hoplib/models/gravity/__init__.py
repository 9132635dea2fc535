"""Gravity models of the body: the exact Werner-Scheeres polyhedron (``polyhedron``), its spherical-harmonic
expansion (``sh``) and the precomputed grid interpolant of it (``grid``)."""
