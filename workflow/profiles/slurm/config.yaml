# SLURM runs: snakemake --profile workflow/profiles/slurm
# Every job is self-contained (reads its inputs from the shared results/ and resources/ folders, writes its
# outputs atomically), so jobs may run on any node.  HOPLIB_DATA_DIR must be visible on the compute nodes
# (sbatch exports the submitting environment by default), or the shape model is downloaded from the PDS.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
show-failed-logs: true
default-resources:
  mem_mb: 2000
  runtime: 60
  cpus_per_task: 1
set-threads:
  gravity_grid: 16
set-resources:
  gravity_grid:
    cpus_per_task: 16
    runtime: 240
