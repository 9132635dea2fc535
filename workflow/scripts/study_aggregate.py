"""Rules montecarlo / ablation / perturbation / reprojection: gather the per-job tables of a study."""

from pathlib import Path

from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
rule = sm.rule
tables = str(Path(next(f for f in sm.output if str(f).endswith(".csv"))).parent)
with script_session(sm.log[0], f"aggregate {rule}"):
    if rule == "montecarlo":
        from hoplib.studies.montecarlo import aggregate_files

        aggregate_files(summary_files=list(sm.input.summaries), run_files_=list(sm.input.runs),
                        out=sm.output[0], tables_dir=tables, paper=sm.params.paper)
    elif rule == "ablation":
        from hoplib.studies.ablation import aggregate_files

        aggregate_files(files=list(sm.input.files), out=sm.output[0], tables_dir=tables,
                        paper=sm.params.paper)
    elif rule == "perturbation":
        from hoplib.studies.perturbation import aggregate_files

        aggregate_files(files=list(sm.input.files), out=sm.output[0], out_runs=sm.output[1],
                        tables_dir=tables, paper=sm.params.paper)
    elif rule == "reprojection":
        from hoplib.studies.reprojection import aggregate_files

        aggregate_files(files=list(sm.input.files), out=sm.output[0], tables_dir=tables,
                        paper=sm.params.paper)
    else:
        raise ValueError(f"study_aggregate.py does not know rule {rule!r}")
