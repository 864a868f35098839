"""Velocity ("speed") mode, as the UR10 runs the paper's experiments (section 5.2).

Every period k: measure x_k, ẋ_k, F_k through the sensors; the
:class:`~semidamp.control.speed.SpeedMode` (the robot PC's part) computes F_c,k,
integrates the admittance v_cmd,k = v_cmd,k−1 + T (F_c,k − F_k)/M (M =
``controller.mass``) and saturates at ``actuator.max_speed``; the robot delays the
reference by ``actuator.delay`` periods (:class:`DelayLine`) and holds it over the
period. The
robot's velocity follows the held reference v_r through a first-order lag τ and an
acceleration limit a (either may be off). A position-controlled robot is not moved by
the contact force, so the motion is piecewise linear with closed-form pieces:

- τ = 0, no limit: ẋ = v_r (the velocity jumps at the sample);
- τ > 0: τ v̇ = v_r − v;
- a limit: v̇ = ±a while |v_r − v| > a τ (until v = v_r when τ = 0), then the lag.

Each piece is propagated exactly by the closed form of z = [x, ẋ, w] (w = v_r or ±a;
:func:`advance`, equal to the matrix exponential; on floats in the loop, on arrays
for the dense solution), and contact/release are located on it by the event engine.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .common import RowBuffer, sampler
from .engine import Switching
from .result import Event, Segment

__all__ = ["run_velocity", "speed_plant", "velocity_pieces", "DelayLine"]

_CONST = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])   # ẋ = v, v̇ = 0
_ACCEL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])   # ẋ = v, v̇ = w


def _lag(tau: float) -> np.ndarray:
    return np.array([[0.0, 1.0, 0.0], [0.0, -1.0 / tau, 1.0 / tau], [0.0, 0.0, 0.0]])


def closed_form(kind: str, lag: float):
    """Vectorised exact propagator ``f(z, dt)`` of one kind of piece (z rows [x, ẋ, w]):
    :func:`advance` on arrays."""
    def f(z, dt):
        z = np.atleast_2d(z)
        x, v, _ = advance(kind, z[:, 0], z[:, 1], z[:, 2], dt, lag, np.exp)
        return np.column_stack([x, np.broadcast_to(v, x.shape), z[:, 2]])
    return f


def advance(kind: str, x, v, w, dt, lag: float, exp=math.exp):
    """(x, ẋ, ẍ) after dt of one piece (the one home of the closed forms): ``"const"``
    ẋ = v; ``"accel"`` v̇ = w; ``"lag"`` τ v̇ = w − v. On floats (``exp = math.exp``) or
    arrays (``exp = np.exp``); x [m], v [m/s], w [m/s or m/s²], dt [s], lag τ [s]."""
    if kind == "const":
        return x + v * dt, v, 0.0
    if kind == "accel":
        return x + v * dt + 0.5 * w * dt * dt, v + w * dt, w
    rate = 1.0 / lag                                 # (batch.motion.advance: the same operations)
    e = exp(-dt * rate)
    gap = v - w
    v1 = w + gap * e
    return x + w * dt + gap * lag * (1.0 - e), v1, (w - v1) * rate


def velocity_pieces(v: float, v_ref: float, lag: float, accel_limit: float, dt: float):
    """The pieces (kind, A, w, duration) of the velocity response over ``dt`` seconds.

    ``kind`` is ``"accel"`` (v̇ = w = ±a), ``"lag"`` (τ v̇ = w − v, w = v_r) or
    ``"const"`` (v̇ = 0); durations sum to ``dt``.
    """
    pieces = []
    gap = v_ref - v
    if math.isfinite(accel_limit):
        a = accel_limit
        t_sat = (abs(gap) - a * lag) / a if lag > 0 else abs(gap) / a
        if t_sat > 0:
            d = min(t_sat, dt)
            pieces.append(("accel", _ACCEL, math.copysign(a, gap), d))
            dt -= d
    if dt > 0:
        pieces.append(("lag", _lag(lag), v_ref, dt) if lag > 0 else ("const", _CONST, 0.0, dt))
    return pieces


class DelayLine:
    """The robot's command delay: the reference sent d periods ago (the line starts
    full of ``initial``; a simulation-only effect, the robot's latency).

    Parameters
    ----------
    delay : int
        d [periods], >= 0.
    initial : float
        Value before the first d commands arrive [m/s].
    """

    def __init__(self, delay: int, initial: float = 0.0) -> None:
        self.queue = deque([float(initial)] * delay)

    def __call__(self, value: float) -> float:
        """Push this period's value; return the one sent d periods ago."""
        q = self.queue
        if not q:
            return value
        q.append(value)
        return q.popleft()


def _accel(kind: str, v: float, w: float, lag: float) -> float:
    return 0.0 if kind == "const" else (w if kind == "accel" else (w - v) * (1.0 / lag))


def run_velocity(scenario, speed, contact, learning, sensors) -> tuple[list[Segment], list[Event], bool, str]:
    """Simulate the speed-mode loop; returns segments, events, success and message.

    ``speed`` is the :class:`~semidamp.control.speed.SpeedMode` (reset to the initial
    velocity) that turns the force law into the velocity reference; the robot is
    :func:`speed_plant`, stepped once per period.
    """
    sample = sampler(sensors, learning, speed.kernel(), scenario.controller.period)
    plant = speed_plant(scenario, contact)
    send = plant.send
    try:
        t, x, v, ke, be, _ = next(plant)
        while True:                                            # section 5.2, one period each
            t, x, v, ke, be, _ = send(sample(t, x, v, ke, be))
    except StopIteration as done:
        return done.value


