"""The sampled force loop of :func:`semidamp.sim.sampled.run_sampled`, compiled, for a
batch of scenarios of one shape, with the contact metrics accumulated on the fly.

Operation for operation the scalar loop (its tight path, its fast path of whole
sub-steps and its general path with event location, the resampling of an event on
a sample instant, the chatter and max-events rules), for the hybrid controller of
eqs. (3)/(9) with ideal sensors, no learner and the bilateral surface. Nothing but
the figures is kept.

A run is a resumable machine: :func:`setup` fills its state (the metric state of
:mod:`~semidamp.batch.accum`, the loop state ``Q`` and the step coefficients),
:func:`drive` runs the loop from there and :func:`close` writes the figures.
:func:`run_serial` runs each row straight through; :func:`semidamp.batch.lanes.run_lanes`,
the kernel :func:`semidamp.batch.run` uses, runs the approaches of many rows side by side
and the rest of each run here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import accum as A
from ._jit import borrowed
from .figures import finish as write_figures
from .held import held_coefficients
from .locate import candidate, locate
from .tight import law as _law
from .tight import surface
from .tight import tight

__all__ = ["run_serial", "setup", "drive", "close", "region", "P_SIZE", "ST_SIZE", "Q_SIZE", "DONE", "READY",
           "FAIL_NONE", "FAIL_DIVERGED", "FAIL_EVENTS", "FAIL_CHATTER"]

#: Parameter slots: M, b, k_e, b_e, F_d, k_p2, b_f, λ, b_v,max, T, duration, x0, ẋ0,
#: divergence limit, max events, k_p1, k_d, n, then the n ascending offsets of p(t).
P_SIZE = 18 + 8
#: Status slots: success, failure code, time of the failure [s], events, fallback.
ST_SIZE = 5
FAIL_NONE, FAIL_DIVERGED, FAIL_EVENTS, FAIL_CHATTER = 0, 1, 2, 3
_CHUNK = 1 << 16          # RowBuffer.CHUNK: the tight loop hands over to the general path this often
_CHATTER = 3


@borrowed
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


#: Slots of a run's loop state ``Q`` (what :func:`drive` keeps between calls): the
#: period k, x [m], ẋ [m/s], the last command u [N], the previous row of the open segment
#: (has, t, x, ẋ, F_c), the side s0, events, stuck events, resample, failure code and time,
#: then the run's constants (sub-steps m, step h [s], periods, whole periods) and the
#: machine's phase, the tight loop's last period and the ``sampled`` flag.
(Q_K, Q_X, Q_V, Q_U, Q_HAS, Q_RT, Q_RX, Q_RV, Q_RU, Q_S0, Q_EVENTS, Q_STUCK, Q_RESAMPLE, Q_FAIL, Q_TFAIL,
 Q_M, Q_H, Q_NPER, Q_NFULL, Q_PHASE, Q_KSTOP, Q_SAMPLED) = range(22)
Q_SIZE = 22
_TOP, _TIGHT, _GENERAL = 0, 1, 2          # phases of drive
DONE, READY = 0, 1                        # what drive returns


@njit(cache=True)
def setup(p, S, stack, Q, CF, ND):
    """Start the run of the parameter row ``p``: the metric state (S, stack), the loop
    state Q (:data:`Q_SIZE`), and per region r (0 free, 1 contact) the step coefficients
    CF[r] (6) and the Gauss–Legendre rows ND[r] (5×6)."""
    M, fric, ke_e, be_e = p[0], p[1], p[2], p[3]
    T, x, v = p[9], p[11], p[12]
    S0, stack0 = A.new_state(p[4])
    S[:] = S0
    stack[:, :] = stack0
    rho = max(_rho(M, fric, ke_e, be_e), _rho(M, fric, 0.0, 0.0))
    m = max(1, math.ceil(T * rho / 0.25 - 1e-9))
    h = T / m
    for r in range(2):
        ke, be = (ke_e, be_e) if r == 1 else (0.0, 0.0)
        q = held_coefficients(M, fric + be, ke, h)
        for i in range(6):
            CF[r, i] = q[i]
        ND[r, :, :] = _nodes(M, fric + be, ke, h)
    s0 = -1.0 if (x == 0.0 and 1.0 * v < 0.0) else (1.0 if x >= 0.0 else -1.0)
    if s0 > 0.0:
        S[A.TFC], S[A.VFC] = 0.0, v
    A.begin_segment(S, stack, s0 > 0.0, 0.0)
    Q[:] = 0.0
    Q[Q_X], Q[Q_V], Q[Q_S0], Q[Q_M], Q[Q_H] = x, v, s0, m, h
    Q[Q_NPER] = math.ceil(p[10] / T - 1e-9)
    Q[Q_NFULL] = int(p[10] / T * (1 + 1e-12))
    Q[Q_PHASE] = _TOP


@borrowed
def region(p, s0):
    """(r, k_e, b_e, c, k) of the side s0: the region index of CF/ND, F = k_e x + b_e ẋ,
    the plant's c = b + b_e [N·s/m] and k = k_e [N/m]."""
    ke, be = (p[2], p[3]) if s0 > 0.0 else (0.0, 0.0)
    return (1 if s0 > 0.0 else 0), ke, be, p[1] + be, ke


