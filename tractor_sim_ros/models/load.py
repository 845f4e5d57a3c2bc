"""Drawbar load cycle (MODEL.md §5): ``F(t) = F_peak k(t)``, k(t) linear between table points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DrawbarCycle:
    """Pull time history. Before the first and after the last point k is held (np.interp)."""

    time_s: np.ndarray
    pull_fraction: np.ndarray
    peak_pull_n: float

    def pull(self, t_s: float) -> float:
        """Horizontal drawbar pull [N] at time t [s] (positive backward on the tractor)."""
        return self.peak_pull_n * float(np.interp(t_s, self.time_s, self.pull_fraction))

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1])
