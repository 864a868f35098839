"""Locating guard crossings on a dense solution, including grazes.

Between two grid points a crossing is found either by a sign change of the guard g, or
by a local extremum of g that reaches the other side: the grid is always finer than
a quarter of the fastest time scale, so ġ changes sign at most once per interval, and
a contact shorter than the grid step is still found through its extremum.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..guards import Guard

__all__ = ["find_first_crossing", "first_crossing_between", "may_cross", "guard_checks"]

#: Absolute tolerance on event times [s].
T_TOL = 1e-15
EPS = float(np.finfo(float).eps)


def _newton(fd: Callable[[float], tuple[float, float]], a: float, b: float,
            fa: float | None = None, fb: float | None = None) -> float:
    """Root of f in [a, b] with f(a) >= 0 > f(b) (or f(b) == 0): Newton on (f, f'),
    safeguarded by bisection. Converges in a few evaluations where Brent needs tens.
    Known end values ``fa``, ``fb`` save two evaluations."""
    if fa is None:
        fa = fd(a)[0]
    if fb is None:
        fb = fd(b)[0]
    if fb == 0.0:
        return b
    if fa <= 0.0:
        return a
    t = b - fb * (b - a) / (fb - fa)  # secant start
    for _ in range(100):
        f, df = fd(t)
        if f == 0.0:
            return t
        if f > 0.0:
            a = t
        else:
            b = t
        step = f / df if df != 0.0 else math.inf
        tol = T_TOL + 2 * EPS * abs(t)
        if abs(step) <= tol:
            # converged (the step is below rounding: t - step may round back onto t)
            return min(max(t - step, a), b)
        t_new = t - step
        if not (a < t_new < b):
            t_new = 0.5 * (a + b)
            if b - a <= tol:
                return t_new
        t = t_new
    return t


def _root(f: Callable[[float], float], a: float, b: float) -> float:
    fa, fb = f(a), f(b)
    if fb == 0.0:
        return b
    if fa * fb > 0.0:  # pragma: no cover - guarded by callers
        return b
    from scipy.optimize import brentq  # imported where used: import semidamp stays light
    return brentq(f, a, b, xtol=T_TOL, rtol=4 * EPS, maxiter=200)


def guard_checks(guards: Sequence[Guard], signs: Sequence[int]) -> list[tuple[float, float, float, float, int]]:
    """(c_x, c_v, c_0, band, sign) per guard, for :func:`may_cross`."""
    return [(g.cx, g.cv, g.c0, g.band, s) for g, s in zip(guards, signs)]


def _candidate(cx, cv, c0, band, s, x0, v0, a0, x1, v1, a1, dt) -> int:
    """1: a sign change of s·g + band over the interval, 2: an extremum that the
    derivative bound lets reach the boundary (ġ is monotone across an interval of the
    fine grid, so a dip beyond the bound stays inside), 0: neither."""
    h1 = s * (cx * x1 + cv * v1 + c0) + band
    d1 = s * (cx * v1 + cv * a1)
    if h1 < 0.0 or (h1 == 0.0 and d1 < 0.0):
        return 1
    d0 = s * (cx * v0 + cv * a0)
    if d0 < 0.0 < d1 and min(s * (cx * x0 + cv * v0 + c0) + band, h1) <= 2.0 * max(-d0, d1) * dt:
        return 2
    return 0


def may_cross(checks, x0: float, v0: float, a0: float, x1: float, v1: float, a1: float, dt: float) -> bool:
    """Scalar pre-check of one interval: True unless :func:`find_first_crossing` is sure
    to find nothing in it (same conditions, on Python floats)."""
    for cx, cv, c0, band, s in checks:
        if _candidate(cx, cv, c0, band, s, x0, v0, a0, x1, v1, a1, dt):
            return True
    return False


def _refine(g: Guard, s: int, ta: float, tb: float, ha: float, hb: float, da: float, db: float,
            crossing: bool, evaluate: Callable[[float], tuple[float, float, float]]) -> float | None:
    """The crossing time of guard g (side s) in [ta, tb] (a sign change when
    ``crossing``, else a dip), or None for a dip that stays inside. ``ha``, ``hb`` are
    s·g + band and ``da``, ``db`` its derivative at the ends (known: no evaluation)."""
    band = g.band

    def hder(t: float) -> float:
        _, v, a = evaluate(t)
        return s * (g.cx * v + g.cv * a)

    def hboth(t: float) -> tuple[float, float]:
        x, v, a = evaluate(t)
        return s * (g.cx * x + g.cv * v + g.c0) + band, s * (g.cx * v + g.cv * a)

    def extremum(a: float, b: float, rising: bool, fa: float, fb: float) -> float:
        """The zero of ġ in [a, b] (ġ(a) = fa, ġ(b) = fb); Newton on (ġ, g̈) for a
        position guard (g̈ = c_x ẍ), Brent otherwise."""
        if g.cv == 0.0:
            sign = -1.0 if rising else 1.0            # _newton wants f(a) >= 0 > f(b)

            def fd(t: float) -> tuple[float, float]:
                _, v, acc = evaluate(t)
                return sign * s * g.cx * v, sign * s * g.cx * acc
            return _newton(fd, a, b, sign * fa, sign * fb)
        return _root(hder, a, b)

    if crossing:
        if ha <= 0.0 and da > 0.0:
            # starts on the boundary moving inwards: the crossing is the one after the
            # extremum, not the starting point
            tm = extremum(ta, tb, False, da, db) if db < 0.0 else ta
            return _newton(hboth, tm, tb, None if tm != ta else ha, hb)
        return _newton(hboth, ta, tb, ha, hb)
    tm = extremum(ta, tb, True, da, db)    # the extremum of g inside the interval
    hm = hboth(tm)[0]
    if hm >= 0.0:
        return None                        # a dip that stays inside the region
    return _newton(hboth, ta, tm, ha, hm)


def first_crossing_between(ta: float, tb: float, x0: float, v0: float, a0: float, x1: float, v1: float,
                           a1: float, guards: Sequence[Guard], signs: Sequence[int],
                           evaluate: Callable[[float], tuple[float, float, float]]) -> tuple[float, int] | None:
    """:func:`find_first_crossing` on one interval [ta, tb], on Python floats."""
    best: tuple[float, int] | None = None
    for gi, (g, s) in enumerate(zip(guards, signs)):
        kind = _candidate(g.cx, g.cv, g.c0, g.band, s, x0, v0, a0, x1, v1, a1, tb - ta)
        if not kind:
            continue
        ha = s * (g.cx * x0 + g.cv * v0 + g.c0) + g.band
        hb = s * (g.cx * x1 + g.cv * v1 + g.c0) + g.band
        da, db = s * (g.cx * v0 + g.cv * a0), s * (g.cx * v1 + g.cv * a1)
        te = _refine(g, s, ta, tb, ha, hb, da, db, kind == 1, evaluate)
        if te is not None and (best is None or te < best[0]):
            best = (float(te), gi)
    return best


def find_first_crossing(times: np.ndarray, X: np.ndarray, V: np.ndarray, Acc: np.ndarray,
                        guards: Sequence[Guard], signs: Sequence[int],
                        evaluate: Callable[[float], tuple[float, float, float]],
                        ) -> tuple[float, int] | None:
    """Earliest crossing of any guard out of its region, on a grid with a dense solution.

    A guard with a dead band counts as crossed where ``sign·g = −band``.

    Parameters
    ----------
    times : ndarray, shape (n,)
        Grid times [s], increasing.
    X, V, Acc : ndarray, shape (n,)
        Position [m], velocity [m/s] and acceleration [m/s²] at the grid.
    guards : sequence of Guard
    signs : sequence of int
        Current region sign of each guard (+1: g >= 0).
    evaluate : callable
        ``evaluate(t) -> (x, ẋ, ẍ)`` on the dense solution inside the grid span.

    Returns
    -------
    (t_event, guard_index) or None
    """
    best: tuple[float, int] | None = None
    for gi, (g, s) in enumerate(zip(guards, signs)):
        band = g.band
        h = s * (g.cx * X + g.cv * V + g.c0) + band
        hd = s * (g.cx * V + g.cv * Acc)
        cross = (h[1:] < 0.0) | ((h[1:] == 0.0) & (hd[1:] < 0.0))
        dip = (hd[:-1] < 0.0) & (hd[1:] > 0.0) & ~cross
        # a dip cannot reach the boundary when the derivative bound says so (ġ is
        # monotone across an interval of the fine grid): skip those without a search
        dt = np.diff(times)
        reach = 2.0 * np.maximum(np.abs(hd[:-1]), np.abs(hd[1:])) * dt
        dip &= np.minimum(h[:-1], h[1:]) <= reach
        cand = np.flatnonzero(cross | dip)
        if best is not None:
            cand = cand[times[cand] < best[0]]
        for j in cand:
            te = _refine(g, s, float(times[j]), float(times[j + 1]), float(h[j]), float(h[j + 1]),
                         float(hd[j]), float(hd[j + 1]), bool(cross[j]), evaluate)
            if te is None:
                continue
            if best is None or te < best[0]:
                best = (float(te), gi)
            break
    return best
