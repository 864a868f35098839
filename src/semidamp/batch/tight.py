"""The tight loop of the batched sampled force loop, with its metric state in registers.

The periods of one region with one sub-step each and no possible crossing (the tight
path of :func:`semidamp.sim.sampled.run_sampled`) make nearly all of a run. Calling
:func:`~semidamp.batch.accum.interval` and :func:`~semidamp.batch.accum.row` for each
of them cost 120–190 ns a period (measured by removing them from the loop, T = 1e-4 s:
free motion, steady contact, λ > 0): ~75 ns each call, mostly the calls themselves
(arrays passed and reference-counted, state read and written through memory); the
loop without them 10–11 ns, the bare recursion with a constant law 6 ns. Here the state
those two touch on an ordinary period is held in local variables, and each period is either

- *plain*: the interval and the row change only running sums, maxima and the last
  values (the same operations as :mod:`~semidamp.batch.accum`, in the same order), or
- *special*: anything else (a sub-step after an event, ẋ turning twice inside, a new
  force scale, a refinement of the settling time, the first rows of a phase): the
  locals are written back into ``S``, the two functions of :mod:`~semidamp.batch.accum`
  run, and the locals are read again.

A turning point of ẋ or an extremum of F inside the interval is plain too (the same
root and evaluation as accum's), and so is a grid peak or a sample that decides a peak
of the prominence stack: the few slots accum's push and sample read are written
first, and they run on ``S``.

The test for *plain* reads only the state before the period, so a special period is
computed by exactly the code that computed it before.
"""

from __future__ import annotations

import math

from numba import njit

from . import accum as A
from .held import held_eval
from .locate import root_of

__all__ = ["law", "tight", "plain", "load", "store", "nodes_of", "context"]

_P, _GAP, _DONE = 0, 3, 5          # the stack columns of accum (_P, _GAP, _DONE)
_W0, _W1, _W2, _W3, _W4 = (float(w) for w in A.GL_WEIGHTS)


@njit(cache=True)
def law(p, t, x, v, F):
    """F_c [N] of the hybrid controller at a sample (eqs. (3), (7), (9); the compiled
    kernel's arithmetic), for the parameter row ``p`` of :func:`semidamp.batch.parameters`."""
    n = int(p[17])
    if x >= 0.0:
        fd, kp2, bf, lam, bvmax, ke = p[4], p[5], p[6], p[7], p[8], p[2]
        u = (1.0 + kp2) * fd + 0.0 * x + (-bf) * v + (-kp2) * F            # eq. (7)
        if lam > 0.0:                                                       # eq. (9)
            x_fd = fd / ke
            width = bvmax / lam if math.isfinite(bvmax) else math.inf
            if math.isfinite(bvmax) and (x + (-(x_fd + width)) >= 0.0 or x + (-(x_fd - width)) < 0.0):
                bv = bvmax
            else:
                e = x + (-x_fd)
                bv = lam * e if e >= 0.0 else -lam * e
            u = u - bv * v
        return u
    acc = 0.0                                                               # eq. (3)
    for i in range(n - 1, -1, -1):
        acc = acc * t + p[18 + i]
    return acc + (-p[15]) * x + (-p[16]) * v + 0.0 * F


@njit(cache=True)
def _turn(M, c, k, ke, be, x0, v0, u, dt):
    """x [m] where ẋ changes sign inside an interval of length dt [s] (accum's root)."""
    return held_eval(M, c, k, x0, v0, u, root_of(0, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt))[0]


@njit(cache=True)
def _peak(M, c, k, ke, be, x0, v0, u, dt):
    """(F [N], local time [s]) of the extremum of F inside an interval (accum's root)."""
    ts = root_of(1, M, c, k, ke, be, x0, v0, u, 0.0, 0.0, dt)
    xs, vs, _ = held_eval(M, c, k, x0, v0, u, ts)
    return ke * xs + be * vs, ts


@njit(cache=True)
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


