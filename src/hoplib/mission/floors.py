"""What a solve must hold to count as found: the audit's floors from the config ``scp`` section (one home of
d_safe - audit margin outside the SCP's own audit).  Lengths km."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

__all__ = ["AuditFloors"]


@dataclasses.dataclass(frozen=True)
class AuditFloors:
    """What a hop must hold to count: cruise_km, the audit's dense flown cruise clearance floor (d_safe -
    audit margin, km), and replay_tol_km, the open-loop replay's miss tolerance on exact gravity, km."""

    cruise_km: float
    replay_tol_km: float

    @classmethod
    def from_scp(cls, scp: Mapping[str, Any]) -> AuditFloors:
        """The floors of a validated config ``scp`` section."""
        return cls(float(scp["d_safe_km"]) - float(scp["audit_margin_km"]), float(scp["replay_tol_km"]))

    def found(self, converged: bool, cruise_km: float, replay_miss_km: float) -> bool:
        """Converged, clear of the cruise floor and within the replay tolerance."""
        return bool(converged and cruise_km >= self.cruise_km and replay_miss_km <= self.replay_tol_km)
