"""What one mission's solves need, loaded once: the gravity model, the clearance and audit shapes,
and the mission's sites on the clearance shape.

Formulation "safe" (default): constraints and sites on ``data.clearance_shape`` (the finest model),
each paper site projected onto it with that shape's local normal.  Formulation "paper": constraints
and sites on the gravity mesh ``data.shape`` (the sites are its vertices).  Every audit measures on
``data.audit_shape``.  The gravity of the linearization is ``scp.gravity_source``; the audit replay
always flies on the exact polyhedron.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from hoplib.config import BodyParams, SCPSettings
from hoplib.models.body import Mission, Shape
from hoplib.scp import HopModels, HopProblem, Reference

__all__ = ["HopSetup", "load_models", "setup_for", "load_setup", "project_mission", "site_moves",
           "reference_from"]

PathLike = str | os.PathLike


@dataclasses.dataclass(frozen=True)
class HopSetup:
    """shape: the gravity mesh (km); models: gravity, clearance and audit shapes; mission: the sites
    the solves use (projected when the formulation is safe); coarse_mission: the same mission on
    the gravity mesh's vertices; gravity_desc: one line saying which gravity; formulation."""

    shape: Shape
    models: HopModels
    mission: Mission
    coarse_mission: Mission
    gravity_desc: str
    formulation: str

    def problem(self, tf_h: float, n_intervals: int, spacecraft: Any, omega_rad_s: float,
                seed: int | None) -> HopProblem:
        """The hop of this mission at ``tf_h`` hours (N = n_intervals)."""
        m = self.mission
        return HopProblem.build((m.origin.position, m.origin.normal, m.target.position, m.target.normal),
                                float(tf_h) * 3600.0, n_intervals, spacecraft, omega_rad_s, m.id, seed)


def project_mission(mission: Mission, shape: Shape, normal_radius_km: float) -> Mission:
    """The mission with both sites projected onto ``shape`` (:func:`hoplib.models.geometry.project_site`)."""
    from hoplib.models.geometry import project_site

    o = project_site(shape, mission.origin, normal_radius_km)
    t = project_site(shape, mission.target, normal_radius_km)
    # chord and ballistic baseline stay those of the paper's sites (Table III's d and Delta V_bal)
    return dataclasses.replace(mission, origin=o, target=t)


def site_moves(coarse: Mission, fine: Mission) -> list[dict]:
    """Per site: how far the projection moved it (m) and the angle between the normals (deg)."""
    out = []
    for a, b in ((coarse.origin, fine.origin), (coarse.target, fine.target)):
        cosang = float(np.clip(a.normal @ b.normal, -1.0, 1.0))
        out.append({"site": a.name, "moved_m": 1000.0 * float(np.linalg.norm(b.position - a.position)),
                    "normal_deg": float(np.degrees(np.arccos(cosang)))})
    return out


def load_models(paths: Mapping[str, PathLike | None], scp: SCPSettings, body: BodyParams,
                fallback: bool = False) -> tuple[Shape, HopModels, str]:
    """(gravity mesh, models, gravity description) from ``paths``: ``shape`` (gravity mesh),
    ``clearance`` and ``audit`` (plate models; default: ``shape``), ``grid`` (gravity grid Parquet or
    None; with ``fallback`` a missing grid falls back to exact gravity).  scp: its gravity source and
    formulation; body: its density kg/m^3.  The clearance shape is the gravity mesh itself in the paper
    formulation."""
    from hoplib.mission.inputs import load_gravity
    from hoplib.models.body import load_shape
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    shape = load_shape(paths["shape"])
    density = float(body.density_kg_m3)
    gravity, gdesc = load_gravity(str(scp.gravity_source), shape, density, paths.get("grid"), fallback)
    exact = gravity if gdesc.startswith("exact") else PolyhedralGravity(shape, density)
    audit = load_shape(paths["audit"]) if paths.get("audit") else shape
    if str(scp.formulation) == "paper" or not paths.get("clearance"):
        clearance = shape
    elif paths.get("audit") and os.path.samefile(paths["clearance"], paths["audit"]):
        clearance = audit
    else:
        clearance = load_shape(paths["clearance"])
    return shape, HopModels(gravity=gravity, clearance=clearance, audit=audit, replay_gravity=exact), gdesc


def setup_for(shape: Shape, models: HopModels, coarse: Mission, scp: SCPSettings,
              gravity_desc: str) -> HopSetup:
    """The :class:`HopSetup` of a mission whose sites lie on the gravity mesh ``shape``: projected onto
    the clearance shape in the safe formulation (local normals over ``scp.site_normal_radius_km``, km)."""
    formulation = str(scp.formulation)
    ms = coarse if models.clearance is shape else project_mission(
        coarse, models.clearance, float(scp.site_normal_radius_km))
    return HopSetup(shape, models, ms, coarse, gravity_desc, formulation)


def load_setup(paths: Mapping[str, PathLike | None], mission: Mapping[str, Any], scp: SCPSettings,
               body: BodyParams) -> HopSetup:
    """Everything for one mission of the workflow: ``paths`` as :func:`load_models`; mission: the
    workflow's mission slice (id, origin, target, sites_km km); scp, body: the SCP and body settings."""
    from hoplib.mission.inputs import mission_from_sites

    shape, models, gdesc = load_models(paths, scp, body)
    return setup_for(shape, models, mission_from_sites(shape, mission, body), scp, gdesc)


def reference_from(ws_r: np.ndarray, init: str, v: np.ndarray | None = None) -> Reference:
    """A first reference from warm-start positions (N+1,3) km."""
    return Reference(np.asarray(ws_r, float), v, None, init)
