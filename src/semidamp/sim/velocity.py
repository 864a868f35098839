"""Velocity ("speed") mode, as the UR10 runs the paper's experiments (section 5.2).

Every period k: measure x_k, ẋ_k, F_k through the sensors; the
:class:`~semidamp.control.speed.SpeedMode` computes F_c,k, integrates the admittance
v_cmd,k = v_cmd,k−1 + T (F_c,k − F_k)/M (M = ``controller.mass``), saturates at
``actuator.max_speed`` and delays by ``actuator.delay`` periods; the reference is held
over the period. The
robot's velocity follows the held reference v_r through a first-order lag τ and an
acceleration limit a (either may be off). A position-controlled robot is not moved by
the contact force, so the motion is piecewise linear with closed-form pieces:

- τ = 0, no limit: ẋ = v_r (the velocity jumps at the sample);
- τ > 0: τ v̇ = v_r − v;
- a limit: v̇ = ±a while |v_r − v| > a τ (until v = v_r when τ = 0), then the lag.

Each piece is propagated exactly by the matrix exponential of z = [x, ẋ, w] (w = v_r or
±a), and contact/release are located on it as in the force-mode loops.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.base import Measurement
from .common import GuardSet, cross, diverged
from .events import find_first_crossing
from .result import Event, Segment

__all__ = ["run_velocity", "velocity_pieces"]

_CONST = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])   # ẋ = v, v̇ = 0
_ACCEL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])   # ẋ = v, v̇ = w


def _lag(tau: float) -> np.ndarray:
    return np.array([[0.0, 1.0, 0.0], [0.0, -1.0 / tau, 1.0 / tau], [0.0, 0.0, 0.0]])


def closed_form(kind: str, lag: float):
    """Vectorised exact propagator ``f(z, dt)`` of one kind of piece (z rows [x, ẋ, w])."""
    if kind == "const":
        def f(z, dt):
            z = np.atleast_2d(z)
            return np.column_stack([z[:, 0] + z[:, 1] * dt, z[:, 1], z[:, 2]])
    elif kind == "accel":
        def f(z, dt):
            z = np.atleast_2d(z)
            return np.column_stack([z[:, 0] + z[:, 1] * dt + 0.5 * z[:, 2] * dt * dt,
                                    z[:, 1] + z[:, 2] * dt, z[:, 2]])
    else:
        def f(z, dt):
            z = np.atleast_2d(z)
            e = np.exp(-np.asarray(dt) / lag)
            gap = z[:, 1] - z[:, 2]
            return np.column_stack([z[:, 0] + z[:, 2] * dt + gap * lag * (1.0 - e), z[:, 2] + gap * e, z[:, 2]])
    return f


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


def run_velocity(scenario, speed, contact, learning, sensors) -> tuple[list[Segment], list[Event], bool, str]:
    """Simulate the speed-mode loop; returns segments, events, success and message.

    ``speed`` is the :class:`~semidamp.control.speed.SpeedMode` (reset to the initial
    velocity) that turns the force law into the velocity reference.
    """
    sim, T, act = scenario.sim, scenario.controller.period, scenario.actuator
    t_end, limit = sim.duration, sim.divergence_limit
    x, v = scenario.initial.position, scenario.initial.velocity
    gs = GuardSet.build(contact.guards(), ())
    guards, signs = gs.guards, gs.initial_signs(x, v)
    if signs[0] > 0:
        learning.start(0.0)
    segments: list[Segment] = []
    events: list[Event] = []
    rows: list[tuple] = []                      # (t, x, v, w, mode, b_v, F_c)
    seg_A = [None]
    seg_kind = ["const"]
    u = mode = bv = 0.0

    def close(sgn=None):
        if not rows:
            return
        sgn = signs if sgn is None else sgn
        a = np.array(rows, dtype=float).reshape(-1, 7)
        ke, be = contact.piece(gs.split(sgn)[0])
        segments.append(Segment(t=a[:, 0].copy(), z=a[:, 1:4].copy(), ke=ke, be=be, contact=sgn[0] > 0,
                                A=seg_A[0], law=None, mode=a[:, 4].astype(int), damping=a[:, 5].copy(),
                                command=a[:, 6].copy(), propagator=closed_form(seg_kind[0], act.lag)))

    def add(t, x, v, w, A, kind):
        if seg_A[0] is not None and A is not seg_A[0] and not np.array_equal(A, seg_A[0]):
            # the dynamics change: end the segment here and start a new one at this point
            rows.append((t, x, v, rows[-1][3] if rows else w, mode, bv, u))
            close()
            rows.clear()
        seg_A[0] = A
        seg_kind[0] = kind
        rows.append((t, x, v, w, mode, bv, u))

    n_periods = math.ceil(t_end / T - 1e-9)
    for k in range(n_periods):
        t = k * T
        t_next = min((k + 1) * T, t_end)
        ke, be = contact.piece(gs.split(signs)[0])
        F_true = ke * x + be * v
        xm, vm, Fm = (x, v, F_true) if sensors.ideal else sensors.read(t, x, v, F_true, T)
        learning.observe(t, xm, vm, Fm, signs[0] > 0)
        u, mode, bv, v_ref = speed.step(t, Measurement(xm, vm, Fm))   # section 5.2
        if act.lag == 0.0 and not math.isfinite(act.accel_limit):
            v = v_ref                                          # follows exactly: the velocity jumps
        tc = t
        for kind, A, w, d in velocity_pieces(v, v_ref, act.lag, act.accel_limit, t_next - t):
            t1 = tc + d
            add(tc, x, v, w, A, kind)
            prop = closed_form(kind, act.lag)
            while True:
                z0 = np.array([x, v, w])
                z1 = prop(z0, t1 - tc)[0]
                x1, v1 = float(z1[0]), float(z1[1])
                ta, A_, zz0 = tc, A, z0

                def evaluate(tt, A=A_, z0=zz0, ta=ta, prop=prop):
                    zz = prop(z0, tt - ta)[0]
                    return zz[0], zz[1], float(A[1] @ zz)
                acc = [float(A[1] @ z0), float(A[1] @ z1)]
                hit = find_first_crossing(np.array([tc, t1]), np.array([x, x1]), np.array([v, v1]),
                                          np.array(acc), guards, signs, evaluate) if t1 > tc else None
                if hit is None:
                    x, v, tc = x1, v1, t1
                    break
                te, gi = hit
                ze = prop(z0, te - tc)[0]
                old = list(signs)
                xe, ve, fail = cross(guards, gi, signs, te, float(ze[0]), float(ze[1]), events, learning,
                                     sim.max_events)
                rows.append((te, xe, ve, w, mode, bv, u))
                close(old)
                rows.clear()
                if fail:
                    return segments, events, False, fail
                x, v, tc = xe, ve, te
                rows.append((tc, x, v, w, mode, bv, u))
                if t1 <= tc:
                    break
            if v_ref == v and kind == "accel":
                v = v_ref                                      # end of the ramp: exactly on target
        if not (math.isfinite(x) and abs(x) <= limit):
            rows.append((t_next, x, v, w, mode, bv, u))
            close()
            return segments, events, False, diverged(t_next, limit)
    rows.append((t_end, x, v, rows[-1][3] if rows else 0.0, mode, bv, u))
    close()
    return segments, events, True, "completed"