@njit(cache=True)
def _load(S, stack):
    gap, lo, hi, _ = _stack_view(S, stack)
    return (S[A.ENERGY], S[A.SQ], S[A.RES_T], S[A.RES_F], S[A.NROWS], S[A.T_PREV], S[A.F_PREV], S[A.SEG_PREV],
            S[A.ST_T], S[A.ST_F], S[A.ST_SEG], S[A.ST_PEND], S[A.ST_ANY], S[A.XMAX], S[A.PH_ROW], S[A.XP1],
            S[A.XP2], S[A.PH_GMAX], S[A.PH_GMAX_T], S[A.PREV_D], S[A.PREV_D_SET], S[A.PL_VAL], S[A.PL_N],
            S[A.PL_T], S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T], S[A.XIM], S[A.XIM_L], gap, lo, hi)


@njit(cache=True)
def _store(S, stack, energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend,
           st_any, xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t,
           im_l, im_l_t, im_r, im_r_t, xim, xim_l, gap):
    S[A.ENERGY], S[A.SQ], S[A.RES_T], S[A.RES_F], S[A.NROWS] = energy, sq, res_t, res_f, nrows
    S[A.T_PREV], S[A.F_PREV], S[A.SEG_PREV] = t_prev, f_prev, seg_prev
    S[A.FINAL_F], S[A.T_END] = f_prev, t_prev
    S[A.ST_T], S[A.ST_F], S[A.ST_SEG], S[A.ST_PEND], S[A.ST_ANY] = st_t, st_f, st_seg, st_pend, st_any
    S[A.XMAX], S[A.PH_ROW], S[A.XP1], S[A.XP2], S[A.PH_GMAX], S[A.PH_GMAX_T] = xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t
    S[A.PREV_D], S[A.PREV_D_SET], S[A.PL_VAL], S[A.PL_N], S[A.PL_T] = prev_d, prev_d_set, pl_val, pl_n, pl_t
    S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T], S[A.XIM], S[A.XIM_L] = im_l, im_l_t, im_r, im_r_t, xim, xim_l
    if S[A.INCON] == 1.0:
        stack[int(S[A.NSTACK]) - 1, _GAP] = gap


@njit(cache=True)
def context(S):
    """What a plain period reads of ``S`` and does not change: F_d [N], the force scale [N],
    the segment, settling on, in contact, the band [N], ∫F_d² over a unit step's nodes, and
    the prominence threshold [N] (read again after every special period)."""
    fd, fscale = S[A.FD], S[A.FSCALE]
    sq_free = 0.0
    for j in range(5):
        sq_free += A.GL_WEIGHTS[j] * (fd * fd)
    return fd, fscale, S[A.SEG], S[A.ST_ON] == 1.0, S[A.INCON] == 1.0, A._BAND * fd, sq_free, A._PROM * fscale


@njit(cache=True)
def nodes_of(nd):
    """The 5 × 6 node table ``nd`` of a step as a flat tuple (row by row), for :func:`plain`."""
    return (nd[0, 0], nd[0, 1], nd[0, 2], nd[0, 3], nd[0, 4], nd[0, 5], nd[1, 0], nd[1, 1], nd[1, 2], nd[1, 3],
            nd[1, 4], nd[1, 5], nd[2, 0], nd[2, 1], nd[2, 2], nd[2, 3], nd[2, 4], nd[2, 5], nd[3, 0], nd[3, 1],
            nd[3, 2], nd[3, 3], nd[3, 4], nd[3, 5], nd[4, 0], nd[4, 1], nd[4, 2], nd[4, 3], nd[4, 4], nd[4, 5])


load = _load


@njit(cache=True)
def store(S, stack, st):
    """Write the state ``st`` of :func:`load` back into ``S``."""
    (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any, xmax,
     ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l, im_l_t, im_r,
     im_r_t, xim, xim_l, gap, _, _) = st
    _store(S, stack, energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend,
           st_any, xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t,
           im_l, im_l_t, im_r, im_r_t, xim, xim_l, gap)


