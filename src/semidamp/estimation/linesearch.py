"""A line search for the weak Wolfe conditions, eqs. (30)–(31) of the paper.

A bracketing search as in Lewis & Overton (2013) and Nocedal & Wright, *Numerical
Optimization*, 2nd ed., §3.1 and §3.5 (pp. 33–36, 56–58): when the sufficient decrease
condition (30) fails, the bracket shrinks to the safeguarded minimiser of the
interpolating quadratic; when the curvature condition (31) fails, the step grows by
secant extrapolation of the slope (at least doubling) or bisects a finite bracket. On
the learners' quadratic costs the first interpolated trial is usually accepted.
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
    inf = float("inf")
    lo, hi, g = 0.0, inf, gamma0
    for _ in range(max_iter):
        val, slope = phi(g)
        if val > phi0 + delta1 * g * dphi0:        # eq. (30) fails: step too long
            hi = g
            # minimiser of the quadratic through φ(0), φ'(0), φ(γ) (N&W eq. 3.57),
            # kept inside the bracket
            den = 2.0 * (val - phi0 - dphi0 * g)
            trial = -dphi0 * g * g / den if den > 0 else 0.5 * (lo + hi)
            g = min(max(trial, lo + 0.1 * (hi - lo)), hi - 0.1 * (hi - lo))
            continue
        if slope < delta2 * dphi0:                  # eq. (31) fails: step too short
            lo = g
            if hi == inf:
                # secant extrapolation of φ' to zero, at least doubling, at most ×1e4
                c = slope - dphi0
                trial = -dphi0 * g / c if c > 0 else 2.0 * g
                g = min(max(trial, 2.0 * g), 1e4 * g)
            else:
                g = 0.5 * (lo + hi)
            continue
        return g
    warnings.warn(f"no Wolfe step within {max_iter} trials", LineSearchWarning, stacklevel=2)
    return None
