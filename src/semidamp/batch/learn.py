"""The least-squares learner of section 4 on floats, for the speed-mode kernel.

One sample of :class:`~semidamp.estimation.rls.LSEstimator` (the closed-form least squares
of F = k x + b ẋ with its prior), with the projection onto k ≥ k_min, b ≥ 0 compiled from
its one home (:func:`~semidamp.estimation.base.project_box`), the same operations in the
same order, so the batched speed-mode loop learns k̂ to the bit as the scalar loop does.
"""

from __future__ import annotations

import math

from numba import njit

from ..estimation.base import HUGE, TINY, project_box
from ._jit import borrowed

__all__ = ["ls_update"]


#: The learner's projection onto {k ≥ k_min, b ≥ 0}, compiled from its one home.
_project_box = njit(cache=True)(project_box)


@borrowed
def ls_update(L, x, v, F, k, k_min):
    """One sample (x [m], ẋ [m/s], F [N]) of ``estimation.rls.LSEstimator.update`` on the
    sums and prior in L (Σx², Σxẋ, Σẋ², ΣFx, ΣFẋ, then P₀⁻¹ and P₀⁻¹ z₀), with its
    projection onto k ≥ k_min [N/m], b ≥ 0; returns k̂ [N/m] (the previous ``k`` where the
    sample is rejected or the solve fails)."""
    if not (abs(x) < HUGE and abs(v) < HUGE and abs(F) < HUGE and x * x + v * v > TINY):   # valid_sample
        return k
    sxx, sxv, svv, sfx, sfv = L[0] + x * x, L[1] + x * v, L[2] + v * v, L[3] + F * x, L[4] + F * v
    if not (math.isfinite(sxx) and math.isfinite(sxv) and math.isfinite(svv) and math.isfinite(sfx)
            and math.isfinite(sfv)):
        return k
    a11, a12, a22 = sxx + L[5], sxv, svv + L[6]
    c1, c2 = sfx + L[7], sfv + L[8]
    det = a11 * a22 - a12 * a12
    if not det > 0.0 or not math.isfinite(det):
        return k
    kn, bn = (a22 * c1 - a12 * c2) / det, (a11 * c2 - a12 * c1) / det
    if not (math.isfinite(kn) and math.isfinite(bn)):
        return k
    if not (kn >= k_min and bn >= 0.0):                     # the constrained minimiser
        kn = _project_box(kn, bn, a11, a12, a22, k_min)[0]
    L[0], L[1], L[2], L[3], L[4] = sxx, sxv, svv, sfx, sfv
    return kn