@njit(cache=True, inline="always")
def plain(st, ctx, S, stack, nd, h, M, c, kk, ke, be, has, rt, rx, rv, uh, fc, t, x, v, fc_right, f):
    """One row at t [s] (x [m], ẋ [m/s], F = f [N]) and the interval before it, from the
    previous row (rt, rx, rv) of the open segment (``has``), on the state ``st`` of
    :func:`load` (and ``ctx`` of :func:`context`), if the period is plain: returns (True, the new state) (``S`` and the
    stack written only where accum's push and sample run), else (False, ``st``) with
    nothing written. The interval is the held-input plant M ẍ + c ẋ + kk x = uh [N] with
    F = ke x + be ẋ and ``nd`` its node table for a step h [s] (:func:`nodes_of`); ∫|F_c ẋ| dt takes the
    command F_c = ``fc`` [N] held over it and ``fc_right`` [N] logged at the row."""
    (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any, xmax,
     ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l, im_l_t, im_r,
     im_r_t, xim, xim_l, gap, lo_b, hi_b) = st
    (n00, n01, n02, n03, n04, n05, n10, n11, n12, n13, n14, n15, n20, n21, n22, n23, n24, n25,
     n30, n31, n32, n33, n34, n35, n40, n41, n42, n43, n44, n45) = nd
    fd, fscale, seg, st_on, incon, band, sq_free, thr = ctx
    # ---- is this period plain? (only the state before it is read) ----
    dt = t - rt
    if not has or nrows == 0.0 or abs(dt - h) > 1e-9 * h or abs(f) > fscale or (incon and ph_row < 2.0):
        return False, st
    special = False
    # the interval [rt, t]: ∫|F_c ẋ| dt (nodes v0..v4), ∫(F − F_d)² dt, extrema
    m0 = uh - c * rv - kk * rx                   # M ẍ at both ends
    m1 = uh - c * v - kk * x
    xs0 = math.nan                     # x where ẋ changes sign inside (energy split, x's maximum)
    if rv * v < 0.0:
        xs0 = _turn(M, c, kk, ke, be, rx, rv, uh, dt)
    e_add = 0.0
    if fc != 0.0:
        if rv * v > 0.0 and m0 * m1 > 0.0:
            # ẋ keeps its sign and is monotone (ẍ of one region has at most one zero in a
            # sub-step, as ρh <= 1/4): ∫|F_c ẋ| dt is |F_c||Δx|, what the nodes sum to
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
            e = ke * (n00 * rx + n01 * rv + n02 * uh) + be * (n03 * rx + n04 * rv + n05 * uh) - fd
            acc += _W0 * (e * e)
            e = ke * (n10 * rx + n11 * rv + n12 * uh) + be * (n13 * rx + n14 * rv + n15 * uh) - fd
            acc += _W1 * (e * e)
            e = ke * (n20 * rx + n21 * rv + n22 * uh) + be * (n23 * rx + n24 * rv + n25 * uh) - fd
            acc += _W2 * (e * e)
            e = ke * (n30 * rx + n31 * rv + n32 * uh) + be * (n33 * rx + n34 * rv + n35 * uh) - fd
            acc += _W3 * (e * e)
            e = ke * (n40 * rx + n41 * rv + n42 * uh) + be * (n43 * rx + n44 * rv + n45 * uh) - fd
            acc += _W4 * (e * e)
        sq_add = acc * dt
    ext, fs, ext_t, df0 = False, 0.0, 0.0, 0.0
    if incon:
        df0, df1 = ke * rv + be * (m0 / M), ke * v + be * (m1 / M)
        if (df0 > 0.0 > df1) or (df0 < 0.0 < df1):     # an extremum of F inside
            fs, ts = _peak(M, c, kk, ke, be, rx, rv, uh, dt)
            ext, ext_t = True, rt + ts
    pend = st_pend                     # the settling search: a refinement is special
    if st_on and ext:
        if abs(fs - fd) > band:
            pend = 1.0
        elif st_pend == 1.0:
            special = True
    if special or (st_on and abs(f - fd) <= band and pend == 1.0):
        return False, st
    # ---- a plain period: the interval's and the row's running figures ----
    energy += e_add
    sq += sq_add
    if incon:
        im_l, im_l_t, im_r, im_r_t = im_r, im_r_t, -math.inf, math.nan
        if ext and df0 > 0.0:
            im_r, im_r_t = fs, ext_t
        xim_l, xim = xim, -math.inf
        if rv > 0.0 > v:
            xim = xs0
    res_t = max(res_t, t - t_prev)
    if seg_prev == seg:
        res_f = max(res_f, abs(f - f_prev))
    nrows += 1.0
    if st_on:
        if ext and abs(fs - fd) > band:
            if abs(ke * rx + be * rv - fd) <= band and abs(f - fd) <= band:
                S[A.FALLBACK] = max(S[A.FALLBACK], 2.0)    # an excursion out of the band between two rows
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
        if f > ph_gmax:
            ph_gmax, ph_gmax_t = f, t
        if pl_n > 0.0 and f == pl_val:       # a plateau goes on
            pl_n += 1.0
        else:
            if pl_n > 0.0 and prev_d_set == 1.0 and prev_d < pl_val > f:
                # a grid peak at the plateau before: accum's push, on the state it reads
                S[A.PL_VAL], S[A.PL_N], S[A.PL_T] = pl_val, pl_n, pl_t
                S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T] = im_l, im_l_t, im_r, im_r_t
                stack[int(S[A.NSTACK]) - 1, _GAP] = gap
                A._push_peak(S, stack, thr)
                gap, lo_b, hi_b, _ = _stack_view(S, stack)
            if pl_n > 0.0:
                prev_d, prev_d_set = pl_val, 1.0
            pl_val, pl_n, pl_t = f, 1.0, t
        gap = min(gap, f)
        if S[A.UNDECIDED] != 0.0 and not (lo_b < f <= hi_b):
            stack[int(S[A.NSTACK]) - 1, _GAP] = gap       # accum's sample decides
            A._sample(S, stack, f, thr)
            gap, lo_b, hi_b, _ = _stack_view(S, stack)
    return True, (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any,
                  xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l,
                  im_l_t, im_r, im_r_t, xim, xim_l, gap, lo_b, hi_b)


