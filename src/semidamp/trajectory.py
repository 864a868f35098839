"""Desired free-motion trajectories x_d(t).

All built-in trajectories are polynomials in t, which lets the simulator solve the
free-motion mode exactly (a linear system driven by a polynomial input). The
trajectory applies as written for all t; it is not clamped at contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as P

from .params import TrajectoryParams

__all__ = ["PolynomialTrajectory", "make_trajectory"]


@dataclass(frozen=True)
class PolynomialTrajectory:
    """x_d(t) = Σ c_i tⁱ.

    Parameters
    ----------
    coefficients : tuple of float
        Ascending coefficients [m, m/s, m/s², ...].
    """

    coefficients: tuple[float, ...]

    def position(self, t: float) -> float:
        """x_d(t) [m]."""
        return float(P.polyval(t, self.coefficients))

    def velocity(self, t: float) -> float:
        """ẋ_d(t) [m/s]."""
        return float(P.polyval(t, P.polyder(self.coefficients))) if len(self.coefficients) > 1 else 0.0

    def acceleration(self, t: float) -> float:
        """ẍ_d(t) [m/s²]."""
        return float(P.polyval(t, P.polyder(self.coefficients, 2))) if len(self.coefficients) > 2 else 0.0

    def derivative_coefficients(self, order: int) -> np.ndarray:
        """Ascending coefficients of the ``order``-th time derivative."""
        c = np.asarray(self.coefficients, dtype=float)
        return P.polyder(c, order) if order < len(c) else np.zeros(1)


def make_trajectory(params: TrajectoryParams) -> PolynomialTrajectory:
    """Build the trajectory described by ``params``."""
    return PolynomialTrajectory(tuple(float(c) for c in params.polynomial()))
