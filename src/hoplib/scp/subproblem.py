"""Assembly of the constraint families into one conic problem, solved by Clarabel, QOCO or the hop
interior-point method of :mod:`hoplib.scp.ipm` (``scp.conic_solver``); the cvxpy oracle of the same
problem (tests)."""

from __future__ import annotations

import dataclasses
import math

import clarabel
import numpy as np
import scipy.sparse as sp

from hoplib.scp.families import Block, Family, Layout
from hoplib.scp.linearize import SubproblemData

__all__ = ["Assembled", "CLARABEL_STATUS", "assemble", "solve_clarabel", "solve_qoco", "solve_hopipm",
           "solve_conic", "CONIC_SOLVERS", "cone_rows", "QOCO_DEFAULTS", "solve_cvxpy", "cone_violation",
           "STATUS_OK"]

_CONE_ORDER = {"zero": 0, "nonneg": 1, "soc": 2}
STATUS_OK = ("optimal", "optimal_inaccurate")
CLARABEL_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "max_iterations",
    "MaxTime": "max_time",
    "NumericalError": "numerical_error",
    "InsufficientProgress": "insufficient_progress",
}
# QOCO 0.1 has no infeasibility certificate: an infeasible subproblem ends as max_iterations or
# numerical_error (both outside STATUS_OK, so the SCP loop treats it as the failed solve it is)
_QOCO_STATUS = {
    "QOCO_SOLVED": "optimal",
    "QOCO_SOLVED_INACCURATE": "optimal_inaccurate",
    "QOCO_MAX_ITER": "max_iterations",
    "QOCO_NUMERICAL_ERROR": "numerical_error",
    "QOCO_UNSOLVED": "unsolved",
}
# QOCO's stopping tolerances set to Clarabel's defaults: gap and feasibility 1e-8 absolute and
# relative (QOCO's own default 1e-7), "inaccurate" at 5e-5 (Clarabel's reduced_tol_gap_*; QOCO 1e-5);
# QOCO's other defaults kept (200 iterations as Clarabel, no Ruiz equilibration: QOCO 0.1.6's
# ruiz_iters > 0 returns NaN on these problems, whose G has zero rows, the constant heads of the
# trust-region cones)
QOCO_DEFAULTS = {"abstol": 1e-8, "reltol": 1e-8, "abstol_inacc": 5e-5, "reltol_inacc": 5e-5}


@dataclasses.dataclass
class Assembled:
    """A x + s = b, s in cones; ``spans``: family name -> (first row, row count, cone kind)."""

    A: sp.csc_matrix
    b: np.ndarray
    cones: list
    spans: dict[str, tuple[int, int, str]]


def layout_of(d: SubproblemData) -> Layout:
    """Variable layout for N intervals and the data's clearance points."""
    return Layout(d.n, len(d.clear_n))


def assemble(fams: list[Family], lay: Layout, d: SubproblemData) -> Assembled:
    """Stack the families' blocks (zero cone rows, then nonnegative, then second-order cones;
    family order kept within each kind)."""
    blocks: list[tuple[Family, Block]] = [(f, f.emit(lay, d)) for f in fams]
    blocks.sort(key=lambda fb: _CONE_ORDER[fb[1].cone])
    rows, cols, vals, bs = [], [], [], []
    spans: dict[str, tuple[int, int, str]] = {}
    counts = {"zero": 0, "nonneg": 0}
    n_soc = 0
    row = 0
    for fam, blk in blocks:
        for r, c, v in zip(blk.rows, blk.cols, blk.vals, strict=True):
            rows.append(r + row)
            cols.append(c)
            vals.append(v)
        bs.append(blk.rhs_vector)
        spans[fam.name] = (row, blk.n_rows, blk.cone)
        if blk.cone == "soc":
            n_soc += blk.n_soc
        else:
            counts[blk.cone] += blk.n_rows
        row += blk.n_rows
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(row, lay.size))
    cones = [clarabel.ZeroConeT(counts["zero"]), clarabel.NonnegativeConeT(counts["nonneg"])]
    cones += [clarabel.SecondOrderConeT(4)] * n_soc
    return Assembled(A, np.concatenate(bs), cones, spans)


