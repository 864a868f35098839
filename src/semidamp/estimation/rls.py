"""Least-squares estimators: RLS with forgetting (baseline) and batch LS (reference).

Both use the prior z₀ with covariance P₀ = diag(p0_k, p0_b), i.e. a Tikhonov term
(z − z₀)ᵀP₀⁻¹(z − z₀) — the documented regularisation that keeps every update finite
before the data excite both directions (x ≈ 0 or ẋ ≈ 0 at touch and at rest).

Both keep k̃ ≥ k_min and b̃ ≥ 0 by projection in the metric of their information
matrix (:func:`~semidamp.estimation.base.project_box`): RLS projects z after each
update in the metric P⁻¹ and keeps P (the data's information is what it is; only the
mean is moved onto the feasible set), LS returns the exact box-constrained minimiser
of its cost, which is the same projection in the metric of its normal matrix.
"""

from __future__ import annotations

import math

from .base import K_MIN, Estimate, EstimatorBase, check_k_min, project_box, valid_sample

__all__ = ["RLSEstimator", "LSEstimator"]


class RLSEstimator(EstimatorBase):
    """Recursive least squares with exponential forgetting, made numerically safe.

    Update (Åström & Wittenmark, *Adaptive Control*, 2nd ed., §2.2, who write the
    forgetting factor λ; here it is μ, as λ is the semi-active gain of eq. 9):
    K = Pφ/(μ + φᵀPφ), z ← z + K(F − zᵀφ), P ← (P − Pφφᵀ P/(μ + φᵀPφ))/μ.

    Safety: P is stored as its three distinct entries (symmetric by construction); when
    trace(P) exceeds ``trace_max`` (default trace(P₀)) P is scaled back, which bounds
    the μ⁻ⁿ windup of the unexcited direction in steady contact; a determinant floor
    keeps P positive definite.

    Parameters
    ----------
    k0, b0 : float
        Prior mean z₀ [N/m, N·s/m].
    p0_k, p0_b : float
        Prior variances [(N/m)², (N·s/m)²].
    forgetting : float
        Forgetting factor μ in (0, 1]; 1 weighs every sample alike.
    trace_max : float or None
        Windup bound on trace(P); None means trace(P₀).
    k_min : float
        Lower bound of k̃ [N/m], > 0; b̃ ≥ 0 always. z is projected onto
        {k̃ ≥ k_min, b̃ ≥ 0} in the metric P⁻¹ after an update that leaves it.
    """

    def __init__(self, k0: float = 1000.0, b0: float = 0.0, *, p0_k: float = 1e10, p0_b: float = 1e4,
                 forgetting: float = 0.99, trace_max: float | None = None, k_min: float = K_MIN) -> None:
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f"estimator.forgetting={forgetting!r}: must be in (0, 1]")
        if not (p0_k > 0 and p0_b > 0):
            raise ValueError(f"estimator.p0_k={p0_k!r}, estimator.p0_b={p0_b!r}: must be > 0")
        self.k0, self.b0, self.p0 = float(k0), float(b0), (float(p0_k), float(p0_b))
        self.forgetting = float(forgetting)
        self.k_min = check_k_min(k_min)
        self.trace_max = float(trace_max) if trace_max is not None else p0_k + p0_b
        self.reset()

    def reset(self) -> None:
        """Back to the prior (clipped into the feasible set)."""
        self.z = self._feasible_prior(self.k0, self.b0)
        self.P = (self.p0[0], 0.0, self.p0[1])
        self._est = Estimate(*self.z, False, 0)

    def update(self, x: float, xdot: float, force: float) -> Estimate:
        """One RLS step (a degenerate sample is skipped)."""
        if not valid_sample(x, xdot, force):
            return self._est
        p11, p12, p22 = self.P
        k, b = self.z
        mu = self.forgetting
        q1, q2 = p11 * x + p12 * xdot, p12 * x + p22 * xdot          # Pφ
        den = mu + x * q1 + xdot * q2
        e = force - (k * x + b * xdot)
        k, b = k + q1 / den * e, b + q2 / den * e
        p11, p12, p22 = (p11 - q1 * q1 / den) / mu, (p12 - q1 * q2 / den) / mu, (p22 - q2 * q2 / den) / mu
        tr = p11 + p22
        if tr > self.trace_max:                                    # anti-windup
            s = self.trace_max / tr
            p11, p12, p22 = p11 * s, p12 * s, p22 * s
            tr = self.trace_max
        floor = 1e-12 * tr
        if p11 * p22 - p12 * p12 < floor * tr:                     # keep P positive definite
            p11, p22 = p11 + floor, p22 + floor
        if not all(math.isfinite(v) for v in (k, b, p11, p12, p22)):
            return self._est                                       # discarded: nothing changes
        if k >= self.k_min and b >= 0.0:
            active = (False, False)
            rel = abs(q1 / den * e) / max(abs(k), 1e-300) + abs(q2 / den * e) / max(abs(b), 1e-300)
        else:                                                      # projection in the metric P⁻¹ ∝ adj(P)
            k0, b0 = self.z
            k, b, *active = project_box(k, b, p22, -p12, p11, self.k_min)
            rel = abs(k - k0) / max(abs(k), 1e-300) + abs(b - b0) / max(abs(b), 1e-300)
        self.z, self.P = (k, b), (p11, p12, p22)
        return self._publish(k, b, rel < 1e-6, tuple(active))


