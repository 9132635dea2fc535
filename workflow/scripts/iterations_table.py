"""Rule iterations_table: the SCP iterations per solve of every study and formulation, beside the paper's."""

from hoplib.report.iterations import write_iteration_table
from hoplib.steps.session import script_session

sm = snakemake  # noqa: F821  (injected by Snakemake)
with script_session(sm.log[0], "iterations_table"):
    keys = ("sweeps", "paper_sweeps", "perturbation", "portfolio", "corridor_sweeps")
    write_iteration_table(
        inputs={k: sm.input[k] for k in keys if k in sm.input.keys()},
        paper=sm.params.paper["catalog"],
        max_iterations=sm.params.max_iterations,
        out=sm.output.md,
    )