@njit(cache=True)
def tight(p, S, stack, k, k_stop, T, x, v, u, has, rt, rx, rv, ru, ke, be, c, kk, cf, nd, h, s0, limit, M):
    """Periods k.. < k_stop of one region with one sub-step each (the tight path of
    ``sim.sampled._tight``): sample, accumulate, propagate exactly, and stop at the first
    period with a possible crossing or a divergence.

    u [N] is the last command (returned if no period runs); (rt, rx, rv, ru) is the previous row (t [s], x [m], ẋ [m/s], F_c [N]) of the open
    segment when ``has``; region: mass M [kg], c = b + b_e [N·s/m], kk = k_e [N/m],
    F = ke x + be ẋ; ``cf`` the sub-step's coefficients, ``nd`` its Gauss–Legendre rows.
    Returns (k, x, v, u, has, rt, rx, rv, ru, sampled).
    """
    (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any, xmax,
     ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l, im_l_t, im_r,
     im_r_t, xim, xim_l, gap, lo_b, hi_b) = _load(S, stack)
    fd, fscale, seg = S[A.FD], S[A.FSCALE], S[A.SEG]
    st_on, incon = S[A.ST_ON] == 1.0, S[A.INCON] == 1.0
    undecided = incon and S[A.UNDECIDED] != 0.0
    band = A._BAND * fd
    thr = A._PROM * fscale
    free = ke == 0.0 and be == 0.0
    sq_free = 0.0
    for j in range(5):
        sq_free += A.GL_WEIGHTS[j] * (fd * fd)
    c00, c01, c02, c10, c11, c12 = cf
    n00, n01, n02, n03, n04, n05 = nd[0, 0], nd[0, 1], nd[0, 2], nd[0, 3], nd[0, 4], nd[0, 5]
    n10, n11, n12, n13, n14, n15 = nd[1, 0], nd[1, 1], nd[1, 2], nd[1, 3], nd[1, 4], nd[1, 5]
    n20, n21, n22, n23, n24, n25 = nd[2, 0], nd[2, 1], nd[2, 2], nd[2, 3], nd[2, 4], nd[2, 5]
    n30, n31, n32, n33, n34, n35 = nd[3, 0], nd[3, 1], nd[3, 2], nd[3, 3], nd[3, 4], nd[3, 5]
    n40, n41, n42, n43, n44, n45 = nd[4, 0], nd[4, 1], nd[4, 2], nd[4, 3], nd[4, 4], nd[4, 5]
    h2 = 2.0 * h
    sampled = False
    while k < k_stop:
        t = k * T
        f = ke * x + be * v
        u = law(p, t, x, v, f)
        # ---- is this period plain? (only the state before it is read) ----
        dt = t - rt
        special = not has or nrows == 0.0 or abs(dt - h) > 1e-9 * h or abs(f) > fscale
        # the interval [rt, t]: ∫|F_c ẋ| dt (nodes v0..v4), ∫(F − F_d)² dt, extrema
        m0 = ru - c * rv - kk * rx                   # M ẍ at both ends
        m1 = ru - c * v - kk * x
        xs0 = math.nan                     # x where ẋ changes sign inside (energy split, x's maximum)
        if rv * v < 0.0 and not special:
            xs0 = _turn(M, c, kk, ke, be, rx, rv, ru, dt)
        e_add = 0.0
        if ru != 0.0:
            if rv * v > 0.0 and m0 * m1 > 0.0:
                # ẋ keeps its sign and is monotone (ẍ of one region has at most one zero in a
                # sub-step, as ρh <= 1/4): ∫|F_c ẋ| dt is |F_c||Δx|, what the nodes sum to
                e_add = abs(ru) * abs(x - rx)
            else:
                v0, v1, v2 = n03 * rx + n04 * rv + n05 * ru, n13 * rx + n14 * rv + n15 * ru, n23 * rx + n24 * rv + n25 * ru
                v3, v4 = n33 * rx + n34 * rv + n35 * ru, n43 * rx + n44 * rv + n45 * ru
                p0, p1, p2, p3, p4 = ru * v0, ru * v1, ru * v2, ru * v3, ru * v4
                gl = 0.0
                gl += _W0 * abs(p0)
                gl += _W1 * abs(p1)
                gl += _W2 * abs(p2)
                gl += _W3 * abs(p3)
                gl += _W4 * abs(p4)
                lo = min(min(ru * rv, u * v), p0, p1, p2, p3, p4)
                hi = max(max(ru * rv, u * v), p0, p1, p2, p3, p4)
                if hi > 0.0 and lo < 0.0:
                    if rv * v < 0.0:
                        e_add = abs(ru) * (abs(xs0 - rx) + abs(x - xs0))
                    else:
                        e_add = abs(ru) * abs(x - rx)
                        special = special or v0 * rv < 0.0 or v1 * rv < 0.0 or v2 * rv < 0.0 or v3 * rv < 0.0 or v4 * rv < 0.0
                else:
                    e_add = gl * dt
        if st_on:
            if free:
                acc = sq_free
            else:
                v0, v1, v2 = n03 * rx + n04 * rv + n05 * ru, n13 * rx + n14 * rv + n15 * ru, n23 * rx + n24 * rv + n25 * ru
                v3, v4 = n33 * rx + n34 * rv + n35 * ru, n43 * rx + n44 * rv + n45 * ru
                acc = 0.0
                e = ke * (n00 * rx + n01 * rv + n02 * ru) + be * v0 - fd
                acc += _W0 * (e * e)
                e = ke * (n10 * rx + n11 * rv + n12 * ru) + be * v1 - fd
                acc += _W1 * (e * e)
                e = ke * (n20 * rx + n21 * rv + n22 * ru) + be * v2 - fd
                acc += _W2 * (e * e)
                e = ke * (n30 * rx + n31 * rv + n32 * ru) + be * v3 - fd
                acc += _W3 * (e * e)
                e = ke * (n40 * rx + n41 * rv + n42 * ru) + be * v4 - fd
                acc += _W4 * (e * e)
            sq_add = acc * dt
        else:
            sq_add = 0.0
        ext, fs, ext_t, df0 = False, 0.0, 0.0, 0.0
        if incon:
            special = special or ph_row < 2.0
            df0, df1 = ke * rv + be * (m0 / M), ke * v + be * (m1 / M)
            if ((df0 > 0.0 > df1) or (df0 < 0.0 < df1)) and not special:     # an extremum of F inside
                fs, ts = _peak(M, c, kk, ke, be, rx, rv, ru, dt)
                ext, ext_t = True, rt + ts
        pend = st_pend                     # the settling search: a refinement is special
        if st_on and ext:
            if abs(fs - fd) > band:
                pend = 1.0
            elif st_pend == 1.0:
                special = True
        if st_on and abs(f - fd) <= band and pend == 1.0:
            special = True
        if special:
            _store(S, stack, energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg,
                   st_pend, st_any, xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val,
                   pl_n, pl_t, im_l, im_l_t, im_r, im_r_t, xim, xim_l, gap)
            if has:
                A.interval(S, M, c, kk, ke, be, rt, rx, rv, t, x, v, ru, u, nd, h)
            A.row(S, stack, t, x, f, M, c, kk, ke, be, rt, rx, rv, ru)
            (energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend, st_any,
             xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t, im_l,
             im_l_t, im_r, im_r_t, xim, xim_l, gap, lo_b, hi_b) = _load(S, stack)
            fscale, st_on = S[A.FSCALE], S[A.ST_ON] == 1.0
            undecided, thr = incon and S[A.UNDECIDED] != 0.0, A._PROM * fscale
        else:
            # ---- a plain period: the interval's and the row's running figures ----
            energy += e_add
            sq += sq_add
            if incon:
                im_l, im_l_t, im_r, im_r_t = im_r, im_r_t, -math.inf, math.nan
                if ext and df0 > 0.0:
                    im_r, im_r_t = fs, ext_t
                xim_l, xim = xim, -math.inf
                if rv > 0.0 > v:
                    xim = xs0
            res_t = max(res_t, t - t_prev)
            if seg_prev == seg:
                res_f = max(res_f, abs(f - f_prev))
            nrows += 1.0
            if st_on:
                if ext and abs(fs - fd) > band:
                    if abs(ke * rx + be * rv - fd) <= band and abs(f - fd) <= band:
                        S[A.FALLBACK] = max(S[A.FALLBACK], 2.0)    # an excursion out of the band between two rows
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
                if f > ph_gmax:
                    ph_gmax, ph_gmax_t = f, t
                if pl_n > 0.0 and f == pl_val:       # a plateau goes on
                    pl_n += 1.0
                else:
                    if pl_n > 0.0 and prev_d_set == 1.0 and prev_d < pl_val > f:
                        # a grid peak at the plateau before: accum's push, on the state it reads
                        S[A.PL_VAL], S[A.PL_N], S[A.PL_T] = pl_val, pl_n, pl_t
                        S[A.IM_L], S[A.IM_L_T], S[A.IM_R], S[A.IM_R_T] = im_l, im_l_t, im_r, im_r_t
                        stack[int(S[A.NSTACK]) - 1, _GAP] = gap
                        A._push_peak(S, stack, thr)
                        gap, lo_b, hi_b, undecided = _stack_view(S, stack)
                    if pl_n > 0.0:
                        prev_d, prev_d_set = pl_val, 1.0
                    pl_val, pl_n, pl_t = f, 1.0, t
                gap = min(gap, f)
                if undecided and not (lo_b < f <= hi_b):
                    stack[int(S[A.NSTACK]) - 1, _GAP] = gap       # accum's sample decides
                    A._sample(S, stack, f, thr)
                    gap, lo_b, hi_b, undecided = _stack_view(S, stack)
        has, rt, rx, rv, ru = True, t, x, v, u
        x1 = c00 * x + c01 * v + c02 * u
        v1 = c10 * x + c11 * v + c12 * u
        if (s0 * x1 <= 0.0 or not -limit <= x1 <= limit
                or (s0 * v < 0.0 < s0 * v1 and min(s0 * x, s0 * x1) <= h2 * max(-s0 * v, s0 * v1))):
            sampled = True
            break
        x, v = x1, v1
        k += 1
    _store(S, stack, energy, sq, res_t, res_f, nrows, t_prev, f_prev, seg_prev, st_t, st_f, st_seg, st_pend,
           st_any, xmax, ph_row, xp1, xp2, ph_gmax, ph_gmax_t, prev_d, prev_d_set, pl_val, pl_n, pl_t,
           im_l, im_l_t, im_r, im_r_t, xim, xim_l, gap)
    return k, x, v, u, has, rt, rx, rv, ru, sampled
