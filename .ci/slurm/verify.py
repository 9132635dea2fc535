"""Checks after a Snakemake run with the SLURM executor (used by .ci/slurm_smoke.sh).

1. Every job ran inside a SLURM job, except the jobs of ``--allow-local`` rules
   (default: the target rule ``all``, which has no command): per rule, the
   executions found in the SLURM job logs (``.snakemake/slurm_logs``, kept with
   ``--slurm-keep-successful-logs``) equal the DAG's job count minus the local ones.
2. Every submitted SLURM job is known to slurmctld as COMPLETED with exit code 0:0
   (``scontrol show job``; the test cluster keeps finished jobs for MinJobAge).
3. Every rule log (``logs/**``) written by this run that records ``SLURM_JOB_ID``
   names one of the submitted jobs; once any log records it, all of them must.
4. The CSV tables of the SLURM run equal those of the reference (local) run,
   except ``--skip-tables`` (the wall-clock benchmark report): same files, columns
   and row order; text cells identical; numeric cells equal to ``--rtol``/``--atol``
   (defaults: exact).  Columns matching ``--ignore`` (wall-clock timings), and rows
   of long-format tables whose text cells match it, are left out.

Exit status 0 when all checks pass, 1 otherwise.  Prints a short summary.
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

# Columns that hold wall-clock measurements, which differ between any two runs.
# Matched against whole column names, case-insensitively.  Physical times such
# as tf_s (time of flight) are results and are compared.
DEFAULT_IGNORE = (
    r"(.*_)?(wall|wall_s|wall_time|elapsed|elapsed_s|runtime|runtime_s|solve_s|"
    r"total_s|cpu_s|seconds|duration|duration_s|timestamp|date|host|hostname)"
)

# Tables that consist of wall-clock measurements (the benchmark report) are not compared.
DEFAULT_SKIP = r"(benchmarks|overhead)\.csv"

SUBMIT_RE = re.compile(r"has been submitted with SLURM jobid (\d+) \(log: (.+?)\)\.?\s*$")
STATS_START_RE = re.compile(r"^Job stats:\s*$")
STATS_ROW_RE = re.compile(r"^(\S+)\s+(\d+)\s*$")
LOCALRULE_RE = re.compile(r"^\s*localrule (\S+):\s*$")
JOBID_IN_LOG_RE = re.compile(r"SLURM_JOB_ID\s*[=:]\s*(\w+)")


def parse_main_log(text: str) -> tuple[Counter, Counter, dict[str, Path]]:
    """Job counts per rule, local executions per rule, SLURM job id -> log path."""
    lines = text.splitlines()
    expected: Counter = Counter()
    for i, line in enumerate(lines):
        if STATS_START_RE.match(line):
            for row in lines[i + 3 :]:
                m = STATS_ROW_RE.match(row)
                if not m:
                    break
                if m.group(1) != "total":
                    expected[m.group(1)] += int(m.group(2))
            break
    local = Counter(m.group(1) for m in map(LOCALRULE_RE.match, lines) if m)
    submitted = {}
    for line in lines:
        m = SUBMIT_RE.search(line)
        if m:
            submitted[m.group(1)] = Path(m.group(2))
    return expected, local, submitted


def executions_in_slurm_log(path: Path) -> Counter:
    """Rule executions inside one SLURM job.

    The job-step executor runs each rule in an inner Snakemake process (through
    srun), which reports the rule as ``localrule <name>:``.
    """
    text = path.read_text(errors="replace")
    return Counter(m.group(1) for m in map(LOCALRULE_RE.match, text.splitlines()) if m)


def slurm_job_state(jobid: str) -> tuple[str, str]:
    out = subprocess.run(
        ["scontrol", "-o", "show", "job", jobid],
        capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL,
    )
    if out.returncode != 0:
        return "UNKNOWN", out.stderr.strip()
    fields = dict(kv.split("=", 1) for kv in out.stdout.split() if "=" in kv)
    return fields.get("JobState", "?"), fields.get("ExitCode", "?")


def compare_tables(ref_dir: Path, new_dir: Path, ignore: re.Pattern, rtol: float,
                   atol: float, skip: re.Pattern | None = None) -> tuple[list[str], int, int]:
    """Return (problems, number of tables, number of compared cells)."""
    problems: list[str] = []

    def names(d: Path) -> set[str]:
        found = {p.name for p in d.glob("*.csv")} if d.is_dir() else set()
        return {n for n in found if not (skip and skip.fullmatch(n))}

    ref, new = names(ref_dir), names(new_dir)
    if ref - new:
        problems.append(f"tables missing from the SLURM run: {sorted(ref - new)}")
    if new - ref:
        problems.append(f"tables only in the SLURM run: {sorted(new - ref)}")
    cells = 0
    for name in sorted(ref & new):
        a = pd.read_csv(ref_dir / name)
        b = pd.read_csv(new_dir / name)
        if list(a.columns) != list(b.columns):
            problems.append(f"{name}: columns differ: {list(a.columns)} vs {list(b.columns)}")
            continue
        if len(a) != len(b):
            problems.append(f"{name}: {len(a)} rows locally, {len(b)} under SLURM")
            continue
        # long-format tables (one figure per row): rows naming a timing are left out
        timing_row = np.zeros(len(a), bool)
        for col in a.columns:
            if not pd.api.types.is_numeric_dtype(a[col]):
                timing_row |= a[col].map(lambda v: bool(ignore.fullmatch(str(v)))).to_numpy(bool)
        a, b = a[~timing_row].reset_index(drop=True), b[~timing_row].reset_index(drop=True)
        for col in a.columns:
            if ignore.fullmatch(str(col)):
                continue
            x, y = a[col], b[col]
            cells += len(x)
            xn = pd.api.types.is_numeric_dtype(x)
            yn = pd.api.types.is_numeric_dtype(y)
            if xn and yn:
                for row, (u, v) in enumerate(zip(x.to_numpy(float), y.to_numpy(float), strict=True)):
                    if math.isnan(u) and math.isnan(v):
                        continue
                    if not math.isclose(u, v, rel_tol=rtol, abs_tol=atol):
                        problems.append(f"{name}: row {row} column {col}: {u} vs {v}")
                        break
            else:
                xs, ys = x.map(str).to_numpy(), y.map(str).to_numpy()  # NaN -> 'nan' on both sides
                for row, (u, v) in enumerate(zip(xs, ys, strict=True)):
                    if u != v:
                        problems.append(f"{name}: row {row} column {col}: {u} vs {v}")
                        break
    return problems, len(ref & new), cells


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", type=Path, required=True, help="workdir of the SLURM run")
    ap.add_argument("--reference", type=Path, required=True, help="tables of the local run")
    ap.add_argument("--results", type=Path, required=True, help="tables of the SLURM run")
    ap.add_argument("--main-log", type=Path, help="main Snakemake log [newest in .snakemake/log]")
    ap.add_argument("--ignore", default=DEFAULT_IGNORE, help="regex of columns not compared")
    ap.add_argument("--skip-tables", default=DEFAULT_SKIP, help="regex of table files not compared")
    ap.add_argument("--allow-local", default="all",
                    help="regex of rules allowed to run on the submitting host [all]")
    ap.add_argument("--rtol", type=float, default=0.0)
    ap.add_argument("--atol", type=float, default=0.0)
    args = ap.parse_args(argv)

    problems: list[str] = []
    main_log = args.main_log
    if main_log is None:
        logs = sorted((args.workdir / ".snakemake" / "log").glob("*.snakemake.log"))
        if not logs:
            print("verify: no Snakemake log found", file=sys.stderr)
            return 1
        main_log = logs[-1]
    expected, local, submitted = parse_main_log(main_log.read_text(errors="replace"))
    if not expected:
        problems.append(f"no 'Job stats' table in {main_log}")
    if not submitted:
        problems.append("no job was submitted to SLURM")

    # 1. executions inside SLURM jobs
    in_slurm: Counter = Counter()
    for jobid, path in submitted.items():
        if not path.is_file():
            problems.append(f"SLURM job {jobid}: log {path} missing")
            continue
        ran = executions_in_slurm_log(path)
        if not ran:
            problems.append(f"SLURM job {jobid}: no rule execution in {path}")
        in_slurm += ran
    allow_local = re.compile(args.allow_local)
    for rule in sorted(local):
        if not allow_local.fullmatch(rule):
            problems.append(f"rule {rule}: {local[rule]} job(s) ran on the submitting host, "
                            "not under SLURM")
    for rule in sorted(set(expected) | set(in_slurm) | set(local)):
        want = expected[rule] - local[rule]
        if in_slurm[rule] != want:
            problems.append(
                f"rule {rule}: {expected[rule]} jobs in the DAG, {local[rule]} local, "
                f"{in_slurm[rule]} executed inside SLURM jobs (expected {want})"
            )

    # 2. SLURM's own record
    for jobid in sorted(submitted, key=int):
        state, code = slurm_job_state(jobid)
        if state != "COMPLETED" or code != "0:0":
            problems.append(f"SLURM job {jobid}: state {state}, exit code {code}")

    # 3. rule logs that record SLURM_JOB_ID
    logdir = args.workdir / "logs"
    with_id = 0
    without_id: list[str] = []
    if logdir.is_dir():
        for f in sorted(p for p in logdir.rglob("*") if p.is_file()):
            ids = set(JOBID_IN_LOG_RE.findall(f.read_text(errors="replace")))
            if not ids:
                without_id.append(str(f.relative_to(args.workdir)))
                continue
            with_id += 1
            stray = ids - set(submitted)
            if stray:
                problems.append(f"{f.relative_to(args.workdir)}: SLURM_JOB_ID {sorted(stray)} "
                                "is not a job of this run")

    if with_id and without_id:
        problems.append(f"rule logs without SLURM_JOB_ID (while {with_id} record it): "
                        + ", ".join(without_id[:5]) + (" ..." if len(without_id) > 5 else ""))

    # 4. tables
    table_problems, ntables, ncells = compare_tables(
        args.reference, args.results, re.compile(args.ignore, re.IGNORECASE), args.rtol, args.atol,
        re.compile(args.skip_tables) if args.skip_tables else None,
    )
    problems += table_problems
    if ntables == 0:
        problems.append("no table compared")

    n_jobs = sum(expected.values())
    print(f"verify: DAG jobs {n_jobs} ({dict(sorted(expected.items()))}), "
          f"local {sum(local.values())}, inside SLURM {sum(in_slurm.values())}")
    print(f"verify: SLURM jobs submitted {len(submitted)} (ids {','.join(sorted(submitted, key=int))})")
    print(f"verify: rule logs recording SLURM_JOB_ID {with_id}, without {len(without_id)}")
    print(f"verify: tables compared {ntables}, cells {ncells} "
          f"(tables skipped /{args.skip_tables}/, columns skipped /{args.ignore}/)")
    for p in problems:
        print(f"verify: FAIL {p}", file=sys.stderr)
    print("verify: " + ("FAIL" if problems else "OK"))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
