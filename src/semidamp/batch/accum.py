"""Contact metrics accumulated on the fly, row by row, as the batched loop emits them.

The figures of :func:`semidamp.contact_metrics` on the rows and segments that the
scalar sampled loop logs, without keeping them: the loop calls :func:`interval` for
each pair of consecutive rows of a segment, then :func:`row` for the second row, and
:func:`event` at each contact or release (:func:`~semidamp.batch.figures.finish` writes
the figures at the end). Between rows the solution is the held-input closed form, on
which extrema, the settling crossing and the integrals are refined as
the dense refiner does on its series: Gauss–Legendre nodes for ∫(F − F_d)² dt, and
∫|F_c ẋ| dt = |F_c|·|Δx| on each side of a turning point. Grid peaks of F count only
where their topographic prominence is >= ``PROMINENCE`` · scale (a stack per contact
phase, the rule of :func:`~semidamp.analysis.peaks.prominent_peaks`).

The state of one run is a float array ``S`` (the slots below) and a stack. A run whose
figures hinge on a decision this scheme does not reproduce (a full stack, a prominence
between the running and the final threshold, a flat-topped peak, a velocity that may
turn twice inside one interval) is flagged in ``S[FALLBACK]``; the caller runs it on
the scalar path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..analysis.intervals import NODES, WEIGHTS
from ..analysis.metrics import PROMINENCE, SETTLING_BAND
from ._jit import borrowed
from .held import held_coefficients, held_eval
from .locate import root_of

__all__ = ["new_state", "begin_segment", "interval", "row", "event", "N_SLOTS", "N_OUT", "STACK"]

GL_NODES, GL_WEIGHTS = np.ascontiguousarray(NODES), np.ascontiguousarray(WEIGHTS)
_PROM, _BAND = PROMINENCE, SETTLING_BAND

# slots of S
(FD, NROWS, T_PREV, F_PREV, SEG_PREV, RES_T, RES_F, FSCALE, FINAL_F, ENERGY, SQ,
 TFC, VFC, NREL, FIRST_REL, LAST_CON, AIR, AIR_REL, PEAK, PEAK_T, POST, XMAX,
 PH_ON, PH_ROW, PH_F0, PH_GMAX, PH_GMAX_T, PH_RMAX, PH_RMAX_T,
 PL_VAL, PL_N, PL_T, PREV_D, PREV_D_SET, IM_L, IM_L_T, IM_R, IM_R_T, XIM,
 EXT_KIND, EXT_F, EXT_T, ST_ON, ST_T, ST_F, ST_SEG, ST_PEND, SETTLED, ST_ANY,
 NSTACK, UNDECIDED, CERT, FALLBACK, SEG, INCON, T_END, PH_T0, XIM_L, XP1, XP2, EXT_V0, EXT_V1) = range(62)
N_SLOTS = 62
#: Capacity of the prominence stack.
STACK = 64
_P, _R, _RT, _GAP, _LPROM, _DONE, _FLAT = range(7)


@njit(cache=True)
def new_state(fd):
    """A fresh state of a run with F_d = ``fd`` [N]: (S, stack)."""
    S = np.zeros(N_SLOTS)
    S[FD] = fd
    for i in (TFC, FIRST_REL, LAST_CON, AIR_REL, SETTLED, ST_T, PEAK_T, EXT_V1):
        S[i] = math.nan
    for i in (PEAK, POST, XMAX):
        S[i] = -math.inf
    S[CERT] = math.inf
    S[FSCALE] = fd
    S[SEG] = -1.0
    return S, np.zeros((STACK, 7))


@borrowed
def begin_segment(S, stack, contact, first_row_time):
    """Start a new segment (contact or free); closes a contact phase that ends here."""
    if S[PH_ON] == 1.0:
        _end_phase(S, stack)
    S[SEG] += 1.0
    S[INCON] = 1.0 if contact else 0.0
    if contact:
        if not math.isnan(S[TFC]):
            S[ST_ON] = 1.0
        S[PH_ON], S[PH_ROW] = 1.0, 0.0
        S[PH_GMAX], S[PH_RMAX] = -math.inf, -math.inf
        S[PL_N], S[PREV_D_SET] = 0.0, 0.0
        S[IM_R], S[IM_R_T] = -math.inf, math.nan
        S[XIM] = -math.inf
        stack[0, _P], stack[0, _GAP], stack[0, _DONE] = math.inf, math.inf, 1.0
        S[NSTACK], S[UNDECIDED] = 1.0, 0.0


@borrowed
def _end_phase(S, stack):
    S[PH_ON] = 0.0
    if S[PH_GMAX] > S[PEAK]:
        S[PEAK], S[PEAK_T] = S[PH_GMAX], S[PH_GMAX_T]
    if S[PH_RMAX] > S[PEAK]:
        S[PEAK], S[PEAK_T] = S[PH_RMAX], S[PH_RMAX_T]


@borrowed
def event(S, contact, t, v):
    """A located contact (``contact`` True) or release at t [s] with velocity v [m/s]."""
    if contact:
        if math.isnan(S[TFC]):
            S[TFC], S[VFC] = t, v
        S[LAST_CON] = t if math.isnan(S[LAST_CON]) else max(S[LAST_CON], t)
        if not math.isnan(S[AIR_REL]):
            S[AIR] += t - S[AIR_REL]
            S[AIR_REL] = math.nan
    elif not math.isnan(S[TFC]) and t >= S[TFC]:
        S[NREL] += 1.0
        if math.isnan(S[FIRST_REL]):
            S[FIRST_REL] = t
        if math.isnan(S[AIR_REL]):
            S[AIR_REL] = t


@borrowed
def interval(S, M, c, k, ke, be, t0, x0, v0, t1, x1, v1, u, u_right, nodes, hn):
    """One grid interval [t0, t1] [s] of the current segment: region M [kg], c = b + b_e
    [N·s/m], k = k_e [N/m], F = ke x + be ẋ, command u [N] held (``u_right``: the command
    logged at the end row, which the refiner's sign test reads); ``nodes`` holds the
    coefficient rows (c0..c5) of the 5 Gauss–Legendre nodes of a step hn [s], used
    where the interval is that long (to 1e-9)."""
    dt = t1 - t0
    fd = S[FD]
    a0 = (u - c * v0 - k * x0) / M
    a1 = (u - c * v1 - k * x1) / M
    table = nodes.shape[0] == 5 and abs(dt - hn) <= 1e-9 * hn
    if not table and (u != 0.0 or (S[ST_ON] == 1.0 and not (ke == 0.0 and be == 0.0))):
        # the coefficient rows at the 5 nodes of this shorter interval, once for both integrals
        Q = (held_coefficients(M, c, k, GL_NODES[0] * dt), held_coefficients(M, c, k, GL_NODES[1] * dt),
             held_coefficients(M, c, k, GL_NODES[2] * dt), held_coefficients(M, c, k, GL_NODES[3] * dt),
             held_coefficients(M, c, k, GL_NODES[4] * dt))
    else:
        z = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        Q = (z, z, z, z, z)                          # (not read)
    if u != 0.0:                                     # ∫|F_c ẋ| dt, split as the dense refiner splits
        gl, lo, hi, turn = 0.0, min(u * v0, u_right * v1), max(u * v0, u_right * v1), False
        for j in range(5):
            if table:
                vj = nodes[j, 3] * x0 + nodes[j, 4] * v0 + nodes[j, 5] * u
            else:
                q0, q1, q2, q3, q4, q5 = Q[j]
                vj = q3 * x0 + q4 * v0 + q5 * u
            pj = u * vj
            gl += GL_WEIGHTS[j] * abs(pj)
            lo, hi = min(lo, pj), max(hi, pj)
            turn = turn or vj * v0 < 0.0
        if hi > 0.0 and lo < 0.0:                    # cut at the turning point of x, if any
            if v0 * v1 < 0.0:
                ts = root_of(0, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt)
                xs = held_eval(M, c, k, x0, v0, u, ts)[0]
                S[ENERGY] += abs(u) * (abs(xs - x0) + abs(x1 - xs))
            else:
                S[ENERGY] += abs(u) * abs(x1 - x0)
                if turn:
                    S[FALLBACK] = max(S[FALLBACK], 1.0)     # ẋ turns twice inside
        else:
            S[ENERGY] += gl * dt
    if S[ST_ON] == 1.0:                              # ∫(F − F_d)² dt after the first contact
        acc = 0.0
        if ke == 0.0 and be == 0.0:
            for j in range(5):
                acc += GL_WEIGHTS[j] * (fd * fd)
        else:
            for j in range(5):              # F at node j from its F row (tight_step.nodes_of: the same sums)
                if table:
                    q0, q1, q2 = nodes[j, 0], nodes[j, 1], nodes[j, 2]
                    q3, q4, q5 = nodes[j, 3], nodes[j, 4], nodes[j, 5]
                else:
                    q0, q1, q2, q3, q4, q5 = Q[j]
                e = (ke * q0 + be * q3) * x0 + (ke * q1 + be * q4) * v0 + (ke * q2 + be * q5) * u - fd
                acc += GL_WEIGHTS[j] * (e * e)
        S[SQ] += acc * dt
    S[EXT_KIND] = 0.0
    if S[INCON] == 0.0:
        return
    S[IM_L], S[IM_L_T] = S[IM_R], S[IM_R_T]
    S[IM_R], S[IM_R_T] = -math.inf, math.nan
    df0, df1 = ke * v0 + be * a0, ke * v1 + be * a1
    if (df0 > 0.0 > df1) or (df0 < 0.0 < df1):     # an interior extremum of F
        ts = root_of(1, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt)
        xs, vs, _ = held_eval(M, c, k, x0, v0, u, ts)
        fs = ke * xs + be * vs
        S[EXT_KIND], S[EXT_F], S[EXT_T] = 1.0, fs, t0 + ts
        if df0 > 0.0:
            S[IM_R], S[IM_R_T] = fs, t0 + ts
    fe = ke * x1 + be * v1                           # F at the end: the row's F, or its left limit where
    if fe > S[IM_R]:                                 # ẋ jumps there (the ideal follower of speed mode)
        S[IM_R], S[IM_R_T] = fe, t1
    S[XIM_L], S[XIM] = S[XIM], -math.inf
    if v0 > 0.0 > v1:                                # an interior maximum of x
        ts = root_of(0, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt)
        S[XIM] = held_eval(M, c, k, x0, v0, u, ts)[0]
    S[EXT_V0], S[EXT_V1] = ke * x0 + be * v0, fe


@njit(cache=True, inline="always")
def jumps(fe, f):
    """Does F jump at a row: its left limit fe [N] and the row's F = f [N] differ by more
    than rounding (1e-12 relative; ``analysis.metrics.jumps``)? False when fe is NaN."""
    return abs(fe - f) > 1e-12 * max(abs(fe), abs(f))


@njit(cache=True, inline="always")
def band_left(fe, f, fd):
    """Is F's left limit fe [N] at a row out of the settling band while the row's F = f [N]
    is in it? Only where ẋ jumps at the row (the ideal follower of speed mode): F jumps into
    the band there, and the instant just before is out of it (``contact_metrics`` takes
    it so)."""
    band = _BAND * fd
    return abs(fe - fd) > band and abs(f - fd) <= band


@borrowed
def _settle(S, t, f, seg, M, c, k, ke, be, tr, xr, vr, u):
    """One point (a row, or an interior extremum) of the settling search; the interval
    that holds it starts at (tr, xr, vr) in region (M, c, k, ke, be) with u held."""
    fd = S[FD]
    band = _BAND * fd
    if abs(f - fd) > band:
        S[ST_T], S[ST_F], S[ST_SEG], S[ST_PEND], S[ST_ANY] = t, f, seg, 1.0, 1.0
        return
    if S[ST_PEND] == 1.0:
        S[ST_PEND] = 0.0
        ta, fa = S[ST_T], S[ST_F]
        S[SETTLED] = t
        if S[ST_SEG] == seg and t > ta:
            sgn = 1.0 if fa > fd else -1.0
            level = sgn * fd + band                  # sgn·F − level falls through 0
            a, b = ta - tr, t - tr
            xa, va, _ = held_eval(M, c, k, xr, vr, u, a)
            xb, vb, _ = held_eval(M, c, k, xr, vr, u, b)
            ga = sgn * (ke * xa + be * va) - level
            gb = sgn * (ke * xb + be * vb) - level
            if ga > 0.0 and gb <= 0.0:
                S[SETTLED] = tr + root_of(2, M, c, k, ke, be, xr, vr, u, sgn * level, a, b)


@borrowed
def row(S, stack, t, x, f, M, c, k, ke, be, tr, xr, vr, u):
    """A row at t [s] with x [m] and F_e = f [N], after the :func:`interval` that ends
    at it (which started at (tr, xr, vr) with u held in region M, c, k, ke, be)."""
    seg = S[SEG]
    fe = S[EXT_V1]                                   # F at the end of that interval, if F jumps at the row
    if not jumps(fe, f):
        fe = math.nan
    if S[NROWS] > 0.0:
        S[RES_T] = max(S[RES_T], t - S[T_PREV])
        if S[SEG_PREV] == seg:
            S[RES_F] = max(S[RES_F], abs(f - S[F_PREV]))
    S[NROWS] += 1.0
    S[FSCALE] = max(S[FSCALE], abs(f))
    S[FINAL_F] = f
    S[T_END] = t
    if S[ST_ON] == 1.0:
        if S[EXT_KIND] != 0.0:
            fd, band = S[FD], _BAND * S[FD]
            if abs(S[EXT_F] - fd) > band and abs(S[EXT_V0] - fd) <= band and abs(S[EXT_V1] - fd) <= band:
                S[FALLBACK] = max(S[FALLBACK], 2.0)                    # an excursion out of the band between two rows
            _settle(S, S[EXT_T], S[EXT_F], seg, M, c, k, ke, be, tr, xr, vr, u)
        if S[INCON] == 1.0 and band_left(fe, f, S[FD]):
            _settle(S, t, fe, seg, M, c, k, ke, be, tr, xr, vr, u)    # out just before t: settled at t
        _settle(S, t, f, seg, M, c, k, ke, be, tr, xr, vr, u)
    S[EXT_V1] = math.nan                             # read once: by the row after its interval
    S[EXT_KIND] = 0.0
    S[T_PREV], S[F_PREV], S[SEG_PREV] = t, f, seg
    if S[INCON] == 0.0:
        return
    # ---- a contact phase: grid maxima, re-contact jump, prominent peaks ----
    S[XMAX] = max(S[XMAX], x)
    n = S[PH_ROW]
    S[PH_ROW] = n + 1.0
    # a grid maximum of x at the previous row: the interior maxima beside it count
    if n >= 2.0 and S[XP2] < S[XP1] > x:
        S[XMAX] = max(S[XMAX], S[XIM_L], S[XIM])
    S[XP2], S[XP1] = S[XP1], x
    if n == 0.0:
        S[PH_F0], S[PH_T0] = f, t
    elif n == 1.0 and S[PH_T0] > S[TFC] and S[PH_F0] > f:
        S[POST] = max(S[POST], S[PH_F0])             # a later re-contact's jump that falls
    if fe > S[PH_GMAX]:                              # the left limit at this row (a jump), then the row
        S[PH_GMAX], S[PH_GMAX_T] = fe, t
    if f > S[PH_GMAX]:
        S[PH_GMAX], S[PH_GMAX_T] = f, t
    thr = _PROM * S[FSCALE]
    if S[PL_N] > 0.0 and f == S[PL_VAL]:
        S[PL_N] += 1.0
    else:
        if S[PL_N] > 0.0 and S[PREV_D_SET] == 1.0 and S[PREV_D] < S[PL_VAL] > f:
            _push_peak(S, stack, thr)
        if S[PL_N] > 0.0:
            S[PREV_D], S[PREV_D_SET] = S[PL_VAL], 1.0
        S[PL_VAL], S[PL_N], S[PL_T] = f, 1.0, t
    _sample(S, stack, f, thr)


@borrowed
def _push_peak(S, stack, thr):
    P = S[PL_VAL]
    R, RT = P, S[PL_T]
    flat = S[PL_N] > 1.0
    if not flat:                                     # the refined value: the intervals beside the row
        if S[IM_L] > R:
            R, RT = S[IM_L], S[IM_L_T]
        if S[IM_R] > R:
            R, RT = S[IM_R], S[IM_R_T]
    n = int(S[NSTACK])
    acc = math.inf
    while stack[n - 1, _P] <= P:                     # lower peaks are no barrier
        acc = min(acc, stack[n - 1, _GAP])
        if stack[n - 1, _DONE] == 0.0:
            S[UNDECIDED] -= 1.0
        n -= 1
    left = min(stack[n - 1, _GAP], acc)
    stack[n - 1, _GAP] = left
    if n >= STACK:
        n = _compact(S, stack, n)
        if n >= STACK:
            S[FALLBACK] = max(S[FALLBACK], 3.0)
            S[NSTACK] = n
            return
    stack[n, _P], stack[n, _R], stack[n, _RT], stack[n, _GAP] = P, R, RT, math.inf
    stack[n, _LPROM] = P - left
    stack[n, _FLAT] = 1.0 if flat else 0.0
    if P - left >= thr:
        stack[n, _DONE] = 0.0
        S[UNDECIDED] += 1.0
    else:
        stack[n, _DONE] = 1.0
    S[NSTACK] = n + 1


@borrowed
def _compact(S, stack, n):
    """Drop decided entries whose refined value is below the phase's best so far (they
    cannot raise it), their gaps merged into the entry before; returns the new size."""
    j = 1
    for i in range(1, n):
        if stack[i, _DONE] == 1.0 and stack[i, _R] <= S[PH_RMAX]:
            stack[j - 1, _GAP] = min(stack[j - 1, _GAP], stack[i, _GAP])
            continue
        if j != i:
            for col in range(stack.shape[1]):        # (a slice copy would allocate a temporary)
                stack[j, col] = stack[i, col]
        j += 1
    return j


@borrowed
def _sample(S, stack, y, thr):
    n = int(S[NSTACK])
    stack[n - 1, _GAP] = min(stack[n - 1, _GAP], y)
    if S[UNDECIDED] == 0.0:
        return
    for i in range(1, n):
        if stack[i, _DONE] != 0.0:
            continue
        P = stack[i, _P]
        if y > P:                                    # a higher sample ends the right scan
            stack[i, _DONE] = 1.0
            S[UNDECIDED] -= 1.0
        elif y <= P - thr:                           # prominent: both sides drop by thr
            stack[i, _DONE] = 1.0
            S[UNDECIDED] -= 1.0
            S[CERT] = min(S[CERT], stack[i, _LPROM], P - y)
            if stack[i, _FLAT] == 1.0:
                S[FALLBACK] = max(S[FALLBACK], 4.0)  # a flat top: refined at its middle
            R, RT = stack[i, _R], stack[i, _RT]
            if R > S[PH_RMAX]:
                S[PH_RMAX], S[PH_RMAX_T] = R, RT
            if RT > S[TFC]:
                S[POST] = max(S[POST], R)


#: The number of figures a run writes (:func:`semidamp.batch.figures.finish`, its order).
N_OUT = 18
