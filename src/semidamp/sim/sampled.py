"""Sampled control with a zero-order hold (as on a real robot).

At t_k = k T the controller reads x, ẋ and F_e and returns F_c,k, held over the period.
With the command held, every plant region is linear, so each period is propagated
exactly by the matrix exponential of z = [x, ẋ, u] (its zero-order-hold
discretisation). Contact and release inside a period are located on that exact
solution; the held command does not change at an event.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.base import Measurement
from .common import GuardSet, event_record, snap
from .events import find_first_crossing
from .linear import expm, held_input_matrix, spectral_radius2
from .result import Event, Segment

__all__ = ["run_sampled"]


class _Region:
    """Cached propagators of one plant region for the sub-step h."""

    def __init__(self, mass, friction, ke, be, h):
        self.ke, self.be, self.mass, self.friction = ke, be, mass, friction
        self.A = held_input_matrix(mass, friction, ke, be)
        self.h = h
        self.phi = expm(self.A * h)
        p = self.phi
        self.c = (p[0, 0], p[0, 1], p[0, 2], p[1, 0], p[1, 1], p[1, 2])

    def accel(self, x, v, u):
        return (u - self.friction * v - self.ke * x - self.be * v) / self.mass


def run_sampled(scenario, controller, contact, plant) -> tuple[list[Segment], list[Event], bool, str]:
    """Simulate sampled control; returns segments, events, success and message."""
    sim, T = scenario.sim, scenario.controller.period
    t_end, limit = sim.duration, sim.divergence_limit
    x, v = scenario.initial.position, scenario.initial.velocity
    controller.reset()
    gs = GuardSet.build(contact.guards(), ())
    guards = gs.guards
    signs = gs.initial_signs(x, v)
    M, b = plant.mass, plant.friction

    # sub-step: at most a quarter of the fastest time scale of any region (the output
    # grid of a sampled run is the samples, the events and these sub-steps)
    rho = max(spectral_radius2(held_input_matrix(M, b, k, c)) for k, c in
              {contact.piece(tuple(s)) for s in ([1] * len(guards), [-1] * len(guards), [1] + [-1] * (len(guards) - 1))})
    m = max(1, math.ceil(T * rho / 0.25 - 1e-9))
    h = T / m
    cache: dict[tuple[float, float], _Region] = {}

    def region_for(sgn):
        key = contact.piece(tuple(sgn))
        r = cache.get(key)
        if r is None:
            r = cache[key] = _Region(M, b, key[0], key[1], h)
        return r

    segments: list[Segment] = []
    events: list[Event] = []
    reg = region_for(signs)
    T_: list[float] = []
    X_: list[float] = []
    V_: list[float] = []
    U_: list[float] = []
    MODE: list[int] = []
    BV: list[float] = []
    u, mode, bv = 0.0, 0, 0.0

    def close_segment():
        z = np.column_stack([X_, V_, U_])
        segments.append(Segment(t=np.array(T_), z=z, ke=reg.ke, be=reg.be, contact=signs[0] > 0,
                                A=reg.A, law=None, mode=np.array(MODE, dtype=int), damping=np.array(BV)))

    def record(tt, xx, vv):
        T_.append(tt); X_.append(xx); V_.append(vv); U_.append(u); MODE.append(mode); BV.append(bv)

    def checks():
        return [(g.cx, g.cv, g.c0, g.band, s) for g, s in zip(guards, signs)]

    def crosses(x0, v0, x1, v1):
        """Scalar pre-check: a sign change, or an extremum of g that may reach across."""
        for cx, cv, c0, band, s in gchecks:
            if s * (cx * x1 + cv * v1 + c0) + band <= 0.0:
                return True
            if cv == 0.0:
                d0, d1 = s * cx * v0, s * cx * v1
            else:
                d0 = s * (cx * v0 + cv * reg.accel(x0, v0, u))
                d1 = s * (cx * v1 + cv * reg.accel(x1, v1, u))
            if d0 < 0.0 < d1:
                return True
        return False

    gchecks = checks()
    n_periods = math.ceil(t_end / T - 1e-9)
    message, success = "completed", True
    k, resample = 0, False
    while k < n_periods:
        t = k * T
        t_next = min((k + 1) * T, t_end)
        # --- sample at the start of period k; the force is that of the current plant
        # region, so a sample on a located contact instant reads the right limit b_e ẋ
        F = reg.ke * x + reg.be * v
        u, mode, bv = controller.step(t, Measurement(x, v, F))
        if resample:  # replace the held command of the point recorded at the event
            U_[-1], MODE[-1], BV[-1] = u, mode, bv
            resample = False
        else:
            record(t, x, v)
        # --- fast path: whole sub-steps, exact ZOH propagation, no event ---
        i = 0
        if t_next - t >= T * (1 - 1e-12):
            c00, c01, c02, c10, c11, c12 = reg.c
            while i < m:
                x1 = c00 * x + c01 * v + c02 * u
                v1 = c10 * x + c11 * v + c12 * u
                if crosses(x, v, x1, v1):
                    break
                x, v = x1, v1
                i += 1
                if i < m:
                    record(t + i * h, x, v)
        # --- general path: the rest of the period, with event location ---
        tc = t_next if i == m else t + i * h
        while tc < t_next:
            t1 = min(t + (i + 1) * h, t_next)
            if t_next - t1 < 1e-12 * T:
                t1 = t_next
            z0 = np.array([x, v, u])
            z1 = expm(reg.A * (t1 - tc)) @ z0
            x1, v1 = float(z1[0]), float(z1[1])
            hit = None
            if crosses(x, v, x1, v1):
                A, ta = reg.A, tc

                def evaluate(tt, A=A, z0=z0, ta=ta):
                    zz = expm(A * (tt - ta)) @ z0
                    return zz[0], zz[1], float(A[1] @ zz)
                hit = find_first_crossing(np.array([tc, t1]), np.array([x, x1]), np.array([v, v1]),
                                          np.array([reg.accel(x, v, u), reg.accel(x1, v1, u)]),
                                          guards, signs, evaluate)
            if hit is None:
                x, v, tc = x1, v1, t1
                i += 1
                if tc < t_next:
                    record(tc, x, v)
                continue
            te, gi = hit
            ze = expm(reg.A * (te - tc)) @ z0
            xe, ve = float(ze[0]), float(ze[1])
            g = guards[gi]
            residual = g.value(xe, ve)
            if te > tc:
                record(te, xe, ve)
            close_segment()
            xe, ve = snap(g, xe, ve)
            signs[gi] = -signs[gi]
            events.append(event_record(g, signs[gi], te, xe, ve, residual))
            if len(events) >= sim.max_events:
                return segments, events, False, f"stopped after {len(events)} events at t={te:.6g} s (sim.max_events)"
            reg = region_for(signs)
            gchecks = checks()
            T_, X_, V_, U_, MODE, BV = [], [], [], [], [], []
            x, v, tc = xe, ve, te
            record(tc, x, v)
            if te - t <= 1e-9 * T:
                # the event falls on the sample instant (to rounding): the sample sees
                # the state after it, so the outcome does not hinge on the last bit of x
                resample = True
                break
            i = max(i, int((te - t) / h))
        if resample:
            continue
        if not (math.isfinite(x) and abs(x) <= limit):
            record(t_next, x, v)
            close_segment()
            return segments, events, False, f"diverged at t={t_next:.6g} s (|x| > {limit:g} m)"
        k += 1
    t = t_end
    record(t, x, v)
    close_segment()
    return segments, events, success, message