def speed_plant(scenario, contact):
    """The speed-mode robot of a scenario, as a generator stepped once per period.

    It yields the true state at each sample, ``(t, x, ẋ, k, b, in_contact)`` (F_e = k x + b ẋ
    in the current contact region), and is sent the period's command
    ``(F_c, mode, b_v, v_ref)``: it delays v_ref by ``actuator.delay`` periods, follows
    it through the lag and acceleration limit to the next sample, and locates contact
    and release on the exact pieces. Only v_ref moves the robot; F_c, mode and b_v are
    recorded. Its return value (``StopIteration.value``) is ``(segments, events,
    success, message)``, after ``sim.duration`` or at a failure. The simulator and
    :class:`~semidamp.robot.sim.SimRobot` both run it.
    """
    sim, T, act = scenario.sim, scenario.controller.period, scenario.actuator
    t_end, limit, lag = sim.duration, sim.divergence_limit, act.lag
    x, v = scenario.initial.position, scenario.initial.velocity
    sw = Switching(contact, (), x, v, None, sim.max_events, limit)
    signs = sw.signs
    segments: list[Segment] = []
    rows = RowBuffer(7)                         # (t, x, v, w, mode, b_v, F_c)
    add = rows.append
    seg_kind = [None]
    u = mode = bv = w = 0.0
    follows = lag == 0.0 and not math.isfinite(act.accel_limit)
    delayed = DelayLine(act.delay, scenario.initial.velocity)
    kinds = {"const": _CONST, "accel": _ACCEL, "lag": _lag(lag) if lag > 0 else None}

    def close(sgn=None):
        if not len(rows):
            return
        sgn = signs if sgn is None else sgn
        a = rows.array()
        ke, be = sw.piece(sgn)
        segments.append(Segment(t=a[:, 0], z=a[:, 1:4], ke=ke, be=be, contact=sgn[0] > 0,
                                A=kinds[seg_kind[0]], law=None, mode=a[:, 4].astype(int), damping=a[:, 5],
                                command=a[:, 6], propagator=closed_form(seg_kind[0], lag)))

    def new_segment():
        nonlocal rows, add
        rows = RowBuffer(7)
        add = rows.append

    ke, be = sw.piece()
    n_periods = math.ceil(t_end / T - 1e-9)
    may_cross = sw.may_cross
    for k in range(n_periods):
        t = k * T
        t_next = min((k + 1) * T, t_end)
        held = mode, bv, u                                     # the last period's, for a closing row
        u, mode, bv, v_ref = yield t, x, v, ke, be, signs[0] > 0       # section 5.2
        if act.delay:
            v_ref = delayed(v_ref)
        if follows:
            if sw.flips(x, v_ref):                             # the jump itself crosses a guard
                old = list(signs)
                add((t, x, v, w, *held))                       # the left limit closes the segment
                close(old)
                new_segment()
                fail = sw.jump(t, x, v_ref)
                if fail:
                    return segments, sw.events, False, fail
                ke, be = sw.piece()
            v = v_ref                                          # follows exactly: the velocity jumps
            d = t_next - t
            x1 = x + v * d                                     # advance("const", ...), on the fast path:
            if seg_kind[0] == "const" and d > 0 and not may_cross(x, v, 0.0, x1, v, 0.0, d):
                add((t, x, v, 0.0, mode, bv, u))               # no possible crossing in the period
                x = x1
                pieces = ()
            else:
                pieces = (("const", _CONST, 0.0, d),)
        else:
            pieces = velocity_pieces(v, v_ref, lag, act.accel_limit, t_next - t)
        tc = t
        for kind, A, w, d in pieces:
            t1 = tc + d
            if seg_kind[0] is not None and kind != seg_kind[0]:
                # the dynamics change: end the segment here and start a new one at this point
                add((tc, x, v, rows.last()[3] if len(rows) else w, mode, bv, u))
                close()
                new_segment()
            seg_kind[0] = kind
            add((tc, x, v, w, mode, bv, u))
            while True:
                x1, v1, a1 = advance(kind, x, v, w, t1 - tc, lag)
                if t1 <= tc or not may_cross(x, v, _accel(kind, v, w, lag), x1, v1, a1, t1 - tc):
                    x, v, tc = x1, v1, t1
                    break
                # the piece's closed form on floats (as above: the compiled loop repeats it bit for bit)
                def evaluate(tt, kind=kind, x0=x, v0=v, w=w, ta=tc):
                    return advance(kind, x0, v0, w, tt - ta, lag)
                hit = sw.locate_interval(tc, t1, x, v, _accel(kind, v, w, lag), x1, v1, a1, evaluate)
                if hit is None:
                    x, v, tc = x1, v1, t1
                    break
                te, gi = hit
                ze = advance(kind, x, v, w, te - tc, lag)
                old = list(signs)
                xe, ve, fail = sw.cross(gi, te, ze[0], ze[1], tc)
                add((te, xe, ve, w, mode, bv, u))
                close(old)
                new_segment()
                if fail:
                    return segments, sw.events, False, fail
                ke, be = sw.piece()
                x, v, tc = xe, ve, te
                add((tc, x, v, w, mode, bv, u))
                if t1 <= tc:
                    break
        if len(rows.rows) >= RowBuffer.CHUNK:
            rows.pack()
        fail = None if abs(x) <= limit else sw.diverged(t_next, x)     # NaN and inf fail too
        if fail:
            add((t_next, x, v, w, mode, bv, u))
            close()
            return segments, sw.events, False, fail
    add((t_end, x, v, rows.last()[3] if len(rows) else 0.0, mode, bv, u))
    close()
    return segments, sw.events, True, "completed"
