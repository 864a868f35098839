"""The robot's velocity response in the speed-mode loop, compiled: the closed-form pieces of
:mod:`semidamp.sim.velocity` on floats, and contact/release located on them.

Over one period the robot's velocity follows the held reference v_r through an
acceleration-limited ramp (v̇ = ±a) and then the first-order lag (τ v̇ = v_r − v) or, with
τ = 0, a constant velocity (:func:`pieces`, ``velocity_pieces``); each piece is propagated
by :func:`advance` (``sim.velocity.advance``, the same operations), and a crossing of
x = 0 is located on that same closed form by the rule of ``sim.events`` (:func:`locate_piece`),
so the event times are the scalar loop's to the bit. For the metrics a piece is also the
held-input plant M ẍ + c ẋ + k x = u of :mod:`~semidamp.batch.held` (:func:`held_form`)
with its node table (:func:`node_table`), and ∫|F_c ẋ| dt over it (:func:`energy`).
"""

from __future__ import annotations

import math

from . import accum as A
from ._jit import borrowed
from .held import held_eval
from .locate import locate_with, root_of
from .motion import CONST, LAG, PIECE, RAMP, accel, advance

__all__ = ["CONST", "RAMP", "LAG", "advance", "accel", "pieces", "held_form", "node_table", "locate_piece", "energy"]


@borrowed
def pieces(v, v_ref, lag, acc, dt):
    """``sim.velocity.velocity_pieces``: (n, kind₀, w₀, d₀, kind₁, w₁, d₁)."""
    n, k0, w0, d0 = 0, 0, 0.0, 0.0
    gap = v_ref - v
    if math.isfinite(acc):
        over = abs(gap) - acc * lag if lag > 0 else abs(gap)
        t_sat = over / acc if over > 0.0 else 0.0      # (divide only then: the same t_sat, the same test)
        if t_sat > 0:
            d = min(t_sat, dt)
            n, k0, w0, d0 = 1, RAMP, math.copysign(acc, gap), d
            dt -= d
    if dt > 0:
        k1, w1 = (LAG, v_ref) if lag > 0 else (CONST, 0.0)
        if n == 0:
            return 1, k1, w1, dt, 0, 0.0, 0.0
        return 2, k0, w0, d0, k1, w1, dt
    return n, k0, w0, d0, 0, 0.0, 0.0


@borrowed
def locate_piece(s, kind, x0, v0, a0, x1, v1, a1, w, lag, ta, tb):
    """The crossing time [s] of x = 0 out of side s in the piece [ta, tb], or NaN: the
    rule of ``events.first_crossing_between`` (:func:`~semidamp.batch.locate.locate_with`)
    on the piece's closed form, as the scalar loop evaluates it (:func:`advance`), so the
    event times are its own to the bit."""
    return locate_with(PIECE, (s, float(kind), x0, v0, w, lag, ta, 0.0), s, x0, v0, a0, x1, v1, a1, ta, tb)


@borrowed
def held_form(kind, w, lag):
    """(M [kg], c [N·s/m], k [N/m], u [N]) of the held-input plant M ẍ + c ẋ + k x = u
    equal to a piece with w = v_r [m/s] or ±a [m/s²] and lag τ [s]."""
    if kind == CONST:
        return 1.0, 0.0, 0.0, 0.0
    if kind == RAMP:
        return 1.0, 0.0, 0.0, w
    return lag, 1.0, 0.0, w


@borrowed
def node_table(kind, lag, h, out):
    """The rows (c0..c5) of ``held_coefficients`` of a piece at the 5 Gauss–Legendre
    nodes of a step h [s] (``accum.interval``'s table), in the piece's own closed form."""
    for j in range(5):
        s = A.GL_NODES[j] * h
        if kind == LAG:                  # x = x0 + τ(1−e) v0 + (s − τ(1−e)) v_r, ẋ = e v0 + (1−e) v_r
            g = -math.expm1(-s / lag)    # 1 − e, e = exp(−s/τ)
            out[j, 0], out[j, 1], out[j, 2] = 1.0, lag * g, s - lag * g
            out[j, 3], out[j, 4], out[j, 5] = 0.0, 1.0 - g, g
        else:                            # x = x0 + s v0 + s²/2 a, ẋ = v0 + s a
            out[j, 0], out[j, 1], out[j, 2] = 1.0, s, 0.5 * s * s
            out[j, 3], out[j, 4], out[j, 5] = 0.0, 1.0, s


@borrowed
def energy(S, M, c, k, ke, be, x0, v0, x1, v1, uh, fc, fc_right, dt, nodes):
    """∫|F_c ẋ| dt [J] over one interval of length dt [s] with F_c = ``fc`` [N] held while
    the robot moves as the held-input plant (M, c, k, uh) (``nodes``: its table for dt);
    ``fc_right`` is the command logged at the end row. The split rule of
    ``accum.interval`` (and of the dense refiner), with F_c apart from the plant's input."""
    if fc == 0.0:
        return
    p0, p1 = fc * v0, fc_right * v1
    pos, neg = p0 > 0.0 or p1 > 0.0, p0 < 0.0 or p1 < 0.0
    gl, turn = 0.0, False
    for j in range(5):
        vj = nodes[j, 3] * x0 + nodes[j, 4] * v0 + nodes[j, 5] * uh
        pj = fc * vj
        gl += A.GL_WEIGHTS[j] * abs(pj)
        pos, neg, turn = pos or pj > 0.0, neg or pj < 0.0, turn or vj * v0 < 0.0
    if pos and neg:                              # cut at the turning point of x, if any
        if v0 * v1 < 0.0:
            ts = root_of(0, M, c, k, ke, be, x0, v0, uh, 0.0, 0.0, dt)
            xs = held_eval(M, c, k, x0, v0, uh, ts)[0]
            S[A.ENERGY] += abs(fc) * (abs(xs - x0) + abs(x1 - xs))
        else:
            S[A.ENERGY] += abs(fc) * abs(x1 - x0)
            if turn:
                S[A.FALLBACK] = max(S[A.FALLBACK], 1.0)     # ẋ turns twice inside
    else:
        S[A.ENERGY] += gl * dt
