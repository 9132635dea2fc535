"""The audit's floors from the config ``scp`` section (one home of d_safe - audit margin outside the SCP's
own audit), and whether a solve counts as found: converged and passed by its audit (:func:`found`).
Lengths km."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from hoplib.config import SCPSettings

__all__ = ["AuditFloors", "found"]


@dataclasses.dataclass(frozen=True)
class AuditFloors:
    """What a hop must hold to count: cruise_km, the audit's dense flown cruise clearance floor (d_safe -
    audit margin, km), and replay_tol_km, the open-loop replay's miss tolerance on exact gravity, km."""

    cruise_km: float
    replay_tol_km: float

    @classmethod
    def from_scp(cls, scp: SCPSettings) -> AuditFloors:
        """The floors of the SCP settings (config ``scp``)."""
        return cls(float(scp.d_safe_km) - float(scp.audit_margin_km), float(scp.replay_tol_km))



def found(converged: bool, audit: Mapping[str, Any] | None) -> bool:
    """Whether a solve counts as found: converged and passed by its audit (``audit_ok`` of the audit record,
    :meth:`hoplib.scp.audit.Audit.record`: cruise clearance of the nominal and flown paths, glide-region
    depth, replay position and velocity miss on exact gravity).  No audit record: not found."""
    return bool(converged and audit is not None and bool(audit.get("audit_ok", False)))
