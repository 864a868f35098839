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

import math
import warnings
from collections.abc import Callable

__all__ = ["wolfe_step", "LineSearchWarning", "active_set", "pushed_out", "box_step"]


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


# ---------------------------------------------------------------- the box z ≥ lower
# The learners' projected quasi-Newton steps on C = {k̃ ≥ k_min, b̃ ≥ 0} (Bertsekas,
# *Nonlinear Programming*, 2nd ed., §2.3): shared by bfgs and lbfgs.

def active_set(k: float, b: float, g1: float, g2: float, lo1: float, lo2: float) -> tuple[bool, bool]:
    """Variables at their lower bound whose gradient points out of the box (fixed for
    this iteration; their projected gradient is zero)."""
    return k <= lo1 and g1 > 0.0, b <= lo2 and g2 > 0.0


def pushed_out(k: float, b: float, d1: float, d2: float, lo1: float, lo2: float,
               fix1: bool, fix2: bool) -> tuple[bool, bool] | None:
    """The active set grown by one variable that sits on its bound and that the direction
    d would push out of the box (through the coupling of B⁻¹), or None when d is
    feasible."""
    if k <= lo1 and d1 < 0.0 and not fix1:
        return True, fix2
    if b <= lo2 and d2 < 0.0 and not fix2:
        return fix1, True
    return None


def box_step(k: float, b: float, d1: float, d2: float, gam: float, lo1: float, lo2: float):
    """z + γd, cut at the boundary of the box when it would leave it.

    Along a descent direction of a convex J, the cut step γ' = max{γ' ≤ γ: z + γ'd ∈ C}
    still satisfies the sufficient decrease (30): φ(γ') ≤ (1 − γ'/γ)φ(0) + (γ'/γ)φ(γ).
    A step inside the box is γd exactly (the unconstrained arithmetic).

    Returns
    -------
    k, b, s1, s2, hit1, hit2
        The new point, the step taken, and which bound it landed on.
    """
    cap1 = (k - lo1) / -d1 if d1 < 0.0 else math.inf
    cap2 = (b - lo2) / -d2 if d2 < 0.0 else math.inf
    if gam < cap1 and gam < cap2:
        s1, s2 = gam * d1, gam * d2
        return k + s1, b + s2, s1, s2, False, False
    gam = min(cap1, cap2)
    hit1, hit2 = cap1 <= cap2, cap2 <= cap1
    kk = lo1 if hit1 else k + gam * d1            # the blocking variable lands on its bound exactly
    bb = lo2 if hit2 else b + gam * d2
    return kk, bb, kk - k, bb - b, hit1, hit2
