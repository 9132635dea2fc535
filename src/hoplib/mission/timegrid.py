"""The flight-time grid of a mission's sweep and the one rule that matches a time to it: two flight times
(h) are the same grid time when they agree to 1e-9 h (:meth:`TimeGrid.key`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

__all__ = ["TimeGrid", "tf_tag"]


@dataclasses.dataclass(frozen=True)
class TimeGrid:
    """A sorted grid of flight times, h."""

    times_h: tuple[float, ...]

    @classmethod
    def of(cls, tf_grid_h: Sequence[float]) -> TimeGrid:
        return cls(tuple(sorted(float(t) for t in tf_grid_h)))

    @staticmethod
    def key(tf_h: float) -> float:
        """The grid key of a flight time (h): rounded to 1e-9 h, so that times read back from files or
        computed as tf_s / 3600 match the config's."""
        return round(float(tf_h), 9)

    def match(self, tf_h: float) -> float | None:
        """The time of the grid (h) with the same :meth:`key` as tf_h, or None."""
        k = self.key(tf_h)
        return next((g for g in self.times_h if self.key(g) == k), None)

    def index(self, tf_h: float) -> int:
        """Position of tf_h on the grid; ValueError when it is not a grid time."""
        t = self.match(tf_h)
        if t is None:
            raise ValueError(f"{tf_h} h is not a time of the grid {list(self.times_h)}")
        return self.times_h.index(t)

    def __iter__(self):
        return iter(self.times_h)

    def __len__(self) -> int:
        return len(self.times_h)

    def __getitem__(self, i: int) -> float:
        return self.times_h[i]


def tf_tag(tf_h: float) -> str:
    """File tag of a flight time in hours: two decimals (``1.5 -> "1.50"``)."""
    return f"{float(tf_h):.2f}"
