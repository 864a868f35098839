"""One plain period of the batched loops, on the metric state held in local variables.

The periods of one region with one piece and no possible crossing make nearly all of a
run of either batched kernel (:func:`semidamp.batch.tight.tight`, the sampled force loop;
the speed-mode loop of :mod:`semidamp.batch.speed`). Calling
:func:`~semidamp.batch.accum.interval` and :func:`~semidamp.batch.accum.row` for each of
them costs ~75 ns a call, mostly the calls themselves (see :mod:`~semidamp.batch.tight`).
Here the state those two touch on an ordinary period is a tuple of locals (:func:`load`,
:func:`store`), and :func:`plain` is the one body both loops inline (``inline="always"``:
numba inlines it into each caller's IR, so its tuples stay in registers) for a period that is

- *plain*: the interval and the row change only running sums, maxima and the last
  values (the same operations as :mod:`~semidamp.batch.accum`, in the same order), or
- *special*: anything else (a sub-step after an event, ẋ turning twice inside, a new
  force scale while a peak of the prominence stack is undecided, a refinement of the
  settling time, the first rows of a phase): nothing
  is written, and the caller writes the locals back into ``S``, runs the two functions
  of :mod:`~semidamp.batch.accum` and reads the locals again.

A turning point of ẋ or an extremum of F inside the interval is plain too (the same
root and evaluation as accum's), and so is a grid peak or a sample that decides a peak
of the prominence stack: :func:`plain` says so in its code, and the caller runs
:func:`rare`, which writes the few slots accum's push and sample read and runs them on
``S``. :func:`plain` takes no array: an array bound to an argument of an inlined body is
reference-counted at every call, which made the sampled kernel ~2× slower when ``S`` and
the stack were its arguments (an NRT incref and decref of each, every period).

The test for *plain* reads only the state before the period, so a special period is
computed by exactly the code that computed it before.
"""

from __future__ import annotations

import math

from numba import njit

from . import accum as A
from ._jit import borrowed
from .held import held_eval
from .locate import root_of

__all__ = ["plain", "rare", "load", "store", "context", "nodes_of", "SPECIAL", "PLAIN"]

_P, _GAP, _DONE = 0, 3, 5          # the stack columns of accum (_P, _GAP, _DONE)
#: What :func:`plain` made of a period: special (nothing done), plain (all done), and the
#: bits of what :func:`rare` still has to do on ``S``: an excursion out of the settling band
#: between two rows (``S[FALLBACK]``), the plateau, the gap and the prominence stack.
SPECIAL, PLAIN, EXCURSION, STACK = 0, 1, 2, 4
_W0, _W1, _W2, _W3, _W4 = (float(w) for w in A.GL_WEIGHTS)


@borrowed
def _turn(M, c, k, ke, be, x0, v0, u, dt):
    """x [m] where ẋ changes sign inside an interval of length dt [s] (accum's root)."""
    return held_eval(M, c, k, x0, v0, u, root_of(0, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt))[0]


@borrowed
def _peak(M, c, k, ke, be, x0, v0, u, dt):
    """(F [N], local time [s]) of the extremum of F inside an interval (accum's root)."""
    ts = root_of(1, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt)
    xs, vs, _ = held_eval(M, c, k, x0, v0, u, ts)
    return ke * xs + be * vs, ts


@borrowed
def _stack_view(S, stack):
    """The open contact phase's stack as the plain path reads it: the top entry's gap,
    the bounds (lo, hi) within which a sample decides no undecided peak (every one has
    P - thr < F <= P), and whether any is undecided."""
    incon = S[A.INCON] == 1.0
    gap = stack[int(S[A.NSTACK]) - 1, _GAP] if incon else 0.0
    lo, hi = -math.inf, math.inf
    undecided = incon and S[A.UNDECIDED] != 0.0
    if undecided:
        thr = A._PROM * S[A.FSCALE]
        for i in range(1, int(S[A.NSTACK])):
            if stack[i, _DONE] == 0.0:
                lo, hi = max(lo, stack[i, _P] - thr), min(hi, stack[i, _P])
    return gap, lo, hi, undecided


