# Local runs: snakemake --profile workflow/profiles/default (the Makefile passes it; with the Snakefile at the
# repository root Snakemake does not pick this folder up by itself).
cores: 2
scheduler: greedy              # jobs are independent per (mission, seed): the ILP scheduler buys nothing here
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
latency-wait: 5
keep-going: false
default-resources:
  mem_mb: 1000
  runtime: 30
