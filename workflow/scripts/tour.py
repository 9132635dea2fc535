"""Rule tour: rank the visiting orders on catalog costs and re-fly the best ones with chained masses."""

from hoplib.config import BodyParams, SCPSettings, Spacecraft, WarmStartSettings
from hoplib.steps.session import script_session
from hoplib.steps.tour import run_tour
from hoplib.tour.legs import TourSettings
from hoplib.tour.settings import TourOptions

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "tour"):
    p = sm.params
    options = TourOptions.from_config(p.tour)
    settings = TourSettings(
        Spacecraft.from_config(p.spacecraft), BodyParams.from_config(p.body), SCPSettings.from_config(p.scp),
        WarmStartSettings.from_config(p.warmstart), tuple(options.tf_grid_h or p.tf_grid_h),
        int(options.seed), str(options.init), p.missions, str(options.warm_start),
    )
    points, n = list(sm.input.points), int(p.n_tf)
    catalog = {
        "table": sm.input.catalog,
        "selected": dict(zip(p.missions, sm.input.selected, strict=True)),
        "points": {m: points[i * n : (i + 1) * n] for i, m in enumerate(p.missions)} if points else {},
    }
    paths = {
        "shape": sm.input.shape,
        "clearance": sm.input.clearance,
        "audit": sm.input.audit,
        "grid": list(sm.input.grid)[0] if len(sm.input.grid) else None,
    }
    run_tour(paths, settings, p.sites_km, options, catalog, dict(sm.output))
