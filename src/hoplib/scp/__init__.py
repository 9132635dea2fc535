"""Sequential convex programming for one powered hop (paper Sec. II-B, III-B).

Layers, each in its own module:

* :mod:`~hoplib.scp.problem` — the frozen hop (:class:`HopProblem`, scaling derived once), its first
  :class:`Reference` and the :class:`HopModels` (gravity, clearance shape, audit shape);
* :mod:`~hoplib.scp.settings` — the resolved :class:`Formulation` ("safe" or the paper's);
* :mod:`~hoplib.scp.discretize` — exact first-order-hold transition and interior maps;
* :mod:`~hoplib.scp.linearize` — the subproblem data about a reference (gravity and clearance models);
* :mod:`~hoplib.scp.families` — the constraint families, each an emitter of Clarabel rows with a cvxpy
  twin; :mod:`~hoplib.scp.subproblem` — their assembly, the conic solve (Clarabel, or QOCO by
  ``scp.conic_solver``) and the cvxpy oracle;
* :mod:`~hoplib.scp.ipm` — the hop interior-point method (``scp.conic_solver: hopipm``), its loop apart
  from the numba kernels of :mod:`~hoplib.scp.ipm_cones` (Nesterov–Todd scaling), :mod:`~hoplib.scp.ipm_kkt`
  (the Newton system in the hop's stage order) and :mod:`~hoplib.scp.ipm_ldl` (its sparse LDL);
* :mod:`~hoplib.scp.loop` — the SCP state, one ``step`` per iteration, the convergence and trust rules
  (``scp.trust_rule``: the contraction rule, or the SCvx ratio test on an exact-penalty merit);
* :mod:`~hoplib.scp.audit` — the dense clearance audit, the glide-cone check and the exact-gravity replay;
* :mod:`~hoplib.scp.stop` — why a solve that ran out of iterations stopped (its named status).

Convex subproblem (scaled units, see :mod:`~hoplib.scp.problem`): variables r, v, u, sigma, z =
ln(m/m_wet) per node, virtual control nu per interval, clearance slack s per clearance point;
dynamics x_{k+1} = Phi_k x_k + Gm_k u_k + Gp_k u_{k+1} + c_k + nu_k (rotating frame, gravity
linearized at the interval's reference midpoint plus the reference's gravity variation along the
interval, integrated exactly under FOH thrust); z_{k+1} = z_k - dt (sigma_k + sigma_{k+1})/(2 v_ex);
||u_k|| <= sigma_k <= T_max e^{-zbar_k}(1 - (z_k - zbar_k)); boundary conditions; pointing at both
ends; glide-slope cones near the sites; clearance half-spaces; trust region; objective
-z_N + W_v ||nu||_1 + W_p sum s.  All public quantities are in km, s, kg; thrust in kN.
"""

from hoplib.scp.audit import Audit, audit_hop
from hoplib.scp.discretize import expm_batch, foh_discretize, foh_interior, hermite_midpoints
from hoplib.scp.families import FAMILY_NAMES, Family, Layout, families
from hoplib.scp.linearize import SubproblemData, build_data
from hoplib.scp.loop import (
    HopSolver,
    SCPState,
    dynamics_defect,
    node_move,
    passes_tests,
    solve_hop,
    trust_update,
)
from hoplib.scp.problem import HopModels, HopProblem, Reference
from hoplib.scp.settings import FORMULATIONS, Formulation
from hoplib.scp.solution import HopSolution
from hoplib.scp.stop import SOLVE_STATUSES, STOP_STATUSES, stop_status
from hoplib.scp.subproblem import (
    CONIC_SOLVERS,
    assemble,
    solve_clarabel,
    solve_conic,
    solve_cvxpy,
    solve_qoco,
)

__all__ = [
    "Audit", "audit_hop", "expm_batch", "foh_discretize", "foh_interior", "hermite_midpoints",
    "FAMILY_NAMES", "Family", "Layout", "families", "SubproblemData", "build_data", "HopSolver",
    "SCPState", "dynamics_defect", "node_move", "passes_tests", "solve_hop", "trust_update",
    "HopModels", "HopProblem", "Reference", "FORMULATIONS", "Formulation", "HopSolution",
    "CONIC_SOLVERS", "assemble", "solve_clarabel", "solve_conic", "solve_cvxpy", "solve_qoco",
    "SOLVE_STATUSES", "STOP_STATUSES", "stop_status",
]
