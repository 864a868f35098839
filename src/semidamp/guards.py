"""Switching surfaces: affine guards g(x, ẋ) = c_x x + c_v ẋ + c_0.

Shared by the contact models (the surface x = 0 of eq. 2) and the controllers (the
mode switch of eq. 3, the kink and saturation of eq. 9), so neither imports the other.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["Guard", "SURFACE"]


class Guard(NamedTuple):
    """An affine switching surface g(x, ẋ) = c_x x + c_v ẋ + c_0 = 0.

    Parameters
    ----------
    cx, cv, c0 : float
        Coefficients [1/m·unit, s/m·unit, unit]; only the sign of g matters.
    name : str
        Label used in event records.
    band : float
        Dead band in units of g (>= 0). A crossing counts only once g passes the
        boundary by more than ``band``. Use it for surfaces across which the vector
        field is continuous (a kink such as |x − x_fd|), where a solution resting on
        the surface would otherwise cross it back and forth at rounding level.
        Surfaces with a jump (the contact surface) use 0.
    """

    cx: float
    cv: float
    c0: float
    name: str = ""
    band: float = 0.0

    def value(self, x: float, xdot: float) -> float:
        """g(x, ẋ)."""
        return self.cx * x + self.cv * xdot + self.c0

    def sign(self, x: float, xdot: float) -> int:
        """+1 where g >= 0 (the boundary belongs to the positive side), else −1."""
        return 1 if self.value(x, xdot) >= 0.0 else -1


#: The surface x = 0 of eq. (2): physical contact is x > 0, force control x >= 0.
SURFACE = Guard(cx=1.0, cv=0.0, c0=0.0, name="surface")
