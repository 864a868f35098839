"""The speed-mode loop of :func:`semidamp.sim.velocity.run_velocity`, compiled, for a
batch of scenarios, with the contact metrics accumulated on the fly (issue 11).

Operation for operation the scalar loop of section 5.2: at each sample the hybrid
force law (eqs. 3/9, :func:`~semidamp.batch.sampled._law`), the speed-mode admittance
of :class:`~semidamp.control.speed.SpeedMode` (with its saturation and, if set, its
anti-windup), the robot's command delay (whole periods), and the robot's velocity
response over the period in closed-form pieces (:func:`_pieces`, :func:`_advance`: an
acceleration-limited ramp, then the first-order lag or a constant velocity), with
contact and release located inside each piece by the rule of the scalar loop. Each
piece is, for the event location and the metrics, the held-input plant
M ẍ + c ẋ + k x = u of :mod:`~semidamp.batch.held` with (M, c, k, u) = (1, 0, 0, 0)
(constant velocity), (1, 0, 0, ±a) (ramp) or (τ, 1, 0, v_r) (lag), so the location
(:mod:`~semidamp.batch.locate`) and the accumulators (:mod:`~semidamp.batch.accum`)
are the force loop's own. Only ∫|F_c ẋ| dt is accumulated here, since the held command
F_c is not that input.

Not here (they run on the scalar path, see :func:`unsupported`): a learner, a sensor
model, the unilateral surface, controllers other than the paper's with the surface
known, and the ideal follower (lag 0 without an acceleration limit: its velocity jumps
at every sample).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import accum as A
from .held import held_coefficients, held_eval
from .locate import EPS, T_TOL, candidate, root_of
from .sampled import FAIL_CHATTER, FAIL_DIVERGED, FAIL_EVENTS, FAIL_NONE, P_SIZE, ST_SIZE, _law

__all__ = ["unsupported", "parameters", "run_speed", "run_speed_batch", "PS_SIZE"]

#: Parameter slots: the force loop's (:data:`~semidamp.batch.sampled.P_SIZE`), then
#: M_c (admittance mass), τ (lag), a (acceleration limit), d (delay, periods),
#: v_max, anti-windup (0/1).
PS_SIZE = P_SIZE + 6
_MC, _LAG, _ACC, _DELAY, _VMAX, _AW = range(P_SIZE, P_SIZE + 6)
_CONST, _RAMP, _LAGK = 0, 1, 2          # kinds of piece: ẋ = v; v̇ = ±a; τ v̇ = v_r − v
_CHATTER = 3                             # sim.engine.CHATTER
#: Peaks closer than this (relative) tie: see :func:`_tie`.
TIE = 1e-12


def unsupported(scenario) -> str | None:
    """Why the compiled speed-mode loop cannot run ``scenario`` exactly, or None.

    Parameters
    ----------
    scenario : Scenario
        A speed-mode scenario (``actuator.mode = "velocity"``).

    Returns
    -------
    str or None
    """
    from ..control import believed_surface
    c, a = scenario.controller, scenario.actuator
    if a.mode != "velocity":
        return f"actuator.mode = {a.mode}: not the speed-mode loop"
    if not c.period > 0:
        return "speed mode needs a sampled loop (controller.period > 0)"
    if scenario.estimator.method != "none":
        return (f"speed mode with a learner (estimator.method = {scenario.estimator.method}): "
                "not in the batched kernel yet")
    if not scenario.sensor.ideal:
        return "speed mode with a sensor model: not in the batched kernel yet"
    if scenario.environment.unilateral:
        return "speed mode on a unilateral surface (a second guard): not in the batched kernel yet"
    if c.kind != "paper" or believed_surface(scenario) != (0.0, 0.0, False):
        return f"speed mode with controller.kind = {c.kind} or a surface not where it is: not in the batched kernel"
    if a.lag == 0.0 and not math.isfinite(a.accel_limit):
        return "speed mode with an ideal follower (lag 0, no acceleration limit): not in the batched kernel yet"
    return None


def parameters(scenario) -> np.ndarray:
    """The kernel's parameter row of a speed-mode scenario (:data:`PS_SIZE` values).

    Parameters
    ----------
    scenario : Scenario
    """
    from ..control import make_controller, make_speed_mode
    from . import parameters as force_parameters
    a = scenario.actuator
    speed = make_speed_mode(scenario, make_controller(scenario))
    p = np.zeros(PS_SIZE)
    p[:P_SIZE] = force_parameters(scenario)
    p[P_SIZE:] = (speed.mass, a.lag, a.accel_limit, a.delay, speed.max_speed, 1.0 if speed.anti_windup else 0.0)
    return p


@njit(cache=True)
def _advance(kind, x, v, w, dt, lag):
    """(x, ẋ, ẍ) after dt [s] of one piece: ``sim.velocity.advance`` on floats."""
    if kind == _CONST:
        return x + v * dt, v, 0.0
    if kind == _RAMP:
        return x + v * dt + 0.5 * w * dt * dt, v + w * dt, w
    e = math.exp(-dt / lag)
    gap = v - w
    v1 = w + gap * e
    return x + w * dt + gap * lag * (1.0 - e), v1, (w - v1) / lag


@njit(cache=True)
def _accel(kind, v, w, lag):
    return 0.0 if kind == _CONST else (w if kind == _RAMP else (w - v) / lag)


@njit(cache=True)
def _pieces(v, v_ref, lag, acc, dt):
    """``sim.velocity.velocity_pieces``: (n, kind₀, w₀, d₀, kind₁, w₁, d₁)."""
    n, k0, w0, d0 = 0, 0, 0.0, 0.0
    gap = v_ref - v
    if math.isfinite(acc):
        t_sat = (abs(gap) - acc * lag) / acc if lag > 0 else abs(gap) / acc
        if t_sat > 0:
            d = min(t_sat, dt)
            n, k0, w0, d0 = 1, _RAMP, math.copysign(acc, gap), d
            dt -= d
    if dt > 0:
        k1, w1 = (_LAGK, v_ref) if lag > 0 else (_CONST, 0.0)
        if n == 0:
            return 1, k1, w1, dt, 0, 0.0, 0.0
        return 2, k0, w0, d0, k1, w1, dt
    return n, k0, w0, d0, 0, 0.0, 0.0


@njit(cache=True)
def _fdp(which, sign, s, kind, x0, v0, w, lag, ta, t):
    """(f, f') at t [s] on a piece that starts at (ta, x0, v0): which 0 is the guard
    (s·x, s·ẋ), 1 its slope (sign·s·ẋ, sign·s·ẍ) (``events._refine``'s ``hboth``, ``fd``)."""
    x, v, a = _advance(kind, x0, v0, w, t - ta, lag)
    if which == 0:
        return s * x, s * v
    return sign * s * 1.0 * v, sign * s * 1.0 * a


@njit(cache=True)
def _newtonp(which, sign, s, kind, x0, v0, w, lag, ta, a, b, fa, fb):
    """``events._newton`` on :func:`_fdp`: the root in [a, b], f(a) >= 0 > f(b)."""
    if fb == 0.0:
        return b
    if fa <= 0.0:
        return a
    t = b - fb * (b - a) / (fb - fa)
    for _ in range(100):
        f, df = _fdp(which, sign, s, kind, x0, v0, w, lag, ta, t)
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


@njit(cache=True)
def _locatep(s, kind, x0, v0, a0, x1, v1, a1, w, lag, ta, tb):
    """The crossing time [s] of x = 0 out of side s in the piece [ta, tb], or NaN: the
    rule of ``events.first_crossing_between`` on the piece's closed form, as the scalar
    loop evaluates it (:func:`_advance`), so the event times are its own to the bit."""
    kc = candidate(s, x0, v0, a0, x1, v1, a1, tb - ta)
    if kc == 0:
        return math.nan
    ha, hb = s * x0, s * x1
    da, db = s * v0, s * v1
    if kc == 1:
        if ha <= 0.0 and da > 0.0:
            tm = _newtonp(1, 1.0, s, kind, x0, v0, w, lag, ta, ta, tb, da, db) if db < 0.0 else ta
            fa = ha if tm == ta else _fdp(0, 1.0, s, kind, x0, v0, w, lag, ta, tm)[0]
            return _newtonp(0, 1.0, s, kind, x0, v0, w, lag, ta, tm, tb, fa, hb)
        return _newtonp(0, 1.0, s, kind, x0, v0, w, lag, ta, ta, tb, ha, hb)
    tm = _newtonp(1, -1.0, s, kind, x0, v0, w, lag, ta, ta, tb, -da, -db)
    hm = _fdp(0, 1.0, s, kind, x0, v0, w, lag, ta, tm)[0]
    if hm >= 0.0:
        return math.nan
    return _newtonp(0, 1.0, s, kind, x0, v0, w, lag, ta, ta, tm, ha, hm)


@njit(cache=True)
def _held(kind, w, lag):
    """(M, c, k, u) of the held-input plant equal to a piece."""
    if kind == _CONST:
        return 1.0, 0.0, 0.0, 0.0
    if kind == _RAMP:
        return 1.0, 0.0, 0.0, w
    return lag, 1.0, 0.0, w


@njit(cache=True)
def _energy(S, M, c, k, ke, be, x0, v0, x1, v1, uh, fc, fc_right, dt, nodes, hn):
    """∫|F_c ẋ| dt [J] over one interval with F_c = ``fc`` [N] held while the robot moves
    as the held-input plant (M, c, k, uh); ``fc_right`` is the command logged at the end
    row. The split rule of ``accum.interval`` (and of the dense refiner), with F_c apart
    from the plant's input."""
    if fc == 0.0:
        return
    table = nodes.shape[0] == 5 and abs(dt - hn) <= 1e-9 * hn
    gl, lo, hi, turn = 0.0, min(fc * v0, fc_right * v1), max(fc * v0, fc_right * v1), False
    for j in range(5):
        if table:
            vj = nodes[j, 3] * x0 + nodes[j, 4] * v0 + nodes[j, 5] * uh
        else:
            q0, q1, q2, q3, q4, q5 = held_coefficients(M, c, k, A.GL_NODES[j] * dt)
            vj = q3 * x0 + q4 * v0 + q5 * uh
        pj = fc * vj
        gl += A.GL_WEIGHTS[j] * abs(pj)
        lo, hi = min(lo, pj), max(hi, pj)
        turn = turn or vj * v0 < 0.0
    if hi > 0.0 and lo < 0.0:                    # cut at the turning point of x, if any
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


@njit(cache=True)
def _row(S, stack, t, x, v, ke, be, M, c, k, tr, xr, vr, uh):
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
        _tie(S, r0, rt0, S[A.PH_RMAX], S[A.PH_RMAX_T])


@njit(cache=True)
def _tie(S, a, ta, b, tb):
    """Flag two peaks of F at different times that tie to rounding (``peak_time_s``
    then hinges on the last bit of each refinement: the scalar path decides)."""
    if a > -math.inf and ta != tb and abs(b - a) <= TIE * abs(b):
        S[A.FALLBACK] = max(S[A.FALLBACK], 6.0)


@njit(cache=True)
def _end_phase(S):
    """Before ``accum`` closes a contact phase: does its best peak tie the run's so far?"""
    if S[A.PH_ON] == 1.0:
        best, t = (S[A.PH_RMAX], S[A.PH_RMAX_T]) if S[A.PH_RMAX] > S[A.PH_GMAX] else (S[A.PH_GMAX], S[A.PH_GMAX_T])
        _tie(S, S[A.PEAK], S[A.PEAK_T], best, t)


@njit(cache=True)
def _table(kind, lag, h, out):
    """The rows (c0..c5) of ``held_coefficients`` of a piece at the 5 Gauss–Legendre
    nodes of a step h [s] (``accum.interval``'s table), in the piece's own closed form."""
    for j in range(5):
        s = A.GL_NODES[j] * h
        if kind == _LAGK:                        # x = x0 + τ(1−e) v0 + (s − τ(1−e)) v_r, e = exp(−s/τ)
            g = -math.expm1(-s / lag)
            out[j, 0], out[j, 1], out[j, 2], out[j, 3], out[j, 4], out[j, 5] = 1.0, lag * g, s - lag * g, 0.0, 1.0 - g, g
        else:                                    # x = x0 + s v0 + s²/2 a
            out[j, 0], out[j, 1], out[j, 2], out[j, 3], out[j, 4], out[j, 5] = 1.0, s, 0.5 * s * s, 0.0, 1.0, s


@njit(cache=True)
def _close(S, stack, R, t, x, v, fc, ke, be, nd_lag, nd_free, T, scratch):
    """A row at t [s] that ends the open interval (started at the row held in R:
    t, x, ẋ, kind, w, F_c, τ): its integrals, extrema and the row's figures."""
    rt, rx, rv, kind, w, rfc, lag = R[0], R[1], R[2], int(R[3]), R[4], R[5], R[6]
    M, c, k, uh = _held(kind, w, lag)
    if t > rt:                                   # (an interval of zero length adds nothing)
        dt, hn = t - rt, T
        nd = nd_lag if kind == _LAGK else nd_free
        if not abs(dt - T) <= 1e-9 * T:          # a piece shorter than the period
            _table(kind, lag, dt, scratch)
            nd, hn = scratch, dt
        e, fb = S[A.ENERGY], S[A.FALLBACK]
        A.interval(S, M, c, k, ke, be, rt, rx, rv, t, x, v, uh, uh, nd, hn)
        S[A.ENERGY], S[A.FALLBACK] = e, fb      # the plant's input is not F_c: ∫|F_c ẋ| is ours
        _energy(S, M, c, k, ke, be, rx, rv, x, v, uh, rfc, fc, dt, nd, hn)
    _row(S, stack, t, x, v, ke, be, M, c, k, rt, rx, rv, uh)


@njit(cache=True)
def _open(R, t, x, v, kind, w, fc):
    R[0], R[1], R[2], R[3], R[4], R[5] = t, x, v, kind, w, fc


@njit(cache=True)
def _run(p, out, status):
    ke_e, be_e = p[2], p[3]
    T, t_end, x, v, limit, max_events = p[9], p[10], p[11], p[12], p[13], p[14]
    Mc, lag, acc, delay, vmax, aw = p[_MC], p[_LAG], p[_ACC], int(p[_DELAY]), p[_VMAX], p[_AW] != 0.0
    S, stack = A.new_state(p[4])
    nd_free, nd_lag = np.empty((5, 6)), np.empty((5, 6))     # the node tables of a whole period
    _table(_CONST, lag, T, nd_free)
    if lag > 0.0:
        _table(_LAGK, lag, T, nd_lag)
    s0 = -1.0 if (x == 0.0 and 1.0 * v < 0.0) else (1.0 if x >= 0.0 else -1.0)
    if s0 > 0.0:
        S[A.TFC], S[A.VFC] = 0.0, v
    A.begin_segment(S, stack, s0 > 0.0, 0.0)
    ke, be = (ke_e, be_e) if s0 > 0.0 else (0.0, 0.0)
    v_cmd = v                                    # SpeedMode.reset(initial velocity)
    line = np.full(max(delay, 1), v)             # DelayLine, full of the initial velocity
    head = 0
    dv = acc * T
    scratch = np.empty((5, 6))
    R = np.zeros(7)                              # the open interval's first row (see _close)
    R[6] = lag
    seg_kind = -1
    n_periods = math.ceil(t_end / T - 1e-9)
    events, stuck, fail, t_fail = 0, 0, FAIL_NONE, 0.0
    u = 0.0
    for kp in range(n_periods):
        t = kp * T
        t_next = (kp + 1) * T
        if t_next > t_end:
            t_next = t_end
        F = ke * x + be * v
        u = _law(p, t, x, v, F)
        vr = v_cmd + T * (u - F) / Mc           # section 5.2: v_cmd,k = v_cmd,k−1 + T (F_c − F)/M
        if aw:                                   # anti-windup: the acceleration the robot applies
            if vr > v_cmd + dv:
                vr = v_cmd + dv
            elif vr < v_cmd - dv:
                vr = v_cmd - dv
        if vr > vmax:
            vr = vmax
        elif vr < -vmax:
            vr = -vmax
        v_cmd = vr
        if delay:                                # the reference sent d periods ago
            line[head], vr = vr, line[head]
            head = head + 1 if head + 1 < delay else 0
        npc, ka, wa, da, kb, wb, db = _pieces(v, vr, lag, acc, t_next - t)
        tc = t
        for ip in range(npc):
            kind, w, d = (ka, wa, da) if ip == 0 else (kb, wb, db)
            t1 = tc + d
            if seg_kind >= 0 and kind != seg_kind:
                # the dynamics change: the segment ends here and a new one starts at this point
                _close(S, stack, R, tc, x, v, u, ke, be, nd_lag, nd_free, T, scratch)
                S[A.SEG] += 1.0                  # the same contact phase goes on
                _row(S, stack, tc, x, v, ke, be, 1.0, 0.0, 0.0, tc, x, v, 0.0)
            elif seg_kind >= 0:
                _close(S, stack, R, tc, x, v, u, ke, be, nd_lag, nd_free, T, scratch)
            else:
                _row(S, stack, tc, x, v, ke, be, 1.0, 0.0, 0.0, tc, x, v, 0.0)
            seg_kind = kind
            _open(R, tc, x, v, kind, w, u)
            while True:
                x1, v1, a1 = _advance(kind, x, v, w, t1 - tc, lag)
                a0 = _accel(kind, v, w, lag)
                if t1 <= tc or candidate(s0, x, v, a0, x1, v1, a1, t1 - tc) == 0:
                    x, v, tc = x1, v1, t1
                    break
                te = _locatep(s0, kind, x, v, a0, x1, v1, a1, w, lag, tc, t1)
                if math.isnan(te):
                    x, v, tc = x1, v1, t1
                    break
                ve = _advance(kind, x, v, w, te - tc, lag)[1]
                xe = 0.0                         # snapped onto the surface
                s0 = -s0
                events += 1
                if events >= max_events:
                    fail = FAIL_EVENTS
                else:
                    stuck = stuck + 1 if te <= tc else 0
                    if stuck > _CHATTER:
                        fail = FAIL_CHATTER
                _close(S, stack, R, te, xe, ve, u, ke, be, nd_lag, nd_free, T, scratch)
                A.event(S, s0 > 0.0, te, ve)
                if fail != FAIL_NONE:
                    t_fail = te
                    break
                ke, be = (ke_e, be_e) if s0 > 0.0 else (0.0, 0.0)
                _end_phase(S)
                A.begin_segment(S, stack, s0 > 0.0, te)
                x, v, tc = xe, ve, te
                _row(S, stack, tc, x, v, ke, be, 1.0, 0.0, 0.0, tc, x, v, 0.0)
                _open(R, tc, x, v, kind, w, u)
                if t1 <= tc:
                    break
            if fail != FAIL_NONE:
                break
        if fail != FAIL_NONE:
            break
        if not abs(x) <= limit:                  # NaN and inf fail too
            _close(S, stack, R, t_next, x, v, u, ke, be, nd_lag, nd_free, T, scratch)
            fail, t_fail = FAIL_DIVERGED, t_next
            break
    if fail == FAIL_NONE:
        _close(S, stack, R, t_end, x, v, u, ke, be, nd_lag, nd_free, T, scratch)
    _end_phase(S)
    A.finish(S, stack, out)
    status[0] = 1.0 if fail == FAIL_NONE else 0.0
    status[1] = fail
    status[2] = t_fail
    status[3] = events
    status[4] = S[A.FALLBACK]


@njit(cache=True)
def run_speed_batch(P, OUT, STATUS):
    """Run every row of P (parameters, :data:`PS_SIZE` columns) into OUT
    (``accum.N_OUT`` figures) and STATUS (``sampled.ST_SIZE`` values)."""
    for i in range(P.shape[0]):
        _run(P[i], OUT[i], STATUS[i])


def run_speed(scenarios, *, fallback: bool = True) -> list:
    """The metrics of speed-mode scenarios from the compiled loop (every one must pass
    :func:`unsupported`).

    Parameters
    ----------
    scenarios : sequence of Scenario
    fallback : bool
        Give None for a run the kernel flags as undecidable (True: the caller runs it
        on the scalar path), or its figures anyway (False).

    Returns
    -------
    list of (metrics, success, message, "batch") or None
        As :func:`semidamp.batch.run`.
    """
    from . import _figures
    from .accum import N_OUT
    scenarios = list(scenarios)
    if not scenarios:
        return []
    P = np.stack([parameters(s) for s in scenarios])
    OUT, ST = np.empty((len(P), N_OUT)), np.empty((len(P), ST_SIZE))
    run_speed_batch(P, OUT, ST)
    return [None if fallback and ST[i, 4] else _figures(OUT[i], ST[i], s.sim.divergence_limit)
            for i, s in enumerate(scenarios)]
