"""The 1-DOF manipulator of eq. (1): M ẍ + b ẋ + F_e = F_c (force actuation).

The one home of the plant's equations: every loop and the stability analysis build
their matrices from :meth:`Plant.state_matrices`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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

    def state_matrices(self, ke: float = 0.0, be: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) of ṡ = A s + B F_c, s = [x, ẋ], with a contact force F_e = ke x + be ẋ
        (ke = be = 0 out of contact): eq. (1) with eq. (2)."""
        A = np.array([[0.0, 1.0], [-ke / self.mass, -(self.friction + be) / self.mass]])  # eq. (1)
        B = np.array([[0.0], [1.0 / self.mass]])
        return A, B

    def held_input_matrix(self, ke: float = 0.0, be: float = 0.0) -> np.ndarray:
        """Augmented A for z = [x, ẋ, u] with the command u = F_c held (zero-order hold)."""
        A, B = self.state_matrices(ke, be)
        Z = np.zeros((3, 3))
        Z[:2, :2], Z[:2, 2:] = A, B
        return Z


def make_plant(params: PlantParams) -> Plant:
    """Build the plant described by ``params``."""
    return Plant(params.mass, params.friction)
