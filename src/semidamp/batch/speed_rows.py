"""The rows and intervals of the speed-mode loop (:mod:`~semidamp.batch.speed`), compiled:
:mod:`~semidamp.batch.accum`'s functions on the closed-form pieces of
:mod:`~semidamp.batch.speed_pieces`, and the flag for two peaks of F that tie to rounding.

An interval is held open from its first row (:func:`open_row`, the array ``R``: t, x, ẋ,
kind, w, F_c, τ) to the row that ends it (:func:`close`): its integrals and extrema on
the piece's held-input form, ∫|F_c ẋ| dt with the held command F_c, and the row.
"""

from __future__ import annotations

import math

from . import accum as A
from ._jit import borrowed
from .speed_pieces import LAG, energy, held_form, node_table

__all__ = ["TIE", "row", "tie", "end_phase", "close", "open_row"]

#: Peaks closer than this (relative) tie: see :func:`tie`.
TIE = 1e-12


@borrowed
def row(S, stack, t, x, v, ke, be, M, c, k, tr, xr, vr, uh):
    """``accum.row``; a row at the time of the previous row of the same contact phase
    (a segment that changes dynamics, a piece of zero length) is not a second grid
    point of the phase (the metrics drop repeated times there)."""
    if S[A.INCON] == 1.0 and S[A.PH_ROW] > 0.0 and t == S[A.T_PREV]:
        S[A.INCON] = 0.0
        A.row(S, stack, t, x, ke * x + be * v, M, c, k, ke, be, tr, xr, vr, uh)
        S[A.INCON] = 1.0
        return
    r0, rt0 = S[A.PH_RMAX], S[A.PH_RMAX_T]
    A.row(S, stack, t, x, ke * x + be * v, M, c, k, ke, be, tr, xr, vr, uh)
    if S[A.PH_RMAX] != r0:
        tie(S, r0, rt0, S[A.PH_RMAX], S[A.PH_RMAX_T])


@borrowed
def tie(S, a, ta, b, tb):
    """Flag two peaks of F at different times that tie to rounding (``peak_time_s``
    then hinges on the last bit of each refinement: the scalar path decides)."""
    if a > -math.inf and ta != tb and abs(b - a) <= TIE * abs(b):
        S[A.FALLBACK] = max(S[A.FALLBACK], 6.0)


@borrowed
def end_phase(S):
    """Before ``accum`` closes a contact phase: does its best peak tie the run's so far?"""
    if S[A.PH_ON] == 1.0:
        best, t = (S[A.PH_RMAX], S[A.PH_RMAX_T]) if S[A.PH_RMAX] > S[A.PH_GMAX] else (S[A.PH_GMAX], S[A.PH_GMAX_T])
        tie(S, S[A.PEAK], S[A.PEAK_T], best, t)


@borrowed
def close(S, stack, R, t, x, v, v_row, fc, ke, be, nd_lag, nd_free, T, scratch):
    """A row at t [s] that ends the open interval (started at the row held in R:
    t, x, ẋ, kind, w, F_c, τ): its integrals and extrema up to (x [m], ẋ = v [m/s]), and
    the row's figures at ẋ = v_row [m/s] (the ideal follower's velocity jumps there)."""
    rt, rx, rv, kind, w, rfc, lag = R[0], R[1], R[2], int(R[3]), R[4], R[5], R[6]
    M, c, k, uh = held_form(kind, w, lag)
    if t > rt:                                   # (an interval of zero length adds nothing)
        dt, hn = t - rt, T
        nd = nd_lag if kind == LAG else nd_free
        if not abs(dt - T) <= 1e-9 * T:          # a piece shorter than the period
            node_table(kind, lag, dt, scratch)
            nd, hn = scratch, dt
        e, fb = S[A.ENERGY], S[A.FALLBACK]
        A.interval(S, M, c, k, ke, be, rt, rx, rv, t, x, v, uh, uh, nd, hn)
        S[A.ENERGY], S[A.FALLBACK] = e, fb      # the plant's input is not F_c: ∫|F_c ẋ| is ours
        energy(S, M, c, k, ke, be, rx, rv, x, v, uh, rfc, fc, dt, nd)
    row(S, stack, t, x, v_row, ke, be, M, c, k, rt, rx, rv, uh)


@borrowed
def open_row(R, t, x, v, kind, w, fc):
    """Hold the first row of the next interval: t [s], x [m], ẋ [m/s], its piece (kind,
    w) and the command F_c [N] logged there."""
    R[0], R[1], R[2], R[3], R[4], R[5] = t, x, v, kind, w, fc