@borrowed
def load(S, stack):
    """The metric state a plain period reads and writes, from ``S`` and the open phase's
    stack, as one tuple of locals (then the gap and the bounds of :func:`_stack_view`,
    whether a peak is undecided, 1.0 or 0.0, and the force scale [N])."""
    gap, lo, hi, undecided = _stack_view(S, stack)
    und = 1.0 if undecided else 0.0
    return (S[A.ENERGY], S[A.SQ], S[A.RES_T], S[A.RES_F], S[A.NROWS], S[A.T_PREV], S[A.F_PREV], S[A.SEG_PREV],
            S[A.ST_T], S[A.ST_F], S[A.ST_SEG], S[A.ST_PEND], S[A.ST_ANY], S[A.XMAX], S[A.PH_ROW], S[A.XP1],
            S[A.XP2], S[A.PH_GMAX], S[A.PH_GMAX_T], S[A.PREV_D], S[A.PREV_D_SET], S[A.PL_VAL], S[A.PL_N],
            S[A.PL_T], S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T], S[A.XIM], S[A.XIM_L], gap, lo, hi, und,
            S[A.FSCALE])


@borrowed
def store(S, stack, st):
    """Write the state ``st`` of :func:`load` back into ``S`` and the open phase's stack."""
    (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any, xmax,
     ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l, im_l_t, im_r,
     im_r_t, xim, xim_l, gap, _, _, _, fscale) = st
    S[A.ENERGY], S[A.SQ], S[A.RES_T], S[A.RES_F], S[A.NROWS] = energy, sq, res_t, res_f, nrows
    S[A.T_PREV], S[A.F_PREV], S[A.SEG_PREV] = t_prev, f_prev, seg_prev
    S[A.FINAL_F], S[A.T_END] = f_prev, t_prev
    S[A.ST_T], S[A.ST_F], S[A.ST_SEG], S[A.ST_PEND], S[A.ST_ANY] = st_t, st_f, st_seg, st_pend, st_any
    S[A.XMAX], S[A.PH_ROW], S[A.XP1], S[A.XP2], S[A.PH_GMAX], S[A.PH_GMAX_T] = xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t
    S[A.PREV_D], S[A.PREV_D_SET], S[A.PL_VAL], S[A.PL_N], S[A.PL_T] = prev_d, prev_d_set, pl_val, pl_n, pl_t
    S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T], S[A.XIM], S[A.XIM_L] = im_l, im_l_t, im_r, im_r_t, xim, xim_l
    S[A.FSCALE] = fscale
    if S[A.INCON] == 1.0:
        stack[int(S[A.NSTACK]) - 1, _GAP] = gap


@borrowed
def context(S):
    """What a plain period reads of ``S`` and does not change: F_d [N], the segment,
    settling on, in contact, the band [N] and ∫F_d² over a unit step's nodes (read again
    after every special period)."""
    fd = S[A.FD]
    sq_free = 0.0
    for j in range(5):
        sq_free += A.GL_WEIGHTS[j] * (fd * fd)
    return fd, S[A.SEG], S[A.ST_ON] == 1.0, S[A.INCON] == 1.0, A._BAND * fd, sq_free


