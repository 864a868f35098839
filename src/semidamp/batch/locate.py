"""Contact and release located inside a period, compiled: the rule of
:mod:`semidamp.sim.events` for the surface guard x = 0 (``_candidate``, ``_refine``,
``_newton``), operation for operation, on the held-input closed form."""

from __future__ import annotations

import math

from ._jit import borrowed
from .held import held_coefficients, held_eval
from .motion import HELD, fd

__all__ = ["candidate", "locate", "locate_with", "newton", "root_of"]

T_TOL = 1e-15
EPS = 2.220446049250313e-16


@borrowed
def candidate(s, x0, v0, a0, x1, v1, a1, dt):
    """1: a sign change of s·x over the interval, 2: a dip that may reach x = 0, 0: neither
    (``events._candidate`` for the surface guard on side s)."""
    h1 = s * x1
    d1 = s * v1
    if h1 < 0.0 or (h1 == 0.0 and d1 < 0.0):
        return 1
    d0 = s * v0
    if d0 < 0.0 < d1 and min(s * x0, h1) <= 2.0 * max(-d0, d1) * dt:
        return 2
    return 0


@borrowed
def newton(motion, args, kind, sign, a, b, fa, fb):
    """``events._newton`` on :func:`~semidamp.batch.motion.fd` of ``motion`` (held-input
    plant or speed-mode piece) with ``args``: root in [a, b], f(a) >= 0 > f(b)."""
    if fb == 0.0:
        return b
    if fa <= 0.0:
        return a
    t = b - fb * (b - a) / (fb - fa)
    for _ in range(100):
        f, df = fd(motion, args, kind, sign, t)
        if f == 0.0:
            return t
        if f > 0.0:
            a = t
        else:
            b = t
        step = f / df if df != 0.0 else math.inf
        tol = T_TOL + 2 * EPS * abs(t)
        if abs(step) <= tol:
            return min(max(t - step, a), b)
        t_new = t - step
        if not (a < t_new < b):
            t_new = 0.5 * (a + b)
            if b - a <= tol:
                return t_new
        t = t_new
    return t


@borrowed
def locate_with(motion, args, s, x0, v0, a0, x1, v1, a1, ta, tb):
    """The crossing time [s] of x = 0 out of side s in [ta, tb], or NaN
    (``first_crossing_between`` for the surface guard), on ``motion`` with ``args`` (see
    :mod:`~semidamp.batch.motion`) from (x0, ẋ0, ẍ0) at ta to (x1, ẋ1, ẍ1) at tb."""
    kind = candidate(s, x0, v0, a0, x1, v1, a1, tb - ta)
    if kind == 0:
        return math.nan
    ha, hb = s * x0, s * x1
    da, db = s * v0, s * v1
    if kind == 1:
        if ha <= 0.0 and da > 0.0:
            tm = newton(motion, args, 1, 1.0, ta, tb, da, db) if db < 0.0 else ta
            fa = ha if tm == ta else fd(motion, args, 0, 1.0, tm)[0]
            return newton(motion, args, 0, 1.0, tm, tb, fa, hb)
        return newton(motion, args, 0, 1.0, ta, tb, ha, hb)
    tm = newton(motion, args, 1, -1.0, ta, tb, -da, -db)           # the extremum of s·x
    hm = fd(motion, args, 0, 1.0, tm)[0]
    if hm >= 0.0:
        return math.nan
    return newton(motion, args, 0, 1.0, ta, tm, ha, hm)


@borrowed
def locate(s, M, c, k, x0, v0, a0, x1, v1, a1, u, ta, tb):
    """The crossing time [s] of x = 0 out of side s in [ta, tb], or NaN, for the
    held-input plant M ẍ + c ẋ + k x = u (:func:`locate_with`)."""
    return locate_with(HELD, (s, M, c, k, x0, v0, u, ta), s, x0, v0, a0, x1, v1, a1, ta, tb)


@borrowed
def root_of(which, M, c, k, ke, be, x0, v0, u, level, a, b):
    """A root in [a, b] (local times [s]) of one output of the held-input solution,
    bracketed by a sign change: which 0 is ẋ, 1 is Ḟ = k_e ẋ + b_e ẍ, 2 is
    F − level with F = k_e x + b_e ẋ. Newton safeguarded by bisection, ended where the
    output is zero to its rounding (8 ulp of the sum of its terms' magnitudes): where
    k_e ẋ + b_e ẍ cancels, that noise would keep Newton's steps above 4 ulp of t and
    leave the end to bisection, tens of iterations later."""
    fa = _out(which, M, c, k, ke, be, x0, v0, u, level, a)[0]
    fb = _out(which, M, c, k, ke, be, x0, v0, u, level, b)[0]
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    up = fa < 0.0
    t = 0.5 * (a + b)
    if fb != fa:                                 # (a caller's bracket may hold two equal values)
        ts = a - fa * ((b - a) / (fb - fa))      # the secant's root: one Newton step nearer than the midpoint
        if a < ts < b:
            t = ts
    for _ in range(200):
        f, df, scale = _out_scale(which, M, c, k, ke, be, x0, v0, u, level, t)
        if abs(f) <= 8.0 * EPS * scale:          # zero to rounding: a closer t is noise
            return t
        if (f < 0.0) == up:
            a = t
        else:
            b = t
        tol = 4 * EPS * max(abs(a), abs(b)) + 1e-300
        if b - a <= tol:
            return 0.5 * (a + b)
        t_new = t - f / df if df != 0.0 else 0.5 * (a + b)
        if not (a < t_new < b):
            t_new = 0.5 * (a + b)
        elif abs(t_new - t) <= tol:
            return t_new
        t = t_new
    return t


@borrowed
def _out(which, M, c, k, ke, be, x0, v0, u, level, t):
    x, v, acc = held_eval(M, c, k, x0, v0, u, t)
    jerk = (-c * acc - k * v) / M
    if which == 0:
        return v, acc
    if which == 1:
        return ke * v + be * acc, ke * acc + be * jerk
    return ke * x + be * v - level, ke * v + be * acc


@borrowed
def _out_scale(which, M, c, k, ke, be, x0, v0, u, level, t):
    """:func:`_out` at t, and the sum of the magnitudes of the terms of its output
    (the scale of its rounding)."""
    c0, c1, c2, c3, c4, c5 = held_coefficients(M, c, k, t)
    x, v = c0 * x0 + c1 * v0 + c2 * u, c3 * x0 + c4 * v0 + c5 * u
    acc = (u - c * v - k * x) / M
    jerk = (-c * acc - k * v) / M
    sx = abs(c0 * x0) + abs(c1 * v0) + abs(c2 * u)
    sv = abs(c3 * x0) + abs(c4 * v0) + abs(c5 * u)
    sa = (abs(u) + abs(c) * sv + abs(k) * sx) / M
    if which == 0:
        return v, acc, sv
    if which == 1:
        return ke * v + be * acc, ke * acc + be * jerk, abs(ke) * sv + abs(be) * sa
    return ke * x + be * v - level, ke * v + be * acc, abs(ke) * sx + abs(be) * sv + abs(level)
