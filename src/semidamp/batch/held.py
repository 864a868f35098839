"""The closed-form held-input step of :class:`semidamp.sim.propagate.HeldInput2`, compiled.

The same operations, in the same order, as ``HeldInput2.coefficients`` (its series
table is read from there, not copied), so the batched loop propagates each period
exactly as the scalar loop does: M ẍ + c ẋ + k x = u with u held over the step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..sim.propagate import _SERIES, _SERIES_MAX
from ._jit import borrowed

__all__ = ["held_coefficients", "held_eval", "SER_START", "SER_FO", "SER_FE"]

# the series table of HeldInput2 as flat arrays: row i holds pairs SER_START[i]..SER_START[i+1]
SER_START = np.cumsum([0] + [len(r) for r in _SERIES]).astype(np.int64)
SER_FO = np.array([fo for r in _SERIES for fo, _ in r])
SER_FE = np.array([fe for r in _SERIES for _, fe in r])
_SMAX = _SERIES_MAX


@njit(cache=True, inline="always")
def _phi1(z):
    return math.expm1(z) / z if z != 0.0 else 1.0


@borrowed
def held_coefficients(M, c, k, t):
    """(c0..c5) of the exact step of length t [s]: x(t) = c0 x + c1 v + c2 u,
    ẋ(t) = c3 x + c4 v + c5 u, for mass M [kg], damping c [N·s/m], stiffness k [N/m]."""
    a, w, im = c / M, k / M, 1.0 / M
    hh = 0.5 * a
    q = hh * hh - w
    sq = math.sqrt(abs(q))
    if q >= 0.0:
        lm = -(hh + sq)
        lp = w / lm if lm != 0.0 else 0.0
        rho = -lm
    else:
        lm = lp = 0.0
        rho = math.sqrt(w)
    if t == 0.0:
        return 1.0, 0.0, 0.0, 0.0, 1.0, 0.0
    al, r = hh * t, sq * t
    W = w * t * t
    if q > 0.0 and r >= 1.0:
        zp, zm = lp * t, lm * t
        ep, em, d = math.exp(zp), math.exp(zm), 2.0 * r
        s1 = (ep - em) / d
        p11 = (zp * em - zm * ep) / d
        p22 = (zp * ep - zm * em) / d
        g = (1.0 - p11) / W if p11 <= 0.5 else (_phi1(zp) - _phi1(zm)) / d
    else:
        e = math.exp(-al)
        if r == 0.0:
            cr = sr = 1.0
        elif q > 0.0:
            cr, sr = math.cosh(r), math.sinh(r) / r
        else:
            cr, sr = math.cos(r), math.sin(r) / r
        s1 = e * sr
        p11 = e * (cr + al * sr)
        p22 = e * (cr - al * sr)
        if p11 <= 0.5:
            g = (1.0 - p11) / W
        elif rho * t <= _SMAX:
            be, phi, g = q * t * t, 0.0, 0.0
            row = int((al if al > r else r) * 64.0)
            for j in range(SER_START[row], SER_START[row + 1]):
                phi = SER_FE[j] + al * (SER_FO[j] + al * phi)
                g = phi + be * g
            g *= e
        elif q >= 0.0:
            zp, zm = lp * t, lm * t
            g = (s1 - _phi1(zm)) / zp
        else:
            hs = math.sin(0.5 * r)
            g = (-math.expm1(-al) - al * e + al * e * (1.0 - sr) + 2.0 * e * hs * hs) / W
    s = s1 * t
    return p11, s, g * t * t * im, -w * s, p22, s * im


@borrowed
def held_eval(M, c, k, x0, v0, u, t):
    """(x [m], ẋ [m/s], ẍ [m/s²]) t [s] after (x0, v0) with u [N] held
    (``HeldInput2.evaluate``)."""
    c0, c1, c2, c3, c4, c5 = held_coefficients(M, c, k, t)
    x, v = c0 * x0 + c1 * v0 + c2 * u, c3 * x0 + c4 * v0 + c5 * u
    return x, v, (u - c * v - k * x) / M
