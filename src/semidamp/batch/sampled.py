"""The sampled force loop of :func:`semidamp.sim.sampled.run_sampled`, compiled, for a
batch of scenarios of one shape, with the contact metrics accumulated on the fly.

Operation for operation the scalar loop (its tight path, its fast path of whole
sub-steps and its general path with event location, the resampling of an event on
a sample instant, the chatter and max-events rules), for the hybrid controller of
eqs. (3)/(9) with ideal sensors, no learner and the bilateral surface. Nothing but
the figures is kept.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import accum as A
from .held import held_coefficients
from .locate import candidate, locate
from .tight import law as _law
from .tight import tight

__all__ = ["run_batch", "P_SIZE", "ST_SIZE", "FAIL_NONE", "FAIL_DIVERGED", "FAIL_EVENTS", "FAIL_CHATTER"]

#: Parameter slots: M, b, k_e, b_e, F_d, k_p2, b_f, λ, b_v,max, T, duration, x0, ẋ0,
#: divergence limit, max events, k_p1, k_d, n, then the n ascending offsets of p(t).
P_SIZE = 18 + 8
#: Status slots: success, failure code, time of the failure [s], events, fallback.
ST_SIZE = 5
FAIL_NONE, FAIL_DIVERGED, FAIL_EVENTS, FAIL_CHATTER = 0, 1, 2, 3
_CHUNK = 1 << 16          # RowBuffer.CHUNK: the tight loop hands over to the general path this often
_CHATTER = 3


@njit(cache=True)
def _rho(M, fric, k, b):
    """Spectral radius of one region's (x, ẋ) block (``sim.linear.spectral_radius2``)."""
    cc, d = -k / M, -(fric + b) / M
    half_tr, det = 0.5 * (0.0 + d), 0.0 * d - 1.0 * cc
    disc = half_tr * half_tr - det
    if disc >= 0.0:
        r = math.sqrt(disc)
        return max(abs(half_tr + r), abs(half_tr - r))
    return math.sqrt(det)


@njit(cache=True)
def _nodes(M, c, k, h):
    out = np.empty((5, 6))
    for j in range(5):
        q = held_coefficients(M, c, k, A.GL_NODES[j] * h)
        for i in range(6):
            out[j, i] = q[i]
    return out