def solve_clarabel(fams: list[Family], d: SubproblemData, w: tuple[float, float],
                   solver_opts: dict | None = None) -> tuple[str, float, dict | None]:
    """Assemble and solve with Clarabel.  w = (W_v, W_p).  Returns (status, solver seconds,
    solution dict (r, v, u, sigma, z, nu, s, t scaled; objective) or None)."""
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    q = lay.objective(*w)
    st = clarabel.DefaultSettings()
    st.verbose = False
    for k, val in (solver_opts or {}).items():
        setattr(st, k, val)
    try:
        solver = clarabel.DefaultSolver(sp.csc_matrix((lay.size, lay.size)), q, asm.A, asm.b, asm.cones, st)
        res = solver.solve()
    except Exception as exc:  # noqa: BLE001 - a failed solve is recorded, never raised
        return f"solver_error: {exc}"[:200], float("nan"), None
    status = CLARABEL_STATUS.get(str(res.status), str(res.status))
    x = np.asarray(res.x, float)
    if x.size != lay.size or not np.all(np.isfinite(x)):
        return status, float(res.solve_time), None
    out = {k: v.copy() for k, v in lay.split(x).items()}
    out["objective"] = float(q @ x)
    out["x"] = x
    return status, float(res.solve_time), out


def solve_qoco(fams: list[Family], d: SubproblemData, w: tuple[float, float],
               solver_opts: dict | None = None) -> tuple[str, float, dict | None]:
    """Assemble and solve with QOCO, as :func:`solve_clarabel` (same return, same status words).

    Clarabel's A x + s = b, s in (zero^m0, nonneg^l, SOC(4)^k) is QOCO's A_eq x = b_eq (the zero
    rows) and G x <=_C h (the remaining rows, nonnegative then second-order).  solver_opts: QOCO
    settings over :data:`QOCO_DEFAULTS` (an unknown name raises AttributeError, as Clarabel's do;
    QOCO itself would ignore it).  Solver seconds: QOCO's set-up plus solve time."""
    import qoco
    from qoco.qoco_ext import QOCOSettings

    unknown = sorted(set(solver_opts or {}) - {k for k in vars(QOCOSettings) if not k.startswith("_")})
    if unknown:
        raise AttributeError(f"QOCO has no settings {unknown}")
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    q = lay.objective(*w)
    rows = {kind: sum(n for _, n, k in asm.spans.values() if k == kind) for kind in _CONE_ORDER}
    n_eq, n_l, n_soc = rows["zero"], rows["nonneg"], rows["soc"] // 4
    A = asm.A.tocsr()
    A_eq, b_eq = (sp.csc_matrix(A[:n_eq]), asm.b[:n_eq]) if n_eq else (None, None)
    G = sp.csc_matrix(A[n_eq:])
    opts = {**QOCO_DEFAULTS, "verbose": 0, **(solver_opts or {})}
    try:
        solver = qoco.QOCO()
        solver.setup(lay.size, G.shape[0], n_eq, None, q, A_eq, b_eq, G, asm.b[n_eq:], n_l, n_soc,
                     np.full(n_soc, 4, dtype=np.int32), **opts)
        res = solver.solve()
    except Exception as exc:  # noqa: BLE001 - a failed solve is recorded, never raised
        return f"solver_error: {exc}"[:200], float("nan"), None
    status = _QOCO_STATUS.get(str(res.status), str(res.status))
    seconds = float(res.setup_time_sec) + float(res.solve_time_sec)
    x = np.asarray(res.x, float)
    if x.size != lay.size or not np.all(np.isfinite(x)):
        return status, seconds, None
    out = {k: v.copy() for k, v in lay.split(x).items()}
    out["objective"] = float(q @ x)
    out["x"] = x
    return status, seconds, out


def cone_rows(asm: Assembled) -> tuple[int, int, int]:
    """(zero rows, nonnegative rows, SOC(4) cones) of an assembled problem."""
    rows = {kind: sum(n for _, n, k in asm.spans.values() if k == kind) for kind in _CONE_ORDER}
    return rows["zero"], rows["nonneg"], rows["soc"] // 4


def solve_hopipm(fams: list[Family], d: SubproblemData, w: tuple[float, float],
                 solver_opts: dict | None = None) -> tuple[str, float, dict | None]:
    """Assemble and solve with the hop interior-point method (:func:`hoplib.scp.ipm.solve_socp`), as
    :func:`solve_clarabel` (same return, same status words).

    solver_opts: fields of :class:`hoplib.scp.ipm.IPMSettings` (an unknown name raises
    AttributeError), and ``fallback`` (default True): when the method does not end "optimal",
    Clarabel (defaults) solves the same subproblem again and its answer is returned, marked
    ``solver_fallback`` True in the solution dict (False otherwise).  The dict also holds
    ``ipm_status`` and ``ipm_iterations`` (the method's own), ``dual`` (z of A'z + q = 0, unscaled).
    Solver seconds: the method's set-up plus solve time (plus Clarabel's on a fallback)."""
    from hoplib.scp.ipm import IPMSettings, solve_socp

    opts = dict(solver_opts or {})
    fallback = bool(opts.pop("fallback", True))
    known = {f.name for f in dataclasses.fields(IPMSettings)}
    unknown = sorted(set(opts) - known)
    if unknown:
        raise AttributeError(f"hopipm has no settings {unknown}")
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    q = lay.objective(*w)
    m0, n_l, n_soc = cone_rows(asm)
    try:
        res = solve_socp(asm.A, asm.b, q, (m0, n_l, n_soc), lay, d.m, IPMSettings(**opts))
    except Exception as exc:  # noqa: BLE001 - a failed solve is recorded, never raised
        res = None
        status, seconds = f"solver_error: {exc}"[:200], float("nan")
    else:
        status, seconds = res.status, res.seconds
    if status != "optimal" and fallback:
        c_status, c_s, out = solve_clarabel(fams, d, w)
        if out is not None:
            out.update(solver_fallback=True, ipm_status=status,
                       ipm_iterations=res.iterations if res is not None else 0)
        return c_status, (seconds if math.isfinite(seconds) else 0.0) + c_s, out
    if res is None or not np.all(np.isfinite(res.x)):
        return status, seconds, None
    out = {k: v.copy() for k, v in lay.split(res.x).items()}
    out.update(objective=float(q @ res.x), x=res.x, dual=res.z, solver_fallback=False, ipm_status=status,
               ipm_iterations=res.iterations)
    return status, seconds, out