@borrowed
def nodes_of(nd, ke, be):
    """The 5 × 6 node table ``nd`` of a step as the flat tuple :func:`plain` reads: the ẋ
    rows (c3, c4, c5) of the 5 nodes, then their F rows for F = ke x + be ẋ (ke [N/m],
    be [N·s/m]: ke·c0 + be·c3, ke·c1 + be·c4, ke·c2 + be·c5), so F at a node costs three
    products, not six (accum sums the same rows in the same order)."""
    return (nd[0, 3], nd[0, 4], nd[0, 5], nd[1, 3], nd[1, 4], nd[1, 5], nd[2, 3], nd[2, 4], nd[2, 5],
            nd[3, 3], nd[3, 4], nd[3, 5], nd[4, 3], nd[4, 4], nd[4, 5],
            ke * nd[0, 0] + be * nd[0, 3], ke * nd[0, 1] + be * nd[0, 4], ke * nd[0, 2] + be * nd[0, 5],
            ke * nd[1, 0] + be * nd[1, 3], ke * nd[1, 1] + be * nd[1, 4], ke * nd[1, 2] + be * nd[1, 5],
            ke * nd[2, 0] + be * nd[2, 3], ke * nd[2, 1] + be * nd[2, 4], ke * nd[2, 2] + be * nd[2, 5],
            ke * nd[3, 0] + be * nd[3, 3], ke * nd[3, 1] + be * nd[3, 4], ke * nd[3, 2] + be * nd[3, 5],
            ke * nd[4, 0] + be * nd[4, 3], ke * nd[4, 1] + be * nd[4, 4], ke * nd[4, 2] + be * nd[4, 5])


@njit(cache=True, inline="always")
def _ends_plateau(pl_val, pl_n, prev_d, prev_d_set, f):
    """Does a row F = f [N] end a plateau of F at a grid peak (accum's push)?"""
    return not (pl_n > 0.0 and f == pl_val) and pl_n > 0.0 and prev_d_set == 1.0 and prev_d < pl_val > f


@njit(cache=True, inline="always")
def _plateau(pl_val, pl_n, pl_t, prev_d, prev_d_set, f, t):
    """The plateau of F [N] (value, rows, first time [s]) and the value before it after a
    row F = f at t (accum's row, after any push): (pl_val, pl_n, pl_t, prev_d, prev_d_set)."""
    if pl_n > 0.0 and f == pl_val:       # a plateau goes on
        return pl_val, pl_n + 1.0, pl_t, prev_d, prev_d_set
    if pl_n > 0.0:
        prev_d, prev_d_set = pl_val, 1.0
    return f, 1.0, t, prev_d, prev_d_set


