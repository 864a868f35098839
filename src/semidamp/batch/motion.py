"""Closed-form motion over one interval, compiled: what event location evaluates.

Two motions, chosen by an integer so that one compiled locator
(:func:`~semidamp.batch.locate.locate_with`) serves both and stays cacheable:

- :data:`HELD`: the held-input plant M ẍ + c ẋ + k x = u of :mod:`~semidamp.batch.held`
  (the sampled force loop), args = (s, M, c, k, x0, v0, u, ta);
- :data:`PIECE`: one piece of the speed-mode robot's velocity response (``sim.velocity``):
  args = (s, kind, x0, v0, w, lag, ta, 0), kind :data:`CONST`, :data:`RAMP` or :data:`LAG`.
"""

from __future__ import annotations

import math

from ._jit import borrowed
from .held import held_eval

__all__ = ["HELD", "PIECE", "CONST", "RAMP", "LAG", "advance", "accel", "fd"]

HELD, PIECE = 0, 1
CONST, RAMP, LAG = 0, 1, 2          # kinds of piece: ẋ = v; v̇ = ±a; τ v̇ = v_r − v


@borrowed
def advance(kind, x, v, w, dt, lag):
    """(x, ẋ, ẍ) after dt [s] of one piece: ``sim.velocity.advance`` on floats."""
    if kind == CONST:
        return x + v * dt, v, 0.0
    if kind == RAMP:
        return x + v * dt + 0.5 * w * dt * dt, v + w * dt, w
    rate = 1.0 / lag                 # (sim.velocity.advance: the same operations)
    e = math.exp(-dt * rate)
    gap = v - w
    v1 = w + gap * e
    return x + w * dt + gap * lag * (1.0 - e), v1, (w - v1) * rate


@borrowed
def accel(kind, v, w, lag):
    """ẍ [m/s²] of a piece at velocity v [m/s] (``sim.velocity._accel``)."""
    return 0.0 if kind == CONST else (w if kind == RAMP else (w - v) * (1.0 / lag))




@borrowed
def fd(motion, args, which, sign, t):
    """(f, f') at t [s] of the motion from its start (args, see the module): which 0 is
    the guard (s·x, s·ẋ), 1 its slope (sign·s·ẋ, sign·s·ẍ) (``events._refine``'s
    ``hboth``, ``fd``)."""
    if motion == HELD:
        s, M, c, k, x0, v0, u, ta = args
        x, v, a = held_eval(M, c, k, x0, v0, u, t - ta)
    else:
        s, kind, x0, v0, w, lag, ta, _ = args
        x, v, a = advance(int(kind), x0, v0, w, t - ta, lag)
    if which == 0:
        return s * x, s * v
    return sign * s * 1.0 * v, sign * s * 1.0 * a