CONIC_SOLVERS = {"clarabel": solve_clarabel, "qoco": solve_qoco, "hopipm": solve_hopipm}


def solve_conic(name: str, fams: list[Family], d: SubproblemData, w: tuple[float, float],
                solver_opts: dict | None = None) -> tuple[str, float, dict | None]:
    """Solve with the conic solver ``name`` (a key of :data:`CONIC_SOLVERS`), as :func:`solve_clarabel`."""
    try:
        solve = CONIC_SOLVERS[name]
    except KeyError:
        raise ValueError(f"conic solver must be one of {tuple(CONIC_SOLVERS)}, got {name!r}") from None
    return solve(fams, d, w, solver_opts)


def cvxpy_variables(lay: Layout) -> dict:
    """cvxpy variables named and shaped as :meth:`Layout.split`."""
    import cvxpy as cp

    n1 = lay.n + 1
    return {"r": cp.Variable((n1, 3), name="r"), "v": cp.Variable((n1, 3), name="v"),
            "u": cp.Variable((n1, 3), name="u"), "sigma": cp.Variable(n1, name="sigma"),
            "z": cp.Variable(n1, name="z"), "nu": cp.Variable((lay.n, 6), name="nu"),
            "s": cp.Variable(lay.p, name="s"), "t": cp.Variable((lay.n, 6), name="t")}


def solve_cvxpy(fams: list[Family], d: SubproblemData, w: tuple[float, float]) -> tuple[str, dict | None]:
    """The oracle: the same families written in cvxpy, solved by Clarabel through cvxpy."""
    import cvxpy as cp

    lay = layout_of(d)
    V = cvxpy_variables(lay)
    cons = [c for f in fams for c in f.cvxpy(V, d)]
    obj = -V["z"][lay.n] + w[0] * cp.sum(V["t"]) + w[1] * cp.sum(V["s"])
    prob = cp.Problem(cp.Minimize(obj), cons)
    prob.solve(solver=cp.CLARABEL)
    if V["r"].value is None:
        return str(prob.status), None
    out = {k: np.asarray(v.value, float) for k, v in V.items()}
    out["objective"] = float(prob.value)
    return str(prob.status), out


def cone_violation(b: np.ndarray, cone: str) -> float:
    """Total violation of s = b - A x in its cone: zero sum|s|, nonneg sum max(0, -s), soc (4-row
    cones) sum max(0, ||s[1:]|| - s[0])."""
    if cone == "zero":
        return float(np.abs(b).sum())
    if cone == "nonneg":
        return float(np.maximum(0.0, -b).sum())
    s = b.reshape(-1, 4)
    return float(np.maximum(0.0, np.linalg.norm(s[:, 1:], axis=1) - s[:, 0]).sum())


def assembled_violations(fams: list[Family], d: SubproblemData, x: np.ndarray) -> dict[str, float]:
    """Per family: the total cone violation of the Clarabel rows at the point x (scaled vector)."""
    lay = layout_of(d)
    asm = assemble(fams, lay, d)
    s = asm.b - asm.A @ x
    return {name: cone_violation(s[r0:r0 + n], cone) for name, (r0, n, cone) in asm.spans.items()}


def cvxpy_violations(fams: list[Family], d: SubproblemData, x: np.ndarray) -> dict[str, float]:
    """Per family: the total violation of its cvxpy twin at the same point (variables set from x)."""
    lay = layout_of(d)
    V = cvxpy_variables(lay)
    for k, val in lay.split(x).items():
        V[k].value = val
    return {f.name: float(sum(np.sum(c.violation()) for c in f.cvxpy(V, d))) for f in fams}


