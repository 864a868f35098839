"""The speed-mode loop of :func:`semidamp.sim.velocity.run_velocity`, compiled, for a
batch of scenarios, with the contact metrics accumulated on the fly (issue 11).

Operation for operation the scalar loop of section 5.2: at each sample the hybrid
force law (eqs. 3/9, :func:`~semidamp.batch.sampled._law`), the speed-mode admittance
of :class:`~semidamp.control.speed.SpeedMode` (with its saturation and, if set, its
anti-windup), the robot's command delay (whole periods), and the robot's velocity
response over the period in closed-form pieces (:func:`pieces`, :func:`advance`: an
acceleration-limited ramp, then the first-order lag or a constant velocity), with
contact and release located inside each piece by the rule of the scalar loop. Each
piece is, for the event location and the metrics, the held-input plant
M ẍ + c ẋ + k x = u of :mod:`~semidamp.batch.held` with (M, c, k, u) = (1, 0, 0, 0)
(constant velocity), (1, 0, 0, ±a) (ramp) or (τ, 1, 0, v_r) (lag), so the location
(:mod:`~semidamp.batch.locate`) and the accumulators (:mod:`~semidamp.batch.accum`)
are the force loop's own. Only ∫|F_c ẋ| dt is accumulated here, since the held command
F_c is not that input.

With ``estimator.method = "ls"`` the learner of section 4 runs in the loop as
:class:`~semidamp.control.learning.Learning` runs it (its clock from the first sample in
contact, the k_min floor, x_fd = F_d/k̂ for the law from that sample on), with the
closed-form least squares of :class:`~semidamp.estimation.rls.LSEstimator` and its projection
onto k ≥ k_min, b ≥ 0 (:func:`~semidamp.estimation.base.project_box`, compiled;
:func:`~semidamp.batch.learn.ls_update`).

A period whose robot response is one whole-period piece of the same kind as the one
before runs on the metric state held in local variables
(:func:`~semidamp.batch.tight_step.plain`, the body the sampled kernel's tight loop runs
too); the others store it and call :mod:`~semidamp.batch.accum`.

The ideal follower (lag 0 without an acceleration limit, the ``ur10-*`` scenarios' robot)
follows v_r exactly: its velocity jumps at every sample, so an interval ends at the
left limit (x, ẋ before the jump) and the row after it is the state after it, as the
scalar loop logs them; the left limit of F counts for the peak (accum's grid maximum and
its refinement take it) and for the settling (``accum.band_left``: out of the band just
before a jump into it), as ``contact_metrics`` counts it.

A sensor model (:mod:`~semidamp.batch.sensing`: sample-and-hold, offset, noise and
low-pass per channel, the ``ur10-*-real`` scenarios') gives the law, the speed mode and
the learner the measured x, ẋ and F; the robot and the figures stay on the true state.

Not here (they run on the scalar path, see :func:`unsupported`): the other learners, the
sensor stages of :func:`~semidamp.batch.sensing.unsupported`, the unilateral surface, and
controllers other than the paper's with the surface known.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import accum as A
from .learn import ls_update
from .locate import candidate
from .sampled import FAIL_DIVERGED, FAIL_NONE, P_SIZE, ST_SIZE, _law, count_event, finish
from .sensing import SN_SIZE, measure
from .sensing import new_state as sensor_state
from .speed_pieces import CONST, LAG, accel, advance, held_form, locate_piece, node_table, pieces
from .speed_rows import close, end_phase, open_row, row, tie
from .tight import surface
from .tight_step import PLAIN, SPECIAL, context, load, nodes_of, plain, rare, store

__all__ = ["unsupported", "parameters", "run_speed", "run_speed_batch", "PS_SIZE"]

#: Parameter slots: the force loop's (:data:`~semidamp.batch.sampled.P_SIZE`), then
#: M_c (admittance mass), τ (lag), a (acceleration limit), d (delay, periods),
#: v_max, anti-windup (0/1), and the learner: ls (0/1), its period, k_min, k₀, b₀,
#: p0_k, p0_b, then the sensor row (:data:`~semidamp.batch.sensing.SN_SIZE`).
PS_SIZE = P_SIZE + 13 + SN_SIZE
_SN = P_SIZE + 13
_MC, _LAG, _ACC, _DELAY, _VMAX, _AW, _EST, _EP, _KMIN, _K0, _B0, _P0K, _P0B = range(P_SIZE, P_SIZE + 13)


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
    if scenario.estimator.method not in ("none", "ls"):
        return (f"speed mode with a learner (estimator.method = {scenario.estimator.method}): "
                "not in the batched kernel yet")
    from .sensing import unsupported as sensor_unsupported
    why = sensor_unsupported(scenario.sensor)
    if why:
        return f"speed mode with this sensor model: {why}"
    if scenario.environment.unilateral:
        return "speed mode on a unilateral surface (a second guard): not in the batched kernel yet"
    if c.kind != "paper":
        return f"speed mode with controller.kind = {c.kind}: not in the batched kernel (the paper's law only)"
    if believed_surface(scenario) != (0.0, 0.0, False):
        return "speed mode with the surface believed elsewhere or unknown: not in the batched kernel"
    return None


def parameters(scenario) -> np.ndarray:
    """The kernel's parameter row of a speed-mode scenario (:data:`PS_SIZE` values).

    Parameters
    ----------
    scenario : Scenario
    """
    from ..control import make_controller, make_speed_mode
    from . import parameters as force_parameters
    a, e = scenario.actuator, scenario.estimator
    speed = make_speed_mode(scenario, make_controller(scenario))
    p = np.zeros(PS_SIZE)
    p[:P_SIZE] = force_parameters(scenario)
    p[P_SIZE:_SN] = (speed.mass, a.lag, a.accel_limit, a.delay, speed.max_speed, 1.0 if speed.anti_windup else 0.0,
                     1.0 if e.method == "ls" else 0.0, e.period, e.k_min, e.k0, e.b0, e.p0_k, e.p0_b)
    from .sensing import row
    p[_SN:] = row(scenario.sensor, scenario.controller.period)
    return p


@njit(cache=True)
def _run(p, out, status, Z):
    """One run of parameters p (:data:`PS_SIZE`) into its figures ``out`` and ``status``:
    ``sim.velocity.speed_plant`` driven by ``sim.common.sampler`` and
    :class:`~semidamp.control.speed.SpeedMode`, period by period."""
    ke_e, be_e = p[2], p[3]
    T, t_end, x, v, limit, max_events = p[9], p[10], p[11], p[12], p[13], p[14]
    Mc, lag, acc, delay, vmax, aw = p[_MC], p[_LAG], p[_ACC], int(p[_DELAY]), p[_VMAX], p[_AW] != 0.0
    S, stack = A.new_state(p[4])
    nd_free, nd_lag = np.empty((5, 6)), np.empty((5, 6))     # the node tables of a whole period
    node_table(CONST, lag, T, nd_free)
    if lag > 0.0:
        node_table(LAG, lag, T, nd_lag)
    s0 = -1.0 if (x == 0.0 and 1.0 * v < 0.0) else (1.0 if x >= 0.0 else -1.0)
    if s0 > 0.0:
        S[A.TFC] = 0.0                           # (VFC: the first row's ẋ, below)
    A.begin_segment(S, stack, s0 > 0.0, 0.0)
    ke, be = (ke_e, be_e) if s0 > 0.0 else (0.0, 0.0)
    v_cmd = v                                    # SpeedMode.reset(initial velocity)
    learns, ep, k_min = p[_EST] != 0.0, p[_EP], p[_KMIN]
    pl = p.copy()                                # the law's row: x_fd = F_d / pl[2]
    L = np.zeros(9)                              # the LS sums, then its prior
    k_hat, t_first, t_due = p[_K0], math.inf, math.inf
    if learns:
        pl[2] = max(p[_K0], k_min)               # make_loop: z₀ (floored) until learned
        w1, w2 = 1.0 / p[_P0K], 1.0 / p[_P0B]
        L[5], L[6], L[7], L[8] = w1, w2, w1 * p[_K0], w2 * p[_B0]
    sf = surface(pl)                             # x_fd and b_v's ramp, again when the learner moves pl[2]
    line = np.full(max(delay, 1), v)             # DelayLine, full of the initial velocity
    head = 0
    dv = acc * T
    gain = T / Mc                                # SpeedMode's T/M
    follows = lag == 0.0 and not math.isfinite(acc)
    q, sst, zi = p[_SN:], sensor_state(), 0      # the sensor row, its channels' state, the next draw
    ideal = q[0] == 1.0
    scratch = np.empty((5, 6))
    R = np.zeros(7)                              # the open interval's first row (see speed_rows.close)
    R[6] = lag
    seg_kind = -1
    n_periods = math.ceil(t_end / T - 1e-9)
    events, stuck, fail, t_fail = 0, 0, FAIL_NONE, 0.0
    u = 0.0
    st, ctx, live = load(S, stack), context(S), False    # the metric state in locals while ``live`` (tight_step.plain)
    ndt_free, ndt_lag = nodes_of(nd_free, ke_e, be_e), nodes_of(nd_lag, ke_e, be_e)   # (F rows: contact's)
    for kp in range(n_periods):
        t = kp * T
        t_next = (kp + 1) * T
        if t_next > t_end:
            t_next = t_end
        F = ke * x + be * v
        xm, vm, Fm = x, v, F                     # sim.common.sampler: what the PC measures
        if not ideal:
            xm, vm, Fm, zi = measure(q, t, x, v, F, Z, zi, sst)
        if learns and xm >= 0.0:                 # Learning.observe: the controller sees contact
            if t_first == math.inf:
                t_first = t_due = t
            if t >= t_due - 1e-12 * max(1.0, abs(t)):
                k_hat = ls_update(L, xm, vm, Fm, k_hat, k_min)
                pl[2] = k_hat if k_hat > k_min and k_hat < math.inf else k_min    # x_fd = F_d/k (eq. 5)
                sf = surface(pl)
                t_due = t_first + (math.floor((t - t_first) / ep + 1e-9) + 1) * ep
        u = _law(pl, sf, t, xm, vm, Fm)
        vr = v_cmd + gain * (u - Fm)            # section 5.2: v_cmd,k = v_cmd,k−1 + T (F_c − F)/M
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
        v_end = v                                # ẋ at the end of the last period's interval
        if follows:                              # the ideal follower: ẋ jumps to v_r (sim.velocity.speed_plant)
            v = vr
        if kp == 0 and s0 > 0.0:
            S[A.VFC] = v                         # a run that starts in contact: its first row's ẋ
        npc, ka, wa, da, kb, wb, db = pieces(v, vr, lag, acc, t_next - t)
        tc = t
        for ip in range(npc):
            kind, w, d = (ka, wa, da) if ip == 0 else (kb, wb, db)
            if ip > 0:
                v_end = v                        # (a jump is only at the sample)
            t1 = tc + d
            if seg_kind >= 0 and kind == seg_kind:
                # the same piece goes on: a plain period on the locals, else the state to S and close
                if not live:
                    st, ctx, live = load(S, stack), context(S), True
                Mh, ch, kh, uh = held_form(kind, R[4], lag)
                code = SPECIAL
                if tc != st[5]:                  # (a repeated time is speed_rows.row's)
                    f = ke * x + be * v
                    if kind == LAG:              # (one inlined body each: no select of the two tables)
                        code, st = plain(st, ctx, ndt_lag, T, Mh, ch, kh, ke, be, True,
                                         R[0], R[1], R[2], uh, R[5], tc, x, v_end, u, f)
                    else:
                        code, st = plain(st, ctx, ndt_free, T, Mh, ch, kh, ke, be, True,
                                         R[0], R[1], R[2], uh, R[5], tc, x, v_end, u, f)
                    if code > PLAIN:
                        r0, rt0 = S[A.PH_RMAX], S[A.PH_RMAX_T]
                        st = rare(S, stack, st, code, tc, f)
                        if S[A.PH_RMAX] != r0:
                            tie(S, r0, rt0, S[A.PH_RMAX], S[A.PH_RMAX_T])
                if code == SPECIAL:
                    store(S, stack, st)
                    live = False
                    close(S, stack, R, tc, x, v_end, v, u, ke, be, nd_lag, nd_free, T, scratch)
            elif live:
                store(S, stack, st)
                live = False
            if seg_kind >= 0 and kind != seg_kind:
                # the dynamics change: the segment ends here and a new one starts at this point
                close(S, stack, R, tc, x, v_end, v, u, ke, be, nd_lag, nd_free, T, scratch)
                S[A.SEG] += 1.0                  # the same contact phase goes on
                row(S, stack, tc, x, v, ke, be, 1.0, 0.0, 0.0, tc, x, v, 0.0)
            elif seg_kind < 0:
                row(S, stack, tc, x, v, ke, be, 1.0, 0.0, 0.0, tc, x, v, 0.0)
            seg_kind = kind
            open_row(R, tc, x, v, kind, w, u)
            while True:
                x1, v1, a1 = advance(kind, x, v, w, t1 - tc, lag)
                a0 = accel(kind, v, w, lag)
                if t1 <= tc or candidate(s0, x, v, a0, x1, v1, a1, t1 - tc) == 0:
                    x, v, tc = x1, v1, t1
                    break
                te = locate_piece(s0, kind, x, v, a0, x1, v1, a1, w, lag, tc, t1)
                if math.isnan(te):
                    x, v, tc = x1, v1, t1
                    break
                ve = advance(kind, x, v, w, te - tc, lag)[1]
                if live:
                    store(S, stack, st)
                    live = False
                xe = 0.0                         # snapped onto the surface
                s0 = -s0
                events, stuck, fail = count_event(events, stuck, max_events, te, tc)
                close(S, stack, R, te, xe, ve, ve, u, ke, be, nd_lag, nd_free, T, scratch)
                A.event(S, s0 > 0.0, te, ve)
                if fail != FAIL_NONE:
                    t_fail = te
                    break
                ke, be = (ke_e, be_e) if s0 > 0.0 else (0.0, 0.0)
                end_phase(S)
                A.begin_segment(S, stack, s0 > 0.0, te)
                x, v, tc = xe, ve, te
                row(S, stack, tc, x, v, ke, be, 1.0, 0.0, 0.0, tc, x, v, 0.0)
                open_row(R, tc, x, v, kind, w, u)
                if t1 <= tc:
                    break
            if fail != FAIL_NONE:
                break
        if live and (fail != FAIL_NONE or not abs(x) <= limit):
            store(S, stack, st)
            live = False
        if fail != FAIL_NONE:
            break
        if not abs(x) <= limit:                  # NaN and inf fail too
            close(S, stack, R, t_next, x, v, v, u, ke, be, nd_lag, nd_free, T, scratch)
            fail, t_fail = FAIL_DIVERGED, t_next
            break
    if live:
        store(S, stack, st)
    if fail == FAIL_NONE:
        close(S, stack, R, t_end, x, v, v, u, ke, be, nd_lag, nd_free, T, scratch)
    end_phase(S)
    finish(S, stack, out, status, fail, t_fail, events)


@njit(cache=True)
def _batch(P, OUT, STATUS, Z, index):
    for i in range(P.shape[0]):
        _run(P[i], OUT[i], STATUS[i], Z[index[i]])


def run_speed_batch(P, OUT, STATUS, Z=None, index=None):
    """Run every row of P (parameters, :data:`PS_SIZE` columns) into OUT
    (``accum.N_OUT`` figures) and STATUS (``sampled.ST_SIZE`` values); a run with a sensor
    model reads its noise from row ``index[i]`` of Z (:func:`~semidamp.batch.sensing.noise_table`;
    None: no noise)."""
    from .sensing import draws_needed
    need = draws_needed(P[:, _SN:], np.ceil(P[:, 10] / P[:, 9] - 1e-9))
    if Z is None:
        if need.any():
            raise ValueError("run_speed_batch: rows with sensor noise need Z and index (sensing.noise_table)")
        Z, index = np.zeros((1, 1)), np.zeros(len(P), dtype=np.int64)
    index = np.asarray(index, dtype=np.int64)
    if len(index) != len(P) or (len(P) and not (0 <= index.min() and index.max() < len(Z))):
        raise ValueError(f"run_speed_batch: index must give a row of Z (0..{len(Z) - 1}) for each of {len(P)} rows")
    if (need > Z.shape[1]).any():
        raise ValueError(f"run_speed_batch: Z has {Z.shape[1]} draws a row, a run needs up to {int(need.max())}")
    _batch(P, OUT, STATUS, Z, index)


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
    from .sensing import noise_table
    P = np.stack([parameters(s) for s in scenarios])
    OUT, ST = np.empty((len(P), N_OUT)), np.empty((len(P), ST_SIZE))
    run_speed_batch(P, OUT, ST, *noise_table(scenarios, np.ceil(P[:, 10] / P[:, 9] - 1e-9)))
    return [None if fallback and ST[i, 4] else _figures(OUT[i], ST[i], s.sim.divergence_limit)
            for i, s in enumerate(scenarios)]
