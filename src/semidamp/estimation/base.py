"""The estimator protocol (filterpy's shape: a small object with ``update``/``reset``).

Every estimator learns z = [k̃, b̃] of the environment F = k̃ x + b̃ ẋ (eqs. 17–18)
from contact samples (x, ẋ, F). Updates work on Python floats only (no NumPy in the
hot path), so one update costs microseconds and fits a 1 kHz loop.

Physical constraints: every learner keeps its estimate in the feasible set
C = {k̃ ≥ k_min, b̃ ≥ 0} (k_min > 0, ``estimator.k_min``) by construction — the
least-squares learners by projecting onto C in the metric of their own information
matrix (:func:`project_box`), the BFGS learners by a bounded line search — and report
the constraint's activity (:attr:`EstimatorBase.active`, :attr:`EstimatorBase.projected`,
:attr:`EstimatorBase.constraints`). A run whose estimate stays strictly inside C is
bit-identical to the unconstrained learner.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol, runtime_checkable

from ..config.loop import EstimatorParams

__all__ = ["Estimate", "Estimator", "EstimatorBase", "valid_sample", "project_box", "check_k_min", "K_MIN"]

#: Default lower bound of k̃ [N/m]: ``estimator.k_min``'s default (one home, the schema).
#: 100 N/m is a tenth of the paper's z₀ = [1000, 0] and below every environment of the
#: paper's and our scenarios (the softest is 250 N/m); it is also the floor of
#: x_fd = F_d / max(k̂, k_min), so the learner and the loop share one bound.
K_MIN: float = EstimatorParams.k_min


class Estimate(NamedTuple):
    """The current estimate.

    Parameters
    ----------
    k : float
        Estimated stiffness k̃ [N/m].
    b : float
        Estimated damping b̃ [N·s/m].
    converged : bool
        The estimator's own stopping test held at the last update (per method: the
        gradient test of Algorithm 1, or a well-conditioned, settled least-squares
        solution). It does not use the true values.
    n_updates : int
        Samples that changed the estimate (skipped samples are not counted).
    """

    k: float
    b: float
    converged: bool
    n_updates: int


@runtime_checkable
class Estimator(Protocol):
    """Protocol shared by every estimator."""

    def reset(self) -> None:
        """Forget all data; return to the initial estimate."""

    def update(self, x: float, xdot: float, force: float) -> Estimate:
        """Take one contact sample: position [m], velocity [m/s], force [N]."""

    @property
    def estimate(self) -> Estimate:
        """The current estimate without taking a sample."""


#: Samples whose regressor norm² is below this (in SI units²) carry no information.
TINY = 1e-300


_new = tuple.__new__

#: Samples with a magnitude above this are rejected (their products would overflow).
HUGE = 1e100


def valid_sample(x: float, xdot: float, force: float) -> bool:
    """True when all three values are finite and moderate (|v| < 1e100, so products
    cannot overflow) and the regressor [x, ẋ] is not zero."""
    return (abs(x) < HUGE and abs(xdot) < HUGE and abs(force) < HUGE
            and x * x + xdot * xdot > TINY)


def check_k_min(k_min: float) -> float:
    """``k_min`` as a float, or a one-line ValueError naming it (finite and > 0 [N/m])."""
    if not (isinstance(k_min, (int, float)) and math.isfinite(k_min) and k_min > 0):
        raise ValueError(f"estimator.k_min={k_min!r}: must be a finite stiffness > 0 [N/m]")
    return float(k_min)


def project_box(k: float, b: float, w11: float, w12: float, w22: float, k_min: float):
    """Nearest point of C = {k ≥ k_min, b ≥ 0} to (k, b) in the metric W.

    Minimises (z − ẑ)ᵀW(z − ẑ) over C, W = [[w11, w12], [w12, w22]] positive definite
    (any positive multiple gives the same point). With W = P⁻¹, the inverse covariance
    of least squares, this is the parameter projection of adaptive least squares
    (Ioannou & Sun, *Robust Adaptive Control*, 1996, ch. 4): a projection onto a convex
    set is non-expansive in its metric, so the distance ‖z − z*‖_W to any true z* in C
    does not grow; on one face it is the conditional mean given the bound (Simon &
    Chia, IEEE Trans. AES 38(1), 2002). The minimiser lies on a face or at the corner:
    the feasible candidate of least cost among the two face minimisers and the corner.
    A W that is not positive definite (it never is in use) falls back to clipping.

    Parameters
    ----------
    k, b : float
        The unconstrained estimate ẑ [N/m, N·s/m].
    w11, w12, w22 : float
        Entries of W.
    k_min : float
        Lower bound of k [N/m].

    Returns
    -------
    k, b, k_active, b_active
        The projected estimate and which bounds hold with equality because of it.
    """
    if k >= k_min and b >= 0.0:
        return k, b, False, False
    if not (w11 > 0.0 and w22 > 0.0 and w11 * w22 - w12 * w12 > 0.0 and math.isfinite(w11 * w22)):
        kk, bb = max(k, k_min), max(b, 0.0)
        return kk, bb, kk != k, bb != b
    best = (k_min, 0.0, True, True)                             # the corner, always feasible
    dk, db = k_min - k, -b
    cost = w11 * dk * dk + 2.0 * w12 * dk * db + w22 * db * db
    bk = b - w12 / w22 * (k_min - k)                            # face k = k_min: eq. for ∂/∂b = 0
    if bk >= 0.0:
        c = w11 * dk * dk + 2.0 * w12 * dk * (bk - b) + w22 * (bk - b) ** 2
        if c < cost:
            best, cost = (k_min, bk, True, False), c
    kb = k + w12 / w11 * b                                      # face b = 0: ∂/∂k = 0
    if kb >= k_min:
        c = w11 * (kb - k) ** 2 + 2.0 * w12 * (kb - k) * db + w22 * db * db
        if c < cost:
            best = (kb, 0.0, False, True)
    return best


class EstimatorBase:
    """Shared bookkeeping: the current :class:`Estimate`, its property, and the activity
    of the physical constraints k̃ ≥ k_min, b̃ ≥ 0.

    Attributes
    ----------
    k_min : float
        Lower bound of k̃ [N/m].
    active : (bool, bool)
        Whether the bound k̃ ≥ k_min, resp. b̃ ≥ 0, held the estimate at the last update
        (or at reset, for a prior outside the feasible set).
    projected : int
        Updates at which a bound was active (the constraint changed the estimate).
    """

    _est: Estimate
    k_min: float = K_MIN
    active: tuple[bool, bool] = (False, False)
    projected: int = 0

    @property
    def estimate(self) -> Estimate:
        """The current estimate."""
        return self._est

    @property
    def constraints(self) -> dict:
        """The constraint's state: ``k_min`` [N/m], ``k_active``, ``b_active`` (at the last
        update) and ``projected_updates`` (updates the constraint changed)."""
        return {"k_min": self.k_min, "k_active": self.active[0], "b_active": self.active[1],
                "projected_updates": self.projected}

    def _feasible_prior(self, k0: float, b0: float) -> tuple[float, float]:
        """z₀ clipped into the feasible set; resets the activity record."""
        k, b = max(k0, self.k_min), max(b0, 0.0)
        self.active, self.projected = (k != k0, b != b0), 0
        return k, b

    def _publish(self, k: float, b: float, converged: bool, active: tuple[bool, bool] | None = None) -> Estimate:
        if active is not None:
            self.active = active
            if active[0] or active[1]:
                self.projected += 1
        # tuple.__new__ builds the same Estimate without the NamedTuple's Python __new__ frame
        self._est = est = _new(Estimate, (k, b, converged, self._est[3] + 1))
        return est
