"""The SCP formulation resolved from the settings: the paper's, or the safe one (default).

``scp.formulation: paper`` reproduces the published method: clearance half-spaces of the nearest
facet of the gravity mesh at the nodes only, the position test ||dR||_F / N, one polish pass kept
unconditionally, no audit gate.  ``safe``: clearance from the clearance shape (the finest model) by
the clearance gradient at the nodes and at ``interior_points`` FOH points inside every interval,
the position test on the largest node move, a trust radius that contracts when the node move stops
shrinking (``contraction_start``), and "converged" only when the dense audit on the audit
shape and the open-loop replay on exact gravity pass (:mod:`hoplib.scp.audit`); a polish pass is
kept only if it passes the same tests.  ``trust_rule: scvx`` replaces the safe formulation's
defect-and-contraction trust rule by the SCvx ratio test on an exact-penalty merit
(:func:`hoplib.scp.loop.ratio_update`); ``keep_active_points`` keeps an adaptive clearance point in
the set once it has been near binding.  ``conic_solver`` names the solver of the subproblems
(:data:`hoplib.scp.subproblem.CONIC_SOLVERS`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from hoplib.config import SCPSettings
from hoplib.scp.problem import config_value
from hoplib.scp.subproblem import CONIC_SOLVERS

__all__ = ["Formulation", "FORMULATIONS", "TRUST_RULES", "GLIDE_MEMBERSHIP"]

FORMULATIONS = ("safe", "paper")
TRUST_RULES = ("contraction", "scvx")
GLIDE_MEMBERSHIP = ("position", "entered", "frozen", "reach", "band")


def _get(obj: Any, name: str) -> Any:
    return config_value(obj, name, "scp settings", KeyError)


def _conic_solver(name: Any) -> str:
    """``scp.conic_solver`` checked against the solvers of :mod:`hoplib.scp.subproblem`."""
    if name not in CONIC_SOLVERS:
        raise ValueError(f"scp.conic_solver must be one of {tuple(CONIC_SOLVERS)}, got {name!r}")
    return str(name)


def _trust_rule(name: Any) -> str:
    """``scp.trust_rule`` checked against :data:`TRUST_RULES`."""
    if name not in TRUST_RULES:
        raise ValueError(f"scp.trust_rule must be one of {TRUST_RULES}, got {name!r}")
    return str(name)


def _rho(values: Any) -> tuple[float, float, float]:
    """``scp.scvx_rho`` as (rho0, rho1, rho2), checked rho0 <= rho1 <= rho2 < 1."""
    r0, r1, r2 = (float(v) for v in values)
    if not r0 <= r1 <= r2 < 1.0:
        raise ValueError(f"scp.scvx_rho must satisfy rho0 <= rho1 <= rho2 < 1, got {values!r}")
    return r0, r1, r2


def _choice(key: str, value: Any, allowed: tuple[str, ...]) -> str:
    """``scp.<key>`` checked against ``allowed``."""
    if value not in allowed:
        raise ValueError(f"scp.{key} must be one of {allowed}, got {value!r}")
    return str(value)


def _membership(name: Any) -> str:
    """``scp.glide_membership`` checked against :data:`GLIDE_MEMBERSHIP`."""
    if name not in GLIDE_MEMBERSHIP:
        raise ValueError(f"scp.glide_membership must be one of {GLIDE_MEMBERSHIP}, got {name!r}")
    return str(name)


@dataclasses.dataclass(frozen=True)
class Formulation:
    """Resolved SCP settings (lengths km, velocities km/s, angles as cosines)."""

    name: str
    d_safe_km: float
    glide_radius_km: float
    cos_alpha: float
    pointing_cos: float
    interior_points: int
    gravity_points: int
    adaptive_point: bool
    clearance_linearization: str
    position_test: str
    gate: bool
    contraction_start: int
    contraction_ratio: float
    contraction_factor: float
    polish_passes: int
    trust: tuple[float, float, float, float, float]  # init, min, max, shrink, grow
    tol: tuple[float, float, float]  # position km, virtual, slack km
    weights: tuple[float, float]  # W_v, W_p
    max_iterations: int
    audit_margin_km: float
    replay_tol_km: float
    replay_vtol_kms: float
    audit_samples: int
    replay_substeps: int
    conic_solver: str  # "clarabel" | "qoco"
    trust_rule: str = "contraction"  # "contraction" | "scvx" (always "contraction" for the paper formulation)
    scvx_rho: tuple[float, float, float] = (0.0, 0.25, 0.7)
    scvx_trust: tuple[float, float, float] = (0.5, 2.0, 0.001)  # shrink, grow, min radius km
    scvx_weights: tuple[float, float] = (0.01, 0.1)  # merit weights: dynamics defect, clearance km
    keep_active_points: bool = False
    glide_membership: str = "position"  # position | entered | frozen | reach | band: nodes with cones
    glide_reach_km: float = 0.8  # "reach": the largest trust radius km added to the glide radius
    glide_band_km: float = 0.05  # "band": a node in the set stays within glide radius + this km
    glide_band_start: int = 1  # "band": first iteration that holds the previous set (by position before)
    scvx_stop_rel: float = 0.0  # stationarity test: predicted merit decrease / |merit| (0: off)
    audit_glide_tol_km: float = 0.001  # audit: largest glide-cone violation of a node in a glide region
    tol_fuel_kg: float = 0.0  # fuel-stationarity test of the contraction rule, kg (0: off)
    tol_fuel_move_km: float = 0.03  # ... and the largest node move of such an iterate at most this, km
    contraction_release: str = "step"  # a capped subproblem that is infeasible: cap / factor | no cap
    contraction_progress_kg: float = 0.0  # a descent by more than this, kg, releases the cap (0: off)

    @classmethod
    def from_settings(cls, st: SCPSettings) -> Formulation:
        """From the ``scp`` section's :class:`hoplib.config.SCPSettings` (a config dict is refused: build
        the settings with ``SCPSettings.from_config(section)``, which validates it)."""
        if not isinstance(st, SCPSettings):
            raise TypeError(f"Formulation.from_settings takes hoplib.config.SCPSettings "
                            f"(SCPSettings.from_config(section)), not {type(st).__name__}")
        name = str(_get(st, "formulation"))
        if name not in FORMULATIONS:
            raise ValueError(f"scp.formulation must be one of {FORMULATIONS}, got {name!r}")
        paper = name == "paper"
        g = lambda k: _get(st, k)  # noqa: E731
        return cls(
            name=name, d_safe_km=float(g("d_safe_km")), glide_radius_km=float(g("glide_radius_km")),
            # rounded to 15 decimals as the subproblem cache of the first implementation did (cos 60 deg =
            # 0.5000000000000001 -> 0.5), so the paper formulation reproduces its numbers bit for bit
            cos_alpha=round(math.cos(math.radians(float(g("glide_slope_deg")))), 15),
            pointing_cos=float(g("pointing_cos")),
            interior_points=0 if paper else int(g("interior_points")),
            gravity_points=3 if paper else int(g("gravity_points")),
            adaptive_point=False if paper else bool(g("adaptive_point")),
            clearance_linearization="facet" if paper else "distance",
            position_test="rms_frobenius" if paper else "max_node", gate=not paper,
            contraction_start=0 if paper else int(g("contraction_start")),
            contraction_ratio=float(g("contraction_ratio")),
            contraction_factor=float(g("contraction_factor")),
            polish_passes=1 if paper else int(g("polish_passes")),
            trust=(float(g("trust_init_km")), float(g("trust_min_km")), float(g("trust_max_km")),
                   float(g("trust_shrink")), float(g("trust_grow"))),
            tol=(float(g("tol_position_km")), float(g("tol_virtual")), float(g("tol_slack_km"))),
            weights=(float(g("w_virtual")), float(g("w_slack"))), max_iterations=int(g("max_iterations")),
            audit_margin_km=float(g("audit_margin_km")), replay_tol_km=float(g("replay_tol_km")),
            replay_vtol_kms=float(g("replay_vtol_kms")), audit_samples=int(g("audit_samples")),
            replay_substeps=int(g("replay_substeps")), conic_solver=_conic_solver(g("conic_solver")),
            trust_rule="contraction" if paper else _trust_rule(g("trust_rule")),
            scvx_rho=_rho(g("scvx_rho")),
            scvx_trust=(float(g("scvx_shrink")), float(g("scvx_grow")), float(g("scvx_trust_min_km"))),
            scvx_weights=tuple(float(w) for w in g("scvx_merit_weights")),
            keep_active_points=False if paper else bool(g("keep_active_points")),
            scvx_stop_rel=float(g("scvx_stop_rel")),
            tol_fuel_kg=0.0 if paper else float(g("tol_fuel_kg") or 0.0),
            tol_fuel_move_km=float(g("tol_fuel_move_km")),
            contraction_release=_choice("contraction_release", g("contraction_release"), ("step", "full")),
            contraction_progress_kg=0.0 if paper else float(g("contraction_progress_kg") or 0.0),
            glide_membership=_membership(g("glide_membership")),
            audit_glide_tol_km=float(g("audit_glide_tol_km")), glide_reach_km=float(g("glide_reach_km")),
            glide_band_km=float(g("glide_band_km")), glide_band_start=int(g("glide_band_start")),
        )
