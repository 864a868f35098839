"""The sampled force loop's approach to the surface, for many runs in lock-step (SIMD).

Most periods of a sweep are spent before the first contact: 77 % of those of the
seeded set of ``tests/test_batch.py``. There a plain period of the tight loop
(:func:`~semidamp.batch.tight.tight` with :func:`~semidamp.batch.tight_step.plain`)
does little besides the law and the exact step, and the per-run loop is bound by that
chain's latency (12.8 ns a period, with or without the metrics). Here :data:`LANES`
runs in their approach are held side by side, each value of that loop in a row of
``LANES`` floats, and :func:`_pass` computes one such period of every lane in one loop
without branches, which LLVM vectorises: the same operations in the same order (no
fastmath), so every figure and status equals :func:`~semidamp.batch.sampled.run_serial`'s
to the bit.

A lane's period is taken only if it is a plain period of free motion before the first
contact (no settling search yet, ẋ and ẍ keep their signs, so ∫|F_c ẋ| dt is
|F_c||Δx|, and no crossing is possible in the step). Any other period is left to the
per-run code (:func:`~semidamp.batch.sampled.drive`): one period, after which the lane
takes the run back if it is still approaching, or the whole rest of the run once it
has met :data:`_FLAGS` such periods or left its approach; the lane then takes the next
run. When fewer than :data:`_DRAIN` lanes are live, the rest run on the per-run code.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import accum as A
from ._jit import borrowed
from .sampled import (DONE, Q_H, Q_HAS, Q_K, Q_KSTOP, Q_M, Q_RT, Q_RU, Q_RV, Q_RX, Q_S0, Q_SIZE, Q_U, Q_V, Q_X,
                      close, drive, region, setup)

__all__ = ["run_lanes", "LANES"]

#: Runs side by side (a multiple of the widest vector, 8 doubles).
LANES = 16
_B = LANES
_NPOLY = 3          # coefficients of p(t) a lane evaluates (x_d of degree <= 2); rows with more run alone
_FLAGS = 8          # periods a run may leave to the per-run code (not counting the ends of the
                    # tight loop's stretches of 65,536 periods) before it runs there to its end
_DRAIN = LANES // 4

# rows of the lane table F (field i of lane j at i * LANES + j): what a period changes,
# then what it only reads
(_K, _X, _V, _U, _RT, _RX, _RV, _RU, _EN, _REST, _RESF, _NROWS, _TPREV, _FPREV, _SEGPREV, _FLAG,
 _KSTOP, _T, _SEG, _FSCALE, _C, _LIMIT, _H, _HTOL, _H2, _C00, _C01, _C02, _C10, _C11, _C12, _KP1, _KD,
 _POLY) = (i * _B for i in range(34))
_NF = _POLY // _B + _NPOLY


@borrowed
def _approaching(p, S, Q):
    """Can the lanes take this run's next period? (free, before the first contact, one
    sub-step a period, p(t) of at most :data:`_NPOLY` terms)"""
    return Q[Q_S0] < 0.0 and S[A.ST_ON] == 0.0 and Q[Q_M] == 1.0 and p[17] <= _NPOLY


@borrowed
def _put(F, j, p, S, Q, CF):
    """Lane j takes the run's state (``drive`` returned READY in its free region)."""
    F[_K + j], F[_X + j], F[_V + j], F[_U + j] = Q[Q_K], Q[Q_X], Q[Q_V], Q[Q_U]
    F[_RT + j], F[_RX + j], F[_RV + j], F[_RU + j] = Q[Q_RT], Q[Q_RX], Q[Q_RV], Q[Q_RU]
    F[_FLAG + j] = 0.0
    F[_EN + j], F[_REST + j], F[_RESF + j], F[_NROWS + j] = S[A.ENERGY], S[A.RES_T], S[A.RES_F], S[A.NROWS]
    F[_TPREV + j], F[_FPREV + j], F[_SEGPREV + j] = S[A.T_PREV], S[A.F_PREV], S[A.SEG_PREV]
    h = Q[Q_H]
    F[_KSTOP + j], F[_T + j], F[_SEG + j], F[_FSCALE + j] = Q[Q_KSTOP], p[9], S[A.SEG], S[A.FSCALE]
    c = region(p, -1.0)[3]                           # the free region's c = b + b_e (b_e = 0)
    F[_C + j], F[_LIMIT + j], F[_H + j], F[_HTOL + j], F[_H2 + j] = c, p[13], h, 1e-9 * h, 2.0 * h
    for i in range(6):
        F[_C00 + i * _B + j] = CF[0, i]
    F[_KP1 + j], F[_KD + j] = -p[15], -p[16]
    n = int(p[17])
    for i in range(_NPOLY):
        F[_POLY + i * _B + j] = p[18 + i] if i < n else 0.0   # leading zeros: the same Horner sums


