"""A line search for the weak Wolfe conditions, eqs. (30)–(31) of the paper.

Bisection/expansion as in Lewis & Overton (2013) and Nocedal & Wright, *Numerical
Optimization*, 2nd ed., §3.1 (pp. 33–36): shrink the bracket when the sufficient
decrease condition (30) fails, grow or bisect when the curvature condition (31) fails.
Like ``scipy.optimize.line_search``, a failed search warns and returns None; it never
raises.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

__all__ = ["wolfe_step", "LineSearchWarning"]


class LineSearchWarning(RuntimeWarning):
    """The line search found no step satisfying eqs. (30)–(31)."""


def wolfe_step(phi: Callable[[float], tuple[float, float]], phi0: float, dphi0: float, *,
               delta1: float, delta2: float, gamma0: float = 1.0, max_iter: int = 40) -> float | None:
    """Step γ > 0 satisfying the weak Wolfe conditions along a descent direction.

    Parameters
    ----------
    phi : callable
        ``phi(γ) -> (J(z + γ d), dᵀ ∇J(z + γ d))``.
    phi0, dphi0 : float
        J(z) and dᵀ∇J(z) (< 0 for a descent direction).
    delta1, delta2 : float
        Constants of eqs. (30)–(31), ``0 < delta1 < delta2 < 1``.
    gamma0 : float
        First trial step (γ₀ = 1 in Algorithm 1).
    max_iter : int
        Cap on trial steps.

    Returns
    -------
    float or None
        An accepted step, or None (with a :class:`LineSearchWarning`).
    """
    if not 0.0 < delta1 < delta2 < 1.0:
        raise ValueError(f"need 0 < delta1 < delta2 < 1, got delta1={delta1!r}, delta2={delta2!r}")
    if not dphi0 < 0.0:
        warnings.warn(f"not a descent direction (dᵀ∇J = {dphi0!r})", LineSearchWarning, stacklevel=2)
        return None
    lo, hi, g = 0.0, float("inf"), gamma0
    for _ in range(max_iter):
        val, slope = phi(g)
        if val > phi0 + delta1 * g * dphi0:        # eq. (30) fails: step too long
            hi = g
        elif slope < delta2 * dphi0:                # eq. (31) fails: step too short
            lo = g
        else:
            return g
        g = 2.0 * lo if hi == float("inf") else 0.5 * (lo + hi)
    warnings.warn(f"no Wolfe step within {max_iter} trials", LineSearchWarning, stacklevel=2)
    return None
