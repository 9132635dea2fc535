"""What a study job shares: its input files and settings (:class:`StudyJob`), and the loaders of its
shape, gravity and mission.  Units: km, s, kg; rad/s; kg/m^3."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hoplib.config import BodyParams, SCPSettings, Spacecraft

__all__ = ["StudyJob", "load_inputs", "mission_of"]


@dataclass(frozen=True)
class StudyJob:
    """What a study job shares: the shape model file, the gravity grid file (None: exact gravity), the
    spacecraft, body and SCP settings (config ``spacecraft`` / ``body`` / ``scp``: kg, kN, s; rad/s,
    kg/m^3; km) and, for a per-mission job, the workflow mission slice ``{id, origin, target, sites_km}``
    (a record of the mission; None otherwise)."""

    shape_path: str | os.PathLike
    grid_path: str | os.PathLike | None
    spacecraft: Spacecraft
    body: BodyParams
    scp: SCPSettings
    mission: Mapping[str, Any] | None = None
    clearance_path: str | os.PathLike | None = None
    audit_path: str | os.PathLike | None = None

    @classmethod
    def from_rule(cls, sm: Any) -> StudyJob:
        """The job of a per-mission study rule from its Snakemake object: inputs ``shape``,
        ``clearance``, ``audit`` (and the gravity grid when listed), params ``spacecraft``, ``body``,
        ``scp`` (validated config sections, made settings here: an unknown or missing key raises
        ConfigError), ``mission``."""
        return cls(
            shape_path=sm.input.shape,
            grid_path=next((f for f in sm.input if str(f).endswith("gravity_grid.parquet")), None),
            spacecraft=Spacecraft.from_config(sm.params.spacecraft),
            body=BodyParams.from_config(sm.params.body), scp=SCPSettings.from_config(sm.params.scp),
            mission=sm.params.mission, clearance_path=sm.input.clearance, audit_path=sm.input.audit,
        )

    def setup(self) -> Any:
        """The :class:`hoplib.mission.setup.HopSetup` of the job's mission: gravity, the clearance and audit
        shapes, and the sites the solves use."""
        from hoplib.mission.setup import load_setup

        if self.mission is None:
            raise ValueError("this study job has no mission slice")
        paths = {"shape": self.shape_path, "clearance": self.clearance_path, "audit": self.audit_path,
                 "grid": self.grid_path}
        return load_setup(paths, dict(self.mission), self.scp, self.body)

    @property
    def omega_rad_s(self) -> float:
        """Rotation rate of the body, rad/s."""
        return float(self.body.omega_rad_s)

    def load(self, gravity_source: str | None = None) -> tuple[Any, Any, Any]:
        """(shape, gravity, exact gravity) of the job (:func:`hoplib.mission.inputs.load_inputs`); the gravity
        source defaults to the SCP's (``scp.gravity_source``)."""
        src = self.scp.gravity_source if gravity_source is None else gravity_source
        return load_inputs(self.shape_path, self.grid_path, self.body.density_kg_m3, src)

    def mission_of(self, shape: Any) -> Any:
        """The job's :class:`hoplib.models.body.Mission` on ``shape``."""
        if self.mission is None:
            raise ValueError("this study job has no mission slice")
        return mission_of(shape, dict(self.mission), self.body)


def load_inputs(shape_path, grid_path, density_kg_m3: float, gravity_source: str = "grid"):
    """(shape, gravity, exact gravity) for a study job (:func:`hoplib.mission.inputs.load_inputs`; km,
    km/s^2)."""
    from hoplib.mission.inputs import load_inputs as _load

    return _load(shape_path, grid_path, density_kg_m3, gravity_source)


def mission_of(shape, mission_slice: Mapping[str, Any], body: BodyParams):
    """:class:`hoplib.models.body.Mission` of a workflow mission slice {id, origin, target, sites_km km}
    and the body's settings."""
    from hoplib.mission.inputs import mission_from_sites

    return mission_from_sites(shape, mission_slice, body)