@borrowed
def _take(F, j, S, Q):
    """Write lane j's values back into its run's state (``tight_step.store`` of a free period)."""
    Q[Q_K], Q[Q_X], Q[Q_V], Q[Q_U] = F[_K + j], F[_X + j], F[_V + j], F[_U + j]
    Q[Q_RT], Q[Q_RX], Q[Q_RV], Q[Q_RU] = F[_RT + j], F[_RX + j], F[_RV + j], F[_RU + j]
    S[A.ENERGY], S[A.RES_T], S[A.RES_F], S[A.NROWS] = F[_EN + j], F[_REST + j], F[_RESF + j], F[_NROWS + j]
    S[A.T_PREV], S[A.F_PREV], S[A.SEG_PREV] = F[_TPREV + j], F[_FPREV + j], F[_SEGPREV + j]
    S[A.FINAL_F], S[A.T_END] = F[_FPREV + j], F[_TPREV + j]


@njit(cache=True, error_model="numpy")
def _pass(F):
    """Periods of every lane in lock-step until some lane meets one it cannot take:
    each a period of ``tight.tight`` in free motion (its law, ``plain``'s operations on a
    free plain period, the step and its crossing test, in their order), or, for a lane
    that cannot take it, nothing but ``F[_FLAG]`` set (a lane already flagged is idle).
    Returns the lane-periods taken."""
    taken = 0
    while True:
        flags, active = 0, 0
        for j in range(_B):
            k, x, v, u_old = F[_K + j], F[_X + j], F[_V + j], F[_U + j]
            rt, rx, rv, ru = F[_RT + j], F[_RX + j], F[_RV + j], F[_RU + j]
            c, h, seg = F[_C + j], F[_H + j], F[_SEG + j]
            t = k * F[_T + j]
            f = 0.0 * x + 0.0 * v                                  # F = k_e x + b_e ẋ, free
            acc = 0.0                                               # the law, free: eq. (3)
            for i in range(_NPOLY - 1, -1, -1):
                acc = acc * t + F[_POLY + i * _B + j]
            u = acc + F[_KP1 + j] * x + F[_KD + j] * v + 0.0 * f
            # plain's tests: a previous row one step back, no turn of ẋ, ẍ of one sign, strictly
            # (∫|F_c ẋ| dt = |F_c||Δx|; plain also takes a zero of ẍ at an end: such a period runs
            # there, to the same bits); x < 0 (the law's free side); and |F| within the scale,
            # which plain would raise but a lane does not carry (_take writes no scale back)
            dt = t - rt
            m0 = ru - c * rv - 0.0 * rx
            m1 = ru - c * v - 0.0 * x
            idle = F[_FLAG + j] != 0.0
            bad = idle | (abs(dt - h) > F[_HTOL + j]) | (abs(f) > F[_FSCALE + j])
            bad = bad | (rv * v < 0.0) | ((ru != 0.0) & (not ((rv * v > 0.0) & (m0 * m1 > 0.0))))
            bad = bad | (x >= 0.0) | (k >= F[_KSTOP + j]) | (F[_NROWS + j] == 0.0)
            e_add = abs(ru) * abs(x - rx) if ru != 0.0 else 0.0
            res_t = max(F[_REST + j], t - F[_TPREV + j])
            res_f = max(F[_RESF + j], abs(f - F[_FPREV + j])) if F[_SEGPREV + j] == seg else F[_RESF + j]
            # the step, and tight's test for a possible crossing in it (s0 = −1)
            x1 = F[_C00 + j] * x + F[_C01 + j] * v + F[_C02 + j] * u
            v1 = F[_C10 + j] * x + F[_C11 + j] * v + F[_C12 + j] * u
            limit = F[_LIMIT + j]
            s0 = -1.0
            bad = bad | (s0 * x1 <= 0.0) | (not ((-limit <= x1) & (x1 <= limit)))
            bad = bad | ((s0 * v < 0.0) & (0.0 < s0 * v1)
                         & (min(s0 * x, s0 * x1) <= F[_H2 + j] * max(-s0 * v, s0 * v1)))
            ok = not bad
            active += 0 if idle else 1
            flags += 0 if (ok or idle) else 1
            taken += 1 if ok else 0
            F[_FLAG + j] = 0.0 if ok else 1.0
            F[_K + j] = k + 1.0 if ok else k
            F[_X + j] = x1 if ok else x
            F[_V + j] = v1 if ok else v
            F[_U + j] = u if ok else u_old
            F[_RT + j] = t if ok else rt
            F[_RX + j] = x if ok else rx
            F[_RV + j] = v if ok else rv
            F[_RU + j] = u if ok else ru
            F[_EN + j] = F[_EN + j] + e_add if ok else F[_EN + j]
            F[_REST + j] = res_t if ok else F[_REST + j]
            F[_RESF + j] = res_f if ok else F[_RESF + j]
            F[_NROWS + j] = F[_NROWS + j] + 1.0 if ok else F[_NROWS + j]
            F[_TPREV + j] = t if ok else F[_TPREV + j]
            F[_FPREV + j] = f if ok else F[_FPREV + j]
            F[_SEGPREV + j] = seg if ok else F[_SEGPREV + j]
        if flags > 0 or active == 0:
            return taken


