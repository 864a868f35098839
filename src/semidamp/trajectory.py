"""Desired free-motion trajectories x_d(t).

All built-in trajectories are polynomials in t, which lets the simulator solve the
free-motion mode exactly (a linear system driven by a polynomial input). The
trajectory applies as written for all t; it is not clamped at contact.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def make_trajectory(params: TrajectoryParams) -> PolynomialTrajectory:
    """Build the trajectory described by ``params``."""
    return PolynomialTrajectory(tuple(float(c) for c in params.polynomial()))
