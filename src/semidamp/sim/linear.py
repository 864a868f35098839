"""Exact propagation of linear modes by matrix exponentials.

A linear mode with a polynomial input is written as an autonomous system on the
augmented state ``z = [x, ẋ, 1, τ, τ², ...]`` (continuous control, τ = t − t₀) or
``z = [x, ẋ, u]`` (a held command u, sampled control). Then z(τ) = expm(A τ) z(0),
which is exact up to rounding; there is no step-size error to tune.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as P
from scipy.linalg import expm

from ..control.base import Law

__all__ = ["continuous_matrix", "held_input_matrix", "power_orbit", "shift_polynomial",
           "spectral_radius2", "expm"]


def shift_polynomial(coefficients, t0: float) -> np.ndarray:
    """Ascending coefficients q of p(t₀ + τ) in τ, given those of p(t)."""
    c = np.asarray(coefficients, dtype=float)
    out = np.zeros(len(c))
    # Horner in the shifted variable: p(t0 + τ) = Σ c_i (t0 + τ)^i
    for ci in c[::-1]:
        out = P.polyadd(P.polymul(out, [t0, 1.0]), [ci])[: len(c)]
    res = np.zeros(len(c))
    res[: len(out)] = out
    return res


def continuous_matrix(mass: float, friction: float, law: Law, ke: float, be: float, t0: float) -> np.ndarray:
    """Augmented A of the continuous closed loop in one linear region.

    Closed loop, eq. (1) with F = F_e = k x + b ẋ measured ideally:
    M ẍ = p(t) + (k_x + (k_F − 1) k) x + (k_v + (k_F − 1) b − b_plant − b_v0) ẋ.
    """
    q = shift_polynomial(law.offset, t0)
    n = 2 + len(q)
    A = np.zeros((n, n))
    A[0, 1] = 1.0
    A[1, 0] = (law.kx + (law.kF - 1.0) * ke) / mass
    A[1, 1] = (law.kv + (law.kF - 1.0) * be - friction - law.bv0) / mass
    A[1, 2:] = q / mass
    for k in range(1, len(q)):
        A[2 + k, 2 + k - 1] = k  # d/dτ τ^k = k τ^(k−1)
    return A


def held_input_matrix(mass: float, friction: float, ke: float, be: float) -> np.ndarray:
    """Augmented A for z = [x, ẋ, u] with u = F_c held: M ẍ = u − b ẋ − (k x + b_e ẋ)."""
    return np.array([[0.0, 1.0, 0.0],
                     [-ke / mass, -(friction + be) / mass, 1.0 / mass],
                     [0.0, 0.0, 0.0]])


def spectral_radius2(A: np.ndarray) -> float:
    """Spectral radius of the (x, ẋ) block of an augmented matrix [1/s]."""
    return float(np.max(np.abs(np.linalg.eigvals(A[:2, :2]))))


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
