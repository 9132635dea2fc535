# hoplib campaign: shape model -> gravity grid -> warm starts -> t_f sweeps -> Pareto selection -> catalog -> tables.
#
#   P="--profile workflow/profiles/default"     (local runs; or --profile workflow/profiles/slurm)
#   snakemake $P                                full paper campaign (config/config.yaml)
#   snakemake $P --configfile config/smoke.yaml the CI smoke campaign (replaces config/config.yaml entirely)
#   snakemake $P --config missions_only='[M02]' --forcerun optimize                 one mission, all seeds
#   snakemake $P --config missions_only='[M02]' seeds_only='[3]' --forcerun optimize one mission and seed
#   (then a plain `snakemake $P` refreshes the catalog and tables from the new files; see workflow/README.md)
from snakemake.utils import min_version, validate

min_version("9.0")


# A --configfile on the command line replaces the paper campaign instead of being merged into it
# (merging would keep all 20 missions in the smoke run).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


# `snakemake --report results/report.zip` (make report): this text opens the report.
report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/body.smk"
include: "workflow/rules/optimize.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/visualize.smk"


if exists("workflow/rules/studies.smk"):

    include: "workflow/rules/studies.smk"
    include: "workflow/rules/safety.smk"
    include: "workflow/rules/portfolio.smk"


if exists("workflow/rules/model_error.smk"):

    include: "workflow/rules/model_error.smk"


include: "workflow/rules/tour.smk"


rule all:
    default_target: True
    input:
        all_targets(),