@njit(cache=True, inline="always")
def plain(st, ctx, nd, h, M, c, kk, ke, be, has, rt, rx, rv, uh, fc, t, x, v, fc_right, f):
    """One row at t [s] (x [m], ẋ [m/s], F = f [N]) and the interval before it, from the
    previous row (rt, rx, rv) of the open segment (``has``), on the state ``st`` of
    :func:`load` and ``ctx`` of :func:`context`, if the period is plain.

    Returns (code, state): (:data:`SPECIAL`, ``st``) with nothing done, else the new state
    and :data:`PLAIN`, with the bits of what :func:`rare` must still do on ``S`` (the
    caller runs it: no array is an argument here, see the module's note). The interval is
    the held-input plant M ẍ + c ẋ + kk x = uh [N] with F = ke x + be ẋ and ``nd`` its node
    table for a step h [s] (:func:`nodes_of`: its F rows are this ke and be's, read only where
    one of them is not 0); ∫|F_c ẋ| dt takes the command F_c = ``fc``
    [N] held over it and ``fc_right`` [N] logged at the row."""
    (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any, xmax,
     ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l, im_l_t, im_r,
     im_r_t, xim, xim_l, gap, lo_b, hi_b, und, fscale) = st
    (n03, n04, n05, n13, n14, n15, n23, n24, n25, n33, n34, n35, n43, n44, n45,
     g00, g01, g02, g10, g11, g12, g20, g21, g22, g30, g31, g32, g40, g41, g42) = nd
    fd, seg, st_on, incon, band, sq_free = ctx
    # ---- is this period plain? (only the state before it is read) ----
    dt = t - rt
    if not has or nrows == 0.0 or abs(dt - h) > 1e-9 * h or (incon and ph_row < 2.0):
        return SPECIAL, st
    if abs(f) > fscale and und != 0.0:
        # a new scale widens an undecided peak's bounds (lo = P - thr); the old, narrower ones
        # would still be safe, but accum's row decides these rare periods itself
        return SPECIAL, st
    fe = ke * x + be * v                           # F at the end of the interval (a left limit if it jumps)
    if incon and st_on and A.jumps(fe, f) and A.band_left(fe, f, fd):
        return SPECIAL, st                         # F jumps into the settling band here: accum's row
    special = False
    # the interval [rt, t]: ∫|F_c ẋ| dt (nodes v0..v4), ∫(F − F_d)² dt, extrema
    m0 = uh - c * rv - kk * rx                   # M ẍ at both ends
    m1 = uh - c * v - kk * x
    xs0 = math.nan                     # x where ẋ changes sign inside (energy split, x's maximum)
    if rv * v < 0.0:
        xs0 = _turn(M, c, kk, ke, be, rx, rv, uh, dt)
    e_add = 0.0
    if fc != 0.0:
        if rv * v > 0.0 and m0 * m1 >= 0.0:
            # ẋ keeps its sign and is monotone (ẍ of one region has at most one zero in a
            # sub-step, as ρh <= 1/4, so a zero at an end is the only one; a speed-mode piece's
            # ẍ is 0, ±a or one exponential): ∫|F_c ẋ| dt is |F_c||Δx|, what the nodes sum to
            e_add = abs(fc) * abs(x - rx)
        else:
            v0, v1, v2 = n03 * rx + n04 * rv + n05 * uh, n13 * rx + n14 * rv + n15 * uh, n23 * rx + n24 * rv + n25 * uh
            v3, v4 = n33 * rx + n34 * rv + n35 * uh, n43 * rx + n44 * rv + n45 * uh
            p0, p1, p2, p3, p4 = fc * v0, fc * v1, fc * v2, fc * v3, fc * v4
            gl = 0.0
            gl += _W0 * abs(p0)
            gl += _W1 * abs(p1)
            gl += _W2 * abs(p2)
            gl += _W3 * abs(p3)
            gl += _W4 * abs(p4)
            lo = min(min(fc * rv, fc_right * v), p0, p1, p2, p3, p4)
            hi = max(max(fc * rv, fc_right * v), p0, p1, p2, p3, p4)
            if hi > 0.0 and lo < 0.0:
                if rv * v < 0.0:
                    e_add = abs(fc) * (abs(xs0 - rx) + abs(x - xs0))
                else:
                    e_add = abs(fc) * abs(x - rx)
                    special = v0 * rv < 0.0 or v1 * rv < 0.0 or v2 * rv < 0.0 or v3 * rv < 0.0 or v4 * rv < 0.0
            else:
                e_add = gl * dt
    sq_add = 0.0
    if st_on:
        acc = sq_free
        if not (ke == 0.0 and be == 0.0):
            acc = 0.0
            e = g00 * rx + g01 * rv + g02 * uh - fd
            acc += _W0 * (e * e)
            e = g10 * rx + g11 * rv + g12 * uh - fd
            acc += _W1 * (e * e)
            e = g20 * rx + g21 * rv + g22 * uh - fd
            acc += _W2 * (e * e)
            e = g30 * rx + g31 * rv + g32 * uh - fd
            acc += _W3 * (e * e)
            e = g40 * rx + g41 * rv + g42 * uh - fd
            acc += _W4 * (e * e)
        sq_add = acc * dt
    ext, fs, ext_t, df0 = False, 0.0, 0.0, 0.0
    if incon:
        df0, df1 = ke * rv + be * (m0 / M), ke * v + be * (m1 / M)    # (held_eval's ẍ: root_of's own ends)
        if ((df0 > 0.0 > df1) or (df0 < 0.0 < df1)) and not special:     # an extremum of F inside
            fs, ts = _peak(M, c, kk, ke, be, rx, rv, uh, dt)
            ext, ext_t = True, rt + ts
    pend = st_pend                     # the settling search: a refinement is special
    if st_on and ext:
        if abs(fs - fd) > band:
            pend = 1.0
        elif st_pend == 1.0:
            special = True
    if special or (st_on and abs(f - fd) <= band and pend == 1.0):
        return SPECIAL, st
    # ---- a plain period: the interval's and the row's running figures ----
    code = PLAIN
    energy += e_add
    sq += sq_add
    if incon:
        im_l, im_l_t, im_r, im_r_t = im_r, im_r_t, -math.inf, math.nan
        if ext and df0 > 0.0:
            im_r, im_r_t = fs, ext_t
        if fe > im_r:                              # accum's interval: the end value
            im_r, im_r_t = fe, t
        xim_l, xim = xim, -math.inf
        if rv > 0.0 > v:
            xim = xs0
    res_t = max(res_t, t - t_prev)
    if seg_prev == seg:
        res_f = max(res_f, abs(f - f_prev))
    nrows += 1.0
    fscale = max(fscale, abs(f))                   # accum's row: the prominence threshold's scale
    if st_on:
        if ext and abs(fs - fd) > band:
            if abs(ke * rx + be * rv - fd) <= band and abs(f - fd) <= band:
                code |= EXCURSION              # an excursion out of the band between two rows
            st_t, st_f, st_seg, st_pend, st_any = ext_t, fs, seg, 1.0, 1.0
        if abs(f - fd) > band:
            st_t, st_f, st_seg, st_pend, st_any = t, f, seg, 1.0, 1.0
    t_prev, f_prev, seg_prev = t, f, seg
    if incon:
        xmax = max(xmax, x)
        n = ph_row
        ph_row = n + 1.0
        if xp2 < xp1 > x:
            xmax = max(xmax, xim_l, xim)
        xp2, xp1 = xp1, x
        if fe > ph_gmax and A.jumps(fe, f):        # accum's row: the left limit, then the row
            ph_gmax, ph_gmax_t = fe, t
        if f > ph_gmax:
            ph_gmax, ph_gmax_t = f, t
        if _ends_plateau(pl_val, pl_n, prev_d, prev_d_set, f) or (und != 0.0 and not (lo_b < f <= hi_b)):
            code |= STACK                      # a grid peak to push, or a sample that decides: on S
        else:
            pl_val, pl_n, pl_t, prev_d, prev_d_set = _plateau(pl_val, pl_n, pl_t, prev_d, prev_d_set, f, t)
            gap = min(gap, f)
    return code, (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any,
                  xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l,
                  im_l_t, im_r, im_r_t, xim, xim_l, gap, lo_b, hi_b, und, fscale)


