"""Contact models. The surface is at x = 0; x > 0 is penetration.

:class:`KelvinVoigt` is eq. (2). Contact models expose their switching surfaces as
affine :class:`~semidamp.guards.Guard` objects and, for each region, the
force as ``F_e = k x + b ẋ`` so that the simulator can solve each region exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from .guards import SURFACE, Guard
from .params import EnvironmentParams

__all__ = ["ContactModel", "KelvinVoigt", "SURFACE", "make_contact"]


class ContactModel(Protocol):
    """What the simulator needs of a contact model."""

    def force(self, x: float, xdot: float) -> float:
        """Reaction force F_e [N] at penetration x [m] and velocity ẋ [m/s]."""

    def guards(self) -> tuple[Guard, ...]:
        """Switching surfaces; the first is always :data:`SURFACE`."""

    def piece(self, signs: tuple[int, ...]) -> tuple[float, float]:
        """(k, b) with F_e = k x + b ẋ in the region with these guard signs."""


@dataclass(frozen=True)
class KelvinVoigt:
    """Kelvin–Voigt contact, eq. (2): F_e = k_e x + b_e ẋ for x > 0, else 0.

    Parameters
    ----------
    stiffness : float
        k_e [N/m].
    damping : float
        b_e [N·s/m].
    unilateral : bool
        False: eq. (2) exactly as written, so F_e < 0 is possible while the
        manipulator withdraws fast (the surface "pulls"). True: F_e is clamped at 0
        (``F_e = max(0, k_e x + b_e ẋ)``), which adds the switching surface
        k_e x + b_e ẋ = 0 inside contact.
    """

    stiffness: float
    damping: float
    unilateral: bool = False

    def force(self, x: float, xdot: float) -> float:
        """Reaction force F_e [N] of eq. (2) at x [m], ẋ [m/s] (clamped at 0 if unilateral)."""
        if x <= 0.0:
            return 0.0  # eq. (2), x <= 0
        f = self.stiffness * x + self.damping * xdot  # eq. (2), x > 0
        return max(f, 0.0) if self.unilateral else f

    def guards(self) -> tuple[Guard, ...]:
        """The surface x = 0 and, if unilateral, k_e x + b_e ẋ = 0."""
        if self.unilateral:
            return (SURFACE, Guard(cx=self.stiffness, cv=self.damping, c0=0.0, name="unilateral"))
        return (SURFACE,)

    def piece(self, signs: tuple[int, ...]) -> tuple[float, float]:
        """(k, b) of F_e = k x + b ẋ in a region: (0, 0) out of contact or clamped."""
        if signs[0] < 0:
            return 0.0, 0.0
        if self.unilateral and signs[1] < 0:
            return 0.0, 0.0
        return self.stiffness, self.damping


def make_contact(params: EnvironmentParams) -> KelvinVoigt:
    """Build the contact model described by ``params``."""
    return KelvinVoigt(params.stiffness, params.damping, params.unilateral)
