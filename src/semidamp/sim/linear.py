"""Exact propagation of linear modes by matrix exponentials.

A linear mode with a polynomial input is an autonomous system on an augmented state
(:func:`semidamp.closedloop.continuous_matrix`, or ``z = [x, ẋ, u]`` for a held command
u). Then z(τ) = expm(A τ) z(0), which is exact up to rounding; there is no step-size
error to tune.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["power_orbit", "spectral_radius2", "expm"]


def expm(A: np.ndarray) -> np.ndarray:
    """``scipy.linalg.expm`` (imported on first use, so ``import semidamp`` stays light)."""
    from scipy.linalg import expm as _expm
    return _expm(A)


def spectral_radius2(A: np.ndarray) -> float:
    """Spectral radius of the (x, ẋ) block of an augmented matrix [1/s] (closed form)."""
    a, b, c, d = float(A[0, 0]), float(A[0, 1]), float(A[1, 0]), float(A[1, 1])
    half_tr, det = 0.5 * (a + d), a * d - b * c
    disc = half_tr * half_tr - det
    if disc >= 0.0:
        r = math.sqrt(disc)
        return max(abs(half_tr + r), abs(half_tr - r))
    return math.sqrt(det)            # complex pair: |λ|² = det


def power_orbit(phi: np.ndarray, z0: np.ndarray, n: int) -> np.ndarray:
    """[z0, Φ z0, Φ² z0, ..., Φⁿ z0] by repeated doubling (log₂ n matrix products).

    Each entry is reached through at most log₂ n products, so rounding grows like
    log n rather than n.
    """
    k = len(z0)
    out = np.empty((n + 1, k))
    out[0] = z0
    filled, power = 1, phi
    while filled < n + 1:
        m = min(filled, n + 1 - filled)
        out[filled: filled + m] = out[:m] @ power.T
        filled += m
        if filled < n + 1:
            power = power @ power
    return out
