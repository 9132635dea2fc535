"""The pipeline scripts' session: each script's log file, timing and failure report."""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
import time
from collections.abc import Iterator

__all__ = ["script_session"]

log = logging.getLogger("hoplib.campaign")


# ------------------------------------------------------------------------------------------ scripts
def _process_age_s() -> float:
    """Seconds since this process started (interpreter start-up, Snakemake preamble, imports)."""
    try:
        import psutil

        return time.time() - psutil.Process().create_time()
    except Exception:  # psutil missing or no permission
        return float("nan")


@contextlib.contextmanager
def script_session(log_path: str | os.PathLike | None, name: str) -> Iterator[dict]:
    """Route logging, stdout and stderr of a workflow script to ``log_path``; yield a timing dict.

    The dict holds ``startup_s`` (process start to this call: interpreter, Snakemake preamble, imports)
    and, after the block, ``body_s``; exceptions are logged with their traceback and re-raised.
    """
    timing = {"startup_s": _process_age_s()}
    t0 = time.perf_counter()
    fh = open(log_path, "a", buffering=1) if log_path else None  # noqa: SIM115
    root = logging.getLogger()
    handler = logging.StreamHandler(fh if fh else sys.stderr)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root.addHandler(handler)
    root.setLevel(logging.INFO)
    for noisy in ("numba", "matplotlib", "optuna"):
        logging.getLogger(noisy).setLevel(logging.WARNING)
    redirect = (contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh)) if fh else ()
    try:
        with contextlib.ExitStack() as stack:
            for r in redirect:
                stack.enter_context(r)
            log.info("%s: start (process start-up %.2f s, host %s, SLURM_JOB_ID=%s)", name,
                     timing["startup_s"], socket.gethostname(), os.environ.get("SLURM_JOB_ID", "none"))
            try:
                yield timing
            except BaseException:
                log.exception("%s: failed", name)
                raise
            timing["body_s"] = time.perf_counter() - t0
            log.info("%s: done in %.2f s", name, timing["body_s"])
    finally:
        root.removeHandler(handler)
        if fh:
            fh.close()
