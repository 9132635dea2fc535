"""Settings of the multi-start portfolio (config ``portfolio``) and of its corridor sweeps (config
``corridor_sweep``): frozen, built from a validated config section (the schema holds every default)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from hoplib.config import ConfigError, settings_from_config
from hoplib.multistart.rows import CANDIDATES

__all__ = ["SELECTIONS", "SCREEN_FINISH", "PortfolioSettings", "CorridorSweepSettings"]

SELECTIONS = ("selected_tf", "utopia")
SCREEN_FINISH = ("start", "coarse")


@dataclasses.dataclass(frozen=True)
class PortfolioSettings:
    """Config ``portfolio``: enabled, candidates (subset of :data:`hoplib.multistart.rows.CANDIDATES`),
    gp_minima (count), sobol_points (design size, a power of 2), sobol_minima (count), min_separation_km
    (control points, km), corridor_km (mid-arc clustering threshold, km), seeds (the seeds whose (mission,
    seed) runs the candidates; None = every seed; every seed's selected hop counts as its ``primary``
    candidate regardless), screen_intervals (None: every candidate solved at ``scp.n_intervals``; an
    integer N_c >= 2: every candidate screened at N_c first and only the best of each corridor not yet
    finished at that t_f solved at ``scp.n_intervals``, :mod:`hoplib.multistart.screen`), screen_finish (the
    start of that solve: ``start``, the candidate's own warm start, as without the screen; ``coarse``, its
    coarse solution interpolated onto the grid)."""

    enabled: bool
    candidates: tuple[str, ...]
    gp_minima: int
    sobol_points: int
    sobol_minima: int
    min_separation_km: float
    corridor_km: float
    seeds: tuple[int, ...] | None
    screen_intervals: int | None
    screen_finish: str

    def __post_init__(self) -> None:
        n_c = self.screen_intervals
        if n_c is not None and (isinstance(n_c, bool) or not isinstance(n_c, int) or n_c < 2):
            raise ConfigError(f"portfolio.screen_intervals must be null or an integer >= 2, got {n_c!r}")
        if self.screen_finish not in SCREEN_FINISH:
            raise ConfigError(f"portfolio.screen_finish must be one of {list(SCREEN_FINISH)}, got "
                              f"{self.screen_finish!r}")
        bad = [c for c in self.candidates if c not in CANDIDATES]
        if bad:
            raise ConfigError(f"portfolio.candidates: unknown {bad}; choose from {list(CANDIDATES)}")
        n_pts, n_min = int(self.sobol_points), int(self.sobol_minima)
        if n_pts < 1 or n_pts & (n_pts - 1) or not 0 <= n_min <= n_pts:
            raise ConfigError(f"portfolio.sobol_points must be a power of 2 and 0 <= sobol_minima <= it, got "
                              f"{n_pts}, {n_min}")
        for name, value in (("enabled", bool(self.enabled)), ("candidates", tuple(self.candidates)),
                            ("gp_minima", int(self.gp_minima)), ("sobol_points", n_pts),
                            ("sobol_minima", n_min), ("min_separation_km", float(self.min_separation_km)),
                            ("corridor_km", float(self.corridor_km)),
                            ("seeds", None if self.seeds is None else tuple(int(s) for s in self.seeds))):
            object.__setattr__(self, name, value)

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> PortfolioSettings:
        return settings_from_config(cls, section, "portfolio")


@dataclasses.dataclass(frozen=True)
class CorridorSweepSettings:
    """Config ``corridor_sweep``: enabled (sweep every corridor over the grid), selection (the
    best-of-portfolio rule: ``selected_tf`` | ``utopia``; ``utopia`` needs enabled), paper_starts (also
    solve, at every grid t_f, from the paper formulation's hop of the ablation seed at that t_f: rows
    ``paper_start``; needs enabled), repair_rounds (rounds of :func:`hoplib.multistart.front.repair_front`;
    0: none; needs enabled when > 0)."""

    enabled: bool
    selection: str
    paper_starts: bool
    repair_rounds: int

    def __post_init__(self) -> None:
        if self.selection not in SELECTIONS:
            raise ConfigError(f"corridor_sweep.selection must be one of {list(SELECTIONS)}, got "
                              f"{self.selection!r}")
        rounds = self.repair_rounds
        if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
            raise ConfigError(f"corridor_sweep.repair_rounds must be an integer >= 0, got {rounds!r}")
        for key, on, why in (("selection utopia", self.selection == "utopia", "the corridors' fronts"),
                             ("paper_starts", self.paper_starts, "the paper starts are rows of the corridor "
                              "sweeps"),
                             ("repair_rounds", rounds, "the repair solves are rows of the corridor sweeps")):
            if on and not self.enabled:
                raise ConfigError(f"corridor_sweep.{key} needs corridor_sweep.enabled: true ({why})")
        object.__setattr__(self, "enabled", bool(self.enabled))
        object.__setattr__(self, "paper_starts", bool(self.paper_starts))

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> CorridorSweepSettings:
        return settings_from_config(cls, section, "corridor_sweep")

    def solve_options(self) -> dict[str, Any]:
        """The keys that change the corridor sweeps' solves (rule corridor_sweep takes only these)."""
        return {"paper_starts": self.paper_starts, "repair_rounds": self.repair_rounds}