@borrowed
def rare(S, stack, st, code, t, f):
    """The rest of a plain period that :func:`plain` left to ``S`` (``code`` > :data:`PLAIN`,
    the row at t [s] with F = f [N]): the excursion flag, and accum's push of a grid peak, the
    plateau, the gap and accum's sample, on the state they read (written first); returns the state."""
    (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any, xmax,
     ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l, im_l_t, im_r,
     im_r_t, xim, xim_l, gap, lo_b, hi_b, und, fscale) = st
    thr = A._PROM * fscale
    S[A.FSCALE] = fscale                           # (read by _stack_view)
    if code & EXCURSION:
        S[A.FALLBACK] = max(S[A.FALLBACK], 2.0)
    if code & STACK:
        if _ends_plateau(pl_val, pl_n, prev_d, prev_d_set, f):
            S[A.PL_VAL], S[A.PL_N], S[A.PL_T] = pl_val, pl_n, pl_t
            S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T] = im_l, im_l_t, im_r, im_r_t
            stack[int(S[A.NSTACK]) - 1, _GAP] = gap
            A._push_peak(S, stack, thr)
            gap, lo_b, hi_b, undecided = _stack_view(S, stack)
            und = 1.0 if undecided else 0.0
        pl_val, pl_n, pl_t, prev_d, prev_d_set = _plateau(pl_val, pl_n, pl_t, prev_d, prev_d_set, f, t)
        gap = min(gap, f)
        if und != 0.0 and not (lo_b < f <= hi_b):
            stack[int(S[A.NSTACK]) - 1, _GAP] = gap       # accum's sample decides
            A._sample(S, stack, f, thr)
            gap, lo_b, hi_b, undecided = _stack_view(S, stack)
            und = 1.0 if undecided else 0.0
    return (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any,
            xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l,
            im_l_t, im_r, im_r_t, xim, xim_l, gap, lo_b, hi_b, und, fscale)

