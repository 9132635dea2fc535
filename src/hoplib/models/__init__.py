"""The body and its models: shape, sites and missions (``body``), exact signed clearance and the surface
index (``geometry``), and gravity (``gravity``)."""