@borrowed
def _follow(P, i, F, j, S, stack, Q, CF, ND, OUT, STATUS, periods):
    """Run row i on the per-run code, one period at a time for up to ``periods`` periods,
    until lane j can take its next period (returns True, the lane loaded), or else to
    its end (False, the figures written)."""
    p = P[i]
    for _ in range(periods):
        if not _approaching(p, S, Q):
            break
        if drive(p, S, stack, Q, CF, ND, 1) == DONE:
            close(p, S, stack, Q, CF, ND, OUT[i], STATUS[i])
            return False
        if Q[Q_HAS] == 1.0 and _approaching(p, S, Q):
            _put(F, j, p, S, Q, CF)
            return True
    if drive(p, S, stack, Q, CF, ND, 0) == DONE:
        close(p, S, stack, Q, CF, ND, OUT[i], STATUS[i])
    return False


@njit(cache=True)
def run_lanes(P, OUT, STATUS):
    """Every row of P (parameters, ``sampled.P_SIZE`` columns) into OUT (``accum.N_OUT``
    figures) and STATUS (``sampled.ST_SIZE`` values), the approaches in :data:`LANES` lanes;
    the same values as :func:`~semidamp.batch.sampled.run_serial`. Returns the periods the
    lanes took."""
    n = P.shape[0]
    S, stack, Q = np.empty((_B, A.N_SLOTS)), np.empty((_B, A.STACK, 7)), np.empty((_B, Q_SIZE))
    CF, ND = np.empty((_B, 2, 6)), np.empty((_B, 2, 5, 6))
    F = np.zeros(_NF * _B)
    sid = np.full(_B, -1, dtype=np.int64)
    flags = np.zeros(_B, dtype=np.int64)
    nxt, live, taken = 0, 0, 0
    for j in range(_B):
        F[_FLAG + j] = 1.0
    while True:
        for j in range(_B):                          # lanes without a run take the next that approaches
            while sid[j] < 0 and nxt < n:
                setup(P[nxt], S[j], stack[j], Q[j], CF[j], ND[j])
                if _follow(P, nxt, F, j, S[j], stack[j], Q[j], CF[j], ND[j], OUT, STATUS, 3):
                    sid[j], flags[j] = nxt, 0
                    live += 1
                nxt += 1
        if live == 0:
            return taken
        if live < _DRAIN and nxt >= n:               # the last few: on the per-run code
            for j in range(_B):
                if sid[j] >= 0:
                    _take(F, j, S[j], Q[j])
                    _follow(P, sid[j], F, j, S[j], stack[j], Q[j], CF[j], ND[j], OUT, STATUS, 0)
                    sid[j] = -1
            return taken
        taken += _pass(F)
        for j in range(_B):
            if F[_FLAG + j] == 0.0 or sid[j] < 0:
                continue
            if F[_K + j] < F[_KSTOP + j]:            # (the end of a tight-loop stretch is not the run's)
                flags[j] += 1
            _take(F, j, S[j], Q[j])
            if not _follow(P, sid[j], F, j, S[j], stack[j], Q[j], CF[j], ND[j], OUT, STATUS,
                           1 if flags[j] <= _FLAGS else 0):
                sid[j] = -1
                live -= 1
