# SLURM runs: snakemake --profile workflow/profiles/slurm
# Every job is self-contained (reads its inputs from the shared results/ and resources/ folders, writes its
# outputs atomically), so jobs may run on any node.  HOPLIB_DATA_DIR must be visible on the compute nodes
# (sbatch exports the submitting environment by default), or the shape model is downloaded from the PDS.
executor: slurm
jobs: 100              # SLURM jobs in flight at once
cores: 16              # only sizes rules declared with `threads: workflow.cores` (gravity_grid); not a cluster limit
# Job status through squeue: sacct needs slurmdbd accounting (and hangs on clusters without it); squeue sees a
# finished job for MinJobAge seconds (300 by default).  First status check 5 s after submission (default 40).
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 5
latency-wait: 60
retries: 1
rerun-incomplete: true
show-failed-logs: true
# Site settings: uncomment (or pass --default-resources slurm_account=... slurm_partition=...).  Without them
# the plugin guesses the account from sacct and uses the cluster's default partition.
default-resources:
  # slurm_account: my_project
  # slurm_partition: compute
  mem_mb: 2000
  runtime: 60          # minutes
  cpus_per_task: 1
set-threads:
  gravity_grid: 16
set-resources:
  gravity_grid:
    cpus_per_task: 16
    runtime: 240
# One SLURM job per group instead of one per rule: every job costs 5-9 s of Snakemake start-up plus the
# scheduler's round trip, so the short steps ride along with their neighbours.  A group job holds the
# connected jobs of its group: `body` = data provisioning + gravity grid; `report` = catalog + tables.
# The warm start -> t_f sweep -> selection chains of one mission (all its seeds) are already one job (rule
# optimize); group `chain` with group-components packs that many missions into one SLURM job (raise it for
# many short missions).
groups:
  - provision_data=body
  - gravity_grid=body
  - optimize=chain
  - catalog=report
  - tables=report
group-components:
  - chain=1