@borrowed
def _tight(p, S, stack, Q, CF, ND, k_stop):
    """:func:`~semidamp.batch.tight.tight` from the loop state Q up to k_stop; returns ``sampled``."""
    r, ke, be, c, kk = region(p, Q[Q_S0])
    cf = (CF[r, 0], CF[r, 1], CF[r, 2], CF[r, 3], CF[r, 4], CF[r, 5])
    k, x, v, u, has, rt, rx, rv, ru, sampled = tight(
        p, S, stack, int(Q[Q_K]), k_stop, p[9], Q[Q_X], Q[Q_V], Q[Q_U], Q[Q_HAS] == 1.0, Q[Q_RT], Q[Q_RX],
        Q[Q_RV], Q[Q_RU], ke, be, c, kk, cf, ND[r], Q[Q_H], Q[Q_S0], p[13], p[0])
    Q[Q_K], Q[Q_X], Q[Q_V], Q[Q_U], Q[Q_HAS] = k, x, v, u, 1.0 if has else 0.0
    Q[Q_RT], Q[Q_RX], Q[Q_RV], Q[Q_RU] = rt, rx, rv, ru
    return sampled


@borrowed
def drive(p, S, stack, Q, CF, ND, lanes):
    """Run the loop of ``sim.sampled`` from the state Q until the run ends (returns
    :data:`DONE`; then :func:`close`). With ``lanes`` > 0, the tight loop runs at most
    ``lanes`` periods per call and :data:`READY` is returned when the next period is a
    tight-loop period (k < Q[Q_KSTOP] in phase tight), for a caller that runs such
    periods itself (:mod:`~semidamp.batch.lanes`) and calls again at one it does not."""
    one_step = Q[Q_M] == 1.0
    while True:
        phase = Q[Q_PHASE]
        if phase == _TOP:
            if Q[Q_K] >= Q[Q_NPER]:
                return DONE
            if one_step and Q[Q_RESAMPLE] == 0.0:
                Q[Q_KSTOP] = min(Q[Q_NFULL], Q[Q_K] + _CHUNK)
                Q[Q_PHASE] = _TIGHT
                if lanes > 0 and Q[Q_K] < Q[Q_KSTOP]:
                    return READY
            else:
                Q[Q_PHASE], Q[Q_SAMPLED] = _GENERAL, 0.0
        elif phase == _TIGHT:
            k_stop = int(Q[Q_KSTOP])
            sampled = _tight(p, S, stack, Q, CF, ND, min(k_stop, int(Q[Q_K]) + lanes) if lanes > 0 else k_stop)
            if lanes > 0 and not sampled and Q[Q_K] < k_stop:
                return READY
            if Q[Q_K] >= Q[Q_NPER]:
                return DONE
            Q[Q_PHASE], Q[Q_SAMPLED] = _GENERAL, 1.0 if sampled else 0.0
        else:
            if _period(p, S, stack, Q, CF, ND):
                return DONE
            Q[Q_PHASE] = _TOP