@njit(cache=True)
def _run(p, out, status):
    M, fric, ke_e, be_e = p[0], p[1], p[2], p[3]
    T, t_end, x, v, limit, max_events = p[9], p[10], p[11], p[12], p[13], p[14]
    S, stack = A.new_state(p[4])
    rho = max(_rho(M, fric, ke_e, be_e), _rho(M, fric, 0.0, 0.0))
    m = max(1, math.ceil(T * rho / 0.25 - 1e-9))
    h = T / m
    cc_in, cc_out = held_coefficients(M, fric + be_e, ke_e, h), held_coefficients(M, fric + 0.0, 0.0, h)
    nd_in, nd_out = _nodes(M, fric + be_e, ke_e, h), _nodes(M, fric + 0.0, 0.0, h)
    s0 = -1.0 if (x == 0.0 and 1.0 * v < 0.0) else (1.0 if x >= 0.0 else -1.0)
    if s0 > 0.0:
        S[A.TFC], S[A.VFC] = 0.0, v
    A.begin_segment(S, stack, s0 > 0.0, 0.0)
    ke, be = (ke_e, be_e) if s0 > 0.0 else (0.0, 0.0)
    c, kk = fric + be, ke
    cf, nd = (cc_in, nd_in) if s0 > 0.0 else (cc_out, nd_out)
    # the previous row of the open segment (t, x, ẋ, u), for the interval to the next one
    has, rt, rx, rv, ru = False, 0.0, 0.0, 0.0, 0.0
    n_periods = math.ceil(t_end / T - 1e-9)
    n_full = int(t_end / T * (1 + 1e-12))
    full_period = T * (1 - 1e-12)
    k, resample, u, events, stuck = 0, False, 0.0, 0, 0
    one_step = m == 1
    fail, t_fail = FAIL_NONE, 0.0
    while k < n_periods:
        sampled = False
        if one_step and not resample:
            k, x, v, u, has, rt, rx, rv, ru, sampled = tight(p, S, stack, k, min(n_full, k + _CHUNK), T, x, v, u,
                                                             has, rt, rx, rv, ru, ke, be, c, kk, cf, nd, h, s0, limit, M)
            if k >= n_periods:
                break
        t = k * T
        t_next = (k + 1) * T
        if t_next > t_end:
            t_next = t_end
        if not sampled:
            u = _law(p, t, x, v, ke * x + be * v)
            if resample:
                ru = u                                  # the event's row takes the new command
                resample = False
            else:
                if has:
                    A.interval(S, M, c, kk, ke, be, rt, rx, rv, t, x, v, ru, u, nd, h)
                A.row(S, stack, t, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
                has, rt, rx, rv, ru = True, t, x, v, u
        i = 0
        if t_next - t >= full_period and not sampled:
            c00, c01, c02, c10, c11, c12 = cf
            while i < m:
                x1 = c00 * x + c01 * v + c02 * u
                v1 = c10 * x + c11 * v + c12 * u
                if s0 * x1 <= 0.0 or (s0 * v < 0.0 < s0 * v1
                                      and min(s0 * x, s0 * x1) <= 2.0 * h * max(-s0 * v, s0 * v1)):
                    break
                x, v = x1, v1
                i += 1
                if i < m:
                    tr = t + i * h
                    A.interval(S, M, c, kk, ke, be, rt, rx, rv, tr, x, v, ru, u, nd, h)
                    A.row(S, stack, tr, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
                    has, rt, rx, rv, ru = True, tr, x, v, u
        tc = t_next if i == m else t + i * h
        while tc < t_next:
            t1 = min(t + (i + 1) * h, t_next)
            if t_next - t1 < 1e-12 * T:
                t1 = t_next
            q0, q1, q2, q3, q4, q5 = held_coefficients(M, c, kk, t1 - tc)
            x1, v1 = q0 * x + q1 * v + q2 * u, q3 * x + q4 * v + q5 * u
            a0, a1 = (u - c * v - kk * x) / M, (u - c * v1 - kk * x1) / M
            te = math.nan
            if candidate(s0, x, v, a0, x1, v1, a1, t1 - tc):
                te = locate(s0, M, c, kk, x, v, a0, x1, v1, a1, u, tc, t1)
            if math.isnan(te):
                x, v, tc = x1, v1, t1
                i += 1
                if tc < t_next:
                    A.interval(S, M, c, kk, ke, be, rt, rx, rv, tc, x, v, ru, u, nd, h)
                    A.row(S, stack, tc, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
                    has, rt, rx, rv, ru = True, tc, x, v, u
                continue
            q0, q1, q2, q3, q4, q5 = held_coefficients(M, c, kk, te - tc)
            ve = q3 * x + q4 * v + q5 * u
            xe = 0.0                                     # snapped onto the surface
            s0 = -s0
            events, stuck, fail = count_event(events, stuck, max_events, te, tc)
            if te > tc:
                A.interval(S, M, c, kk, ke, be, rt, rx, rv, te, xe, ve, ru, u, nd, h)
                A.row(S, stack, te, xe, ke * xe + be * ve, M, c, kk, ke, be, rt, rx, rv, ru)
            A.event(S, s0 > 0.0, te, ve)
            if fail != FAIL_NONE:
                t_fail = te
                break
            ke, be = (ke_e, be_e) if s0 > 0.0 else (0.0, 0.0)
            c, kk = fric + be, ke
            cf, nd = (cc_in, nd_in) if s0 > 0.0 else (cc_out, nd_out)
            A.begin_segment(S, stack, s0 > 0.0, te)
            x, v, tc = xe, ve, te
            A.row(S, stack, tc, x, ke * x + be * v, M, c, kk, ke, be, tc, x, v, u)
            has, rt, rx, rv, ru = True, tc, x, v, u
            if te - t <= 1e-9 * T:
                resample = True
                break
            i = max(i, int((te - t) / h))
        if fail != FAIL_NONE:
            break
        if resample:
            continue
        if not (math.isfinite(x) and abs(x) <= limit):
            A.interval(S, M, c, kk, ke, be, rt, rx, rv, t_next, x, v, ru, u, nd, h)
            A.row(S, stack, t_next, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
            fail, t_fail = FAIL_DIVERGED, t_next
            break
        k += 1
    if fail == FAIL_NONE:
        A.interval(S, M, c, kk, ke, be, rt, rx, rv, t_end, x, v, ru, u, nd, h)
        A.row(S, stack, t_end, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
    finish(S, stack, out, status, fail, t_fail, events)


@njit(cache=True)
def count_event(events, stuck, max_events, te, tc):
    """One more event at te [s] after the step start tc [s]: (events, stuck, failure code)
    by the scalar loop's rules (``sim.max_events``; more than ``_CHATTER`` events in a row
    that do not advance time is chattering); both kernels."""
    events += 1
    if events >= max_events:
        return events, stuck, FAIL_EVENTS
    stuck = stuck + 1 if te <= tc else 0
    return events, stuck, FAIL_CHATTER if stuck > _CHATTER else FAIL_NONE


@njit(cache=True)
def finish(S, stack, out, status, fail, t_fail, events):
    """The figures into ``out`` and the run's status into ``status`` (:data:`ST_SIZE`
    values: success, failure code, its time [s], events, fallback flag); both kernels."""
    A.finish(S, stack, out)
    status[0] = 1.0 if fail == FAIL_NONE else 0.0
    status[1] = fail
    status[2] = t_fail
    status[3] = events
    status[4] = S[A.FALLBACK]


@njit(cache=True)
def run_batch(P, OUT, STATUS):
    """Run every row of P (parameters, :data:`P_SIZE` columns) into OUT
    (``accum.N_OUT`` figures) and STATUS (:data:`ST_SIZE` values)."""
    for i in range(P.shape[0]):
        _run(P[i], OUT[i], STATUS[i])
