"""Precomputed polyhedral gravity on a multi-level grid with a local, C1 tricubic Hermite interpolant:
``kernels`` (numba), ``layout`` (the levels' nodes), ``field`` (:class:`GravityGrid`), ``store`` (Parquet)."""
