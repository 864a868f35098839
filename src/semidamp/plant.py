"""The 1-DOF manipulator of eq. (1): M ẍ + b ẋ + F_e = F_c (force actuation)."""

from __future__ import annotations

from dataclasses import dataclass

from .params import PlantParams

__all__ = ["Plant", "make_plant"]


@dataclass(frozen=True)
class Plant:
    """Rigid mass with viscous friction, driven by the force command F_c.

    Parameters
    ----------
    mass : float
        M [kg].
    friction : float
        b [N·s/m].
    """

    mass: float
    friction: float = 0.0

    def acceleration(self, xdot: float, force_command: float, contact_force: float) -> float:
        """ẍ [m/s²] from eq. (1): (F_c − b ẋ − F_e) / M."""
        return (force_command - self.friction * xdot - contact_force) / self.mass  # eq. (1)


def make_plant(params: PlantParams) -> Plant:
    """Build the plant described by ``params``."""
    return Plant(params.mass, params.friction)