@borrowed
def _period(p, S, stack, Q, CF, ND):
    """One period k of the general path (after the tight loop stopped there, when
    Q[Q_SAMPLED]): sub-steps, event location, resampling, divergence. True when the run
    failed."""
    M, fric = p[0], p[1]
    T, t_end, limit, max_events = p[9], p[10], p[13], p[14]
    k, x, v, u, s0 = int(Q[Q_K]), Q[Q_X], Q[Q_V], Q[Q_U], Q[Q_S0]
    has, rt, rx, rv, ru = Q[Q_HAS] == 1.0, Q[Q_RT], Q[Q_RX], Q[Q_RV], Q[Q_RU]
    events, stuck, resample = int(Q[Q_EVENTS]), int(Q[Q_STUCK]), Q[Q_RESAMPLE] == 1.0
    m, h, sampled = int(Q[Q_M]), Q[Q_H], Q[Q_SAMPLED] == 1.0
    r, ke, be, c, kk = region(p, s0)
    nd = ND[r]
    full_period = T * (1 - 1e-12)
    fail, t_fail = FAIL_NONE, 0.0
    t = k * T
    t_next = (k + 1) * T
    if t_next > t_end:
        t_next = t_end
    if not sampled:
        u = _law(p, surface(p), t, x, v, ke * x + be * v)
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
        c00, c01, c02, c10, c11, c12 = CF[r, 0], CF[r, 1], CF[r, 2], CF[r, 3], CF[r, 4], CF[r, 5]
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
        r, ke, be, c, kk = region(p, s0)
        nd = ND[r]
        A.begin_segment(S, stack, s0 > 0.0, te)
        x, v, tc = xe, ve, te
        A.row(S, stack, tc, x, ke * x + be * v, M, c, kk, ke, be, tc, x, v, u)
        has, rt, rx, rv, ru = True, tc, x, v, u
        if te - t <= 1e-9 * T:
            resample = True
            break
        i = max(i, int((te - t) / h))
    if fail == FAIL_NONE and not resample:
        if not (math.isfinite(x) and abs(x) <= limit):
            A.interval(S, M, c, kk, ke, be, rt, rx, rv, t_next, x, v, ru, u, nd, h)
            A.row(S, stack, t_next, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
            fail, t_fail = FAIL_DIVERGED, t_next
        else:
            k += 1
    Q[Q_K], Q[Q_X], Q[Q_V], Q[Q_U], Q[Q_S0] = k, x, v, u, s0
    Q[Q_HAS], Q[Q_RT], Q[Q_RX], Q[Q_RV], Q[Q_RU] = 1.0 if has else 0.0, rt, rx, rv, ru
    Q[Q_EVENTS], Q[Q_STUCK], Q[Q_RESAMPLE] = events, stuck, 1.0 if resample else 0.0
    Q[Q_FAIL], Q[Q_TFAIL] = fail, t_fail
    return fail != FAIL_NONE


@borrowed
def close(p, S, stack, Q, CF, ND, out, status):
    """End a run that :func:`drive` returned DONE for: the last row (unless it failed),
    then the figures and status (:func:`finish`)."""
    fail = int(Q[Q_FAIL])
    if fail == FAIL_NONE:
        M, t_end = p[0], p[10]
        r, ke, be, c, kk = region(p, Q[Q_S0])
        x, v, u, h = Q[Q_X], Q[Q_V], Q[Q_U], Q[Q_H]
        rt, rx, rv, ru = Q[Q_RT], Q[Q_RX], Q[Q_RV], Q[Q_RU]
        A.interval(S, M, c, kk, ke, be, rt, rx, rv, t_end, x, v, ru, u, ND[r], h)
        A.row(S, stack, t_end, x, ke * x + be * v, M, c, kk, ke, be, rt, rx, rv, ru)
    finish(S, stack, out, status, fail, Q[Q_TFAIL], int(Q[Q_EVENTS]))


@njit(cache=True)
def _run(p, out, status):
    S, stack = np.empty(A.N_SLOTS), np.empty((A.STACK, 7))
    Q, CF, ND = np.empty(Q_SIZE), np.empty((2, 6)), np.empty((2, 5, 6))
    setup(p, S, stack, Q, CF, ND)
    drive(p, S, stack, Q, CF, ND, 0)
    close(p, S, stack, Q, CF, ND, out, status)


@borrowed
def count_event(events, stuck, max_events, te, tc):
    """One more event at te [s] after the step start tc [s]: (events, stuck, failure code)
    by the scalar loop's rules (``sim.max_events``; more than ``_CHATTER`` events in a row
    that do not advance time is chattering); both kernels."""
    events += 1
    if events >= max_events:
        return events, stuck, FAIL_EVENTS
    stuck = stuck + 1 if te <= tc else 0
    return events, stuck, FAIL_CHATTER if stuck > _CHATTER else FAIL_NONE


@borrowed
def finish(S, stack, out, status, fail, t_fail, events):
    """The figures into ``out`` and the run's status into ``status`` (:data:`ST_SIZE`
    values: success, failure code, its time [s], events, fallback flag); both kernels."""
    write_figures(S, stack, out)
    status[0] = 1.0 if fail == FAIL_NONE else 0.0
    status[1] = fail
    status[2] = t_fail
    status[3] = events
    status[4] = S[A.FALLBACK]


@njit(cache=True)
def run_serial(P, OUT, STATUS):
    """Run every row of P (parameters, :data:`P_SIZE` columns) into OUT
    (``accum.N_OUT`` figures) and STATUS (:data:`ST_SIZE` values), one after the other."""
    for i in range(P.shape[0]):
        _run(P[i], OUT[i], STATUS[i])
