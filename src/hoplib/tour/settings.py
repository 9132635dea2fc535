"""The tour planner's settings (config ``tour``): frozen, built from the validated section (the schema holds
every default)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from hoplib.config import settings_from_config

__all__ = ["TourOptions"]


@dataclasses.dataclass(frozen=True)
class TourOptions:
    """Config ``tour``: start (site name), sites (names; None: every configured site), k (orders
    re-optimized), reference_orders (site-name lists also re-optimized), time_budget_h (h; None: each leg
    takes its utopia t_f), seed, init ("bo" | "line": warm start of a hop computed on the fly), tf_grid_h (h;
    None: the campaign's grid), warm_start ("per_tf" | "selected"), bound (of the order search)."""

    start: str
    sites: Any
    k: int
    reference_orders: Any
    time_budget_h: float | None
    seed: int
    init: str
    tf_grid_h: Any
    warm_start: str
    bound: str

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> TourOptions:
        return settings_from_config(cls, section, "tour")
