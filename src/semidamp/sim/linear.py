"""Exact propagation of linear modes by matrix exponentials.

A linear mode with a polynomial input is written as an autonomous system on the
augmented state ``z = [x, ẋ, 1, τ, τ², ...]`` (continuous control, τ = t − t₀) or
``z = [x, ẋ, u]`` (a held command u, sampled control). Then z(τ) = expm(A τ) z(0),
which is exact up to rounding; there is no step-size error to tune.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ..control.base import Law

__all__ = ["continuous_matrix", "power_orbit", "shift_polynomial",
           "spectral_radius2", "expm"]


def shift_polynomial(coefficients, t0: float) -> np.ndarray:
    """Ascending coefficients q of p(t₀ + τ) in τ, given those of p(t):
    q_j = Σ_{i>=j} C(i, j) c_i t₀^(i−j)."""
    c = [float(v) for v in coefficients]
    n = len(c)
    return np.array([sum(math.comb(i, j) * c[i] * t0 ** (i - j) for i in range(j, n)) for j in range(n)])


def continuous_matrix(plant, law: Law, ke: float, be: float, t0: float) -> np.ndarray:
    """Augmented A of the continuous closed loop in one linear region.

    The plant's (A, B) (eq. 1 with F_e = k x + b ẋ) closed by the law with F measured
    ideally: F_c = p(t) + (k_x + k_F k) x + (k_v + k_F b − b_v0) ẋ (eqs. 3, 9).
    """
    A, B = plant.state_matrices(ke, be)
    q = shift_polynomial(law.offset, t0)
    n = 2 + len(q)
    Z = np.zeros((n, n))
    K = np.array([[law.kx + law.kF * ke, law.kv + law.kF * be - law.bv0]])
    Z[:2, :2] = A + B @ K
    Z[:2, 2:] = B @ q[None, :]
    for k in range(1, len(q)):
        Z[2 + k, 2 + k - 1] = k  # d/dτ τ^k = k τ^(k−1)
    return Z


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
