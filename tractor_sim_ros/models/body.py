"""1-D vehicle body (MODEL.md §3.1).

``m dv/dt = sum F_x,wheel - F_pull,x - m g sin(theta)``; the normal loads are the static split
(any front share), constant in time; only a horizontal pull acts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class LongitudinalBody:
    """Rigid body moving along x on a slope ``theta`` (positive uphill)."""

    mass_kg: float
    front_load_fraction: float
    slope_rad: float
    gravity_m_s2: float

    @classmethod
    def with_ballast(cls, *, base_mass_kg: float, base_front_fraction: float, base_front_ballast_kg: float,
                     front_ballast_kg: float, ballast_ahead_of_front_axle_m: float, wheelbase_m: float,
                     slope_rad: float, gravity_m_s2: float) -> "LongitudinalBody":
        """Body whose front ballast differs from the one included in the base data.

        Moment balance about the rear axle: a ballast dm at distance a ahead of the front axle
        adds ``dm (L + a) / L`` to the front axle and ``-dm a / L`` to the rear one.
        """
        dm = front_ballast_kg - base_front_ballast_kg
        mass = base_mass_kg + dm
        if mass <= 0.0:
            raise ValueError(f"mass {mass} kg after ballast change is not positive")
        front = base_front_fraction * base_mass_kg + dm * (wheelbase_m + ballast_ahead_of_front_axle_m) / wheelbase_m
        return cls(mass, front / mass, slope_rad, gravity_m_s2)

    def normal_loads(self) -> tuple[float, float]:
        """Static (front, rear) axle normal loads [N]: ``m g cos(theta)`` split by the front share."""
        w = self.mass_kg * self.gravity_m_s2 * math.cos(self.slope_rad)
        return self.front_load_fraction * w, (1.0 - self.front_load_fraction) * w

    def grade_force(self) -> float:
        """``m g sin(theta)`` [N], resisting when positive."""
        return self.mass_kg * self.gravity_m_s2 * math.sin(self.slope_rad)

    def acceleration(self, traction_n: float, pull_n: float) -> float:
        """``dv/dt = (sum F_x - F_pull - m g sin theta) / m`` [m/s^2]."""
        return (traction_n - pull_n - self.grade_force()) / self.mass_kg
