# Tour planner (hoplib.tour): rank every visiting order of the tour's sites by summed catalog fuel, re-fly the
# best tour.k orders (and tour.reference_orders, the paper's P1-P2-P3-P4-P5) leg by leg from the mass the
# previous leg left; hops the catalog lacks are computed on the fly.  Then the table beside the paper's fixed
# tour (Sec. IV-A) and the best tour on the shape.

from hoplib.tour.tables import paper_tour_reference

TOUR = config["tour"]
TOUR_SITES = list(TOUR["sites"] or config["sites_km"])
TOUR_SEED = int(TOUR["seed"])
if TOUR_SEED not in SEEDS:
    raise ValueError(f"tour.seed {TOUR_SEED} is not a seed of this config ({SEEDS})")
for _s in TOUR_SITES + [TOUR["start"]]:
    if _s not in config["sites_km"]:
        raise ValueError(f"tour: site {_s!r} is not in sites_km ({', '.join(config['sites_km'])})")
if TOUR["start"] not in TOUR_SITES:
    raise ValueError(f"tour.start {TOUR['start']!r} is not one of tour.sites {TOUR_SITES}")
# catalog missions between two tour sites: their selected trajectories warm-start the legs
TOUR_MISSIONS = {m: list(ab) for m, ab in config["missions"].items() if set(ab) <= set(TOUR_SITES)}


# the paper's fixed tour (Sec. IV-A): {order, fuel_kg, budget_pct}, its order read from its missions
# (config/config.yaml's missions where this config lacks them); {} when unknown
PAPER_TOUR = paper_tour_reference(
    {**(yaml.safe_load(Path("config/config.yaml").read_text()) or {}).get("missions", {}), **config["missions"]},
    PAPER.get("catalog", {}),
)


STUDY_TARGETS.extend(["results/tables/tour.md", "results/figures/tour_best.png"])


rule tour:
    """Order search on the catalog's hop fuel, then chained re-optimization of the best orders."""
    input:
        shape_inputs(),
        solve_shape_inputs(),
        shape=SHAPE,
        clearance=CLEARANCE_SHAPE,
        audit=AUDIT_SHAPE,
        grid=grid_input(),
        catalog="results/catalog.parquet",
        selected=[f"results/selected/{m}/seed{TOUR_SEED}.parquet" for m in TOUR_MISSIONS],
        # warm_start per_tf: every sweep point of those hops (leg t_f k starts from the hop's point at t_f k)
        points=[f for m in TOUR_MISSIONS for f in sweep_files(m, TOUR_SEED)] if TOUR["warm_start"] == "per_tf" else [],
    output:
        tour="results/tour.parquet",
        legs="results/tour/legs.parquet",
        hops="results/tour/hops.parquet",
    params:
        tour=TOUR,
        missions=TOUR_MISSIONS,
        sites_km={s: list(config["sites_km"][s]) for s in TOUR_SITES},
        tf_grid_h=TF_H,
        n_tf=len(TF_H),
        spacecraft=config["spacecraft"],
        body=config["body"],
        scp=config["scp"],
        warmstart=config["warmstart"],
    log:
        "logs/tour.log",
    benchmark:
        "benchmarks/tour.tsv"
    threads: 1
    resources:
        mem_mb=grid_mem_mb(),
        runtime=240,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/tour.py"


rule tour_report:
    """results/tables/tour.{md,csv} beside the paper's fixed tour, and the best tour on the shape."""
    input:
        tour="results/tour.parquet",
        legs="results/tour/legs.parquet",
        shape=SHAPE,
        paper_reference=PAPER_FILE,
    output:
        md="results/tables/tour.md",
        csv=report("results/tables/tour.csv", caption="../report/tour.rst", category="Beyond the paper", subcategory="Tour planner"),
        png=report("results/figures/tour_best.png", caption="../report/tour_best.rst", category="Beyond the paper",
                   subcategory="Tour planner"),
    params:
        paper=PAPER_TOUR,
    log:
        "logs/tour_report.log",
    benchmark:
        "benchmarks/tour_report.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/hoplib.yaml"
    script:
        "../scripts/tour_report.py"