class LSEstimator(EstimatorBase):
    """Least squares over all samples from accumulated normal equations (O(1) per update).

    z = (P₀⁻¹ + Σφφᵀ)⁻¹ (P₀⁻¹ z₀ + ΣφF): the offline reference, and RLS with μ = 1 in
    closed form. ``converged`` means the data's own normal matrix is well conditioned
    (reciprocal condition number of its correlation form above 1e-8).

    Parameters
    ----------
    k0, b0, p0_k, p0_b : float
        Prior, as for :class:`RLSEstimator`.
    k_min : float
        Lower bound of k̃ [N/m], > 0; b̃ ≥ 0 always. The estimate is the minimiser of
        the regularised cost over {k̃ ≥ k_min, b̃ ≥ 0} (the sums are never altered).
    """

    def __init__(self, k0: float = 1000.0, b0: float = 0.0, *, p0_k: float = 1e10, p0_b: float = 1e4,
                 k_min: float = K_MIN) -> None:
        if not (p0_k > 0 and p0_b > 0):
            raise ValueError(f"estimator.p0_k={p0_k!r}, estimator.p0_b={p0_b!r}: must be > 0")
        self.k0, self.b0, self.p0 = float(k0), float(b0), (float(p0_k), float(p0_b))
        self.k_min = check_k_min(k_min)
        w1, w2 = 1.0 / self.p0[0], 1.0 / self.p0[1]
        self._prior = (w1, w2, w1 * self.k0, w2 * self.b0)   # P₀⁻¹ and P₀⁻¹ z₀
        self.reset()

    def reset(self) -> None:
        """Forget all samples."""
        self.S = [0.0] * 5      # Σx², Σxẋ, Σẋ², ΣFx, ΣFẋ
        self._est = Estimate(*self._feasible_prior(self.k0, self.b0), False, 0)

    def update(self, x: float, xdot: float, force: float) -> Estimate:
        """Add one sample and solve the 2×2 normal equations."""
        if not valid_sample(x, xdot, force):
            return self._est
        sxx, sxv, svv, sfx, sfv = self.S
        sxx, sxv, svv, sfx, sfv = sxx + x * x, sxv + x * xdot, svv + xdot * xdot, sfx + force * x, sfv + force * xdot
        isfinite = math.isfinite
        if not (isfinite(sxx) and isfinite(sxv) and isfinite(svv) and isfinite(sfx) and isfinite(sfv)):
            return self._est
        w1, w2, wk, wb = self._prior
        a11, a12, a22 = sxx + w1, sxv, svv + w2
        c1, c2 = sfx + wk, sfv + wb
        det = a11 * a22 - a12 * a12
        if not det > 0.0 or not isfinite(det):
            return self._est
        k, b = (a22 * c1 - a12 * c2) / det, (a11 * c2 - a12 * c1) / det
        if not (isfinite(k) and isfinite(b)):
            return self._est
        active = (False, False)
        if not (k >= self.k_min and b >= 0.0):                     # the constrained minimiser
            k, b, *active = project_box(k, b, a11, a12, a22, self.k_min)
        self.S = [sxx, sxv, svv, sfx, sfv]
        well = False
        scale = math.sqrt(sxx) * math.sqrt(svv)       # (not sqrt(sxx·svv): the product may underflow)
        if scale > 0.0:              # reciprocal condition of the scaled (correlation) matrix
            r = abs(sxv) / scale
            well = (1.0 - r) / (1.0 + r) > 1e-8
        return self._publish(k, b, well, tuple(active))
