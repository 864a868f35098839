"""An unknown surface in the continuous loop (issue 12): detection at the located force
crossings, the latch at the last upward crossing of F_off (or the touch), the release
back to free motion through the ramp, against an independent integration of the same
laws (scipy's ``solve_ivp`` with event functions for F = F_on, F = F_off, x = 0)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import semidamp as sd
from semidamp.control import make_controller

X0 = -0.01


def _scenario(v=0.05, ke=1e4, be=2.0, lam=0.0, **extra):
    o = {"estimator.method": "none", "controller.surface": "unknown", "controller.period": 0.0,
         "controller.kind": "paper", "controller.bf": 1.0, "controller.kp2": 100.0, "controller.lam": lam,
         "plant.mass": 1.0, "controller.mass": 1.0, "controller.kp1": 5000.0, "controller.kd": 100.0,
         "trajectory.kind": "constant_velocity", "trajectory.start": X0, "trajectory.velocity": v,
         "initial.position": X0, "initial.velocity": v, "sim.duration": 0.3,
         "environment.stiffness": ke, "environment.damping": be, "environment.surface": 0.002, **extra}
    return sd.load_scenario("paper-fig5", o)


def _oracle(scn):
    """The detected run written out from eqs. (1)-(3)/(9) and the detection rule, integrated
    by DOP853 at rtol 1e-13 phase by phase; returns (detector events, latch, peak F, F(t_end))."""
    c, e, d = scn.controller, scn.environment, scn.detection
    M, kp1, kd, kp2, bf, lam, Fd = scn.plant.mass, c.kp1, c.kd, c.kp2, c.bf, c.lam, c.force_desired
    ke, be, v_d, t_end, tau = e.stiffness, e.damping, scn.trajectory.velocity, scn.sim.duration, d.blend_time
    s = {"touching": False, "detected": False, "quiet": None, "latch": None, "ramp": None}
    events, peak = [], [0.0]

    def force(y, touching):
        return ke * y[0] + be * y[1] if touching else 0.0

    def command(t, y, F):
        x, xd = y
        if s["detected"]:                                          # eq. (9), x_fd = x_l + F_d/k_e
            bv = lam * abs(x - (s["latch"] + Fd / ke))
            return Fd + kp2 * (Fd - F) - (bf + bv) * xd
        u = kp1 * (X0 + v_d * t - x) + kd * (v_d - xd)             # eq. (3), free motion
        if s["ramp"] is not None:
            t_r, delta = s["ramp"]
            u += delta * (1.0 - (t - t_r) / tau)
        return u

    def rhs(t, y):
        F = force(y, s["touching"])
        return [y[1], (command(t, y, F) - F) / M]                  # eq. (1), friction 0

    def ev(fun, direction):
        fun.terminal, fun.direction = True, direction
        return fun

    def release_delta(t, y, F):
        s["detected"] = True
        uc = command(t, y, F)
        s["detected"] = False
        return uc - command(t, y, F)

    t, y = 0.0, np.array([X0, v_d])
    while t < t_end:
        T = s["touching"]
        evs = [ev(lambda t, y: y[0], -1 if T else 1)]
        if T and not s["detected"]:
            evs += [ev(lambda t, y: ke * y[0] + be * y[1] - d.threshold, 1),
                    ev(lambda t, y: ke * y[0] + be * y[1] - d.release, 1)]
        if T and s["detected"]:
            evs += [ev(lambda t, y: ke * y[0] + be * y[1] - d.release, -1)]
        if s["ramp"] is not None:
            evs += [ev(lambda t, y: t - (s["ramp"][0] + tau), 0)]
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=1e-13, atol=1e-16, events=evs, dense_output=True)
        ts = np.linspace(t, sol.t[-1], 4001)
        if T:                                                      # the largest F, refined off the grid
            Fs = (np.array([ke, be]) @ sol.sol(ts))
            j = int(np.argmax(Fs))
            best = minimize_scalar(lambda u: -float(np.array([ke, be]) @ sol.sol(u)), method="bounded",
                                   bounds=(ts[max(j - 1, 0)], ts[min(j + 1, len(ts) - 1)]),
                                   options={"xatol": 1e-14})
            peak[0] = max(peak[0], float(Fs[j]), -float(best.fun))
        hit = [i for i, te in enumerate(sol.t_events) if len(te)]
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if not hit:
            break
        i = min(hit, key=lambda i: sol.t_events[i][0])
        if i == 0:                                                 # touch or end of contact
            y[0] = 0.0
            s["touching"] = not T
            if s["touching"]:
                s["quiet"], F = 0.0, be * y[1]
                peak[0] = max(peak[0], F)
                if not s["detected"] and F >= d.threshold:
                    s["detected"], s["ramp"] = True, None
                    s["latch"] = s["quiet"] if s["latch"] is None else s["latch"]
                    events.append((t, "contact", 0.0))
            elif s["detected"]:
                s["ramp"] = (t, release_delta(t, y, 0.0))
                s["detected"], s["quiet"] = False, 0.0
                events.append((t, "release", 0.0))
        elif T and not s["detected"] and i == 1:                    # F = F_on: contact
            s["detected"], s["ramp"] = True, None
            s["latch"] = s["quiet"] if s["latch"] is None else s["latch"]
            events.append((t, "contact", float(y[0])))
        elif T and not s["detected"] and i == 2:                    # F rises through F_off: the latch
            s["quiet"] = float(y[0])
        elif T and s["detected"] and i == 1:                        # F = F_off: release
            s["ramp"] = (t, release_delta(t, y, d.release))
            s["detected"], s["quiet"] = False, float(y[0])
            events.append((t, "release", float(y[0])))
        else:                                                      # the ramp is over
            s["ramp"] = None
    return events, s["latch"], peak[0], force(y, s["touching"])


def _run(scn):
    ctrl = make_controller(scn)
    res = sd.simulate(scn, controller=ctrl)
    assert res.success, res.message
    return ctrl, res


@pytest.mark.parametrize("over", [{}, {"lam": 2e5}, {"v": 0.3, "ke": 1e5, "be": 2.0}],
                         ids=["crossing", "semi-active", "bounce"])
def test_the_detected_run_equals_an_independent_integration(over):
    scn = _scenario(**over)
    ctrl, res = _run(scn)
    events, latch, peak, final = _oracle(scn)
    got = ctrl.detector.events
    assert [k for _, k, _ in got] == [k for _, k, _ in events] and got[0][1] == "contact"
    for (t1, _, x1), (t2, _, x2) in zip(got, events):
        assert t1 == pytest.approx(t2, rel=0, abs=1e-10)
        assert x1 == pytest.approx(x2, rel=0, abs=1e-11)
    assert ctrl.detector.latched == pytest.approx(latch, rel=1e-9, abs=1e-15)
    e, d = scn.environment, scn.detection
    if e.damping * scn.initial.velocity >= d.release:             # the touch's jump passes F_off: x_l = the touch
        assert latch == 0.0 == ctrl.detector.latched
    else:                                                          # F rose through F_off at x_l in (0, F_off/k_e]
        assert 0.0 < latch <= d.release / e.stiffness * (1 + 1e-9)
    m = sd.contact_metrics(res)
    assert m["peak_force_N"] == pytest.approx(peak, rel=1e-7)
    assert float(res.force[-1]) == pytest.approx(final, rel=1e-8, abs=1e-9)


def test_a_touch_whose_jump_reaches_f_on_is_detected_at_the_touch_and_latches_the_true_surface():
    scn = _scenario(be=50.0)                                       # b_e v_c = 2.5 N >= F_on = 1 N
    ctrl, res = _run(scn)
    touch = res.contact_events[0]
    (t_det, kind, x_det), = ctrl.detector.events
    assert kind == "contact" and t_det == touch.t and x_det == 0.0
    assert ctrl.detector.latched == 0.0                            # the true surface, exactly
    assert ctrl.x_fd == scn.controller.force_desired / scn.environment.stiffness
    events, latch, peak, final = _oracle(scn)
    assert events[0][0] == pytest.approx(t_det, abs=1e-10) and latch == 0.0
    assert sd.contact_metrics(res)["peak_force_N"] == pytest.approx(peak, rel=1e-7)


def test_release_returns_to_free_motion_without_a_jump_in_the_command():
    scn = _scenario(v=0.3, ke=1e5, be=2.0)
    ctrl, res = _run(scn)
    tau, free = scn.detection.blend_time, ctrl.position.law(())
    releases = [(t, x) for t, k, x in ctrl.detector.events if k == "release"]
    assert releases
    for t_r, x_r in releases:
        rows = np.flatnonzero(res.t == t_r)
        assert len(rows) == 2                                      # both limits of the event
        a, b = rows
        assert res.mode[a] == 1 and res.mode[b] == 0
        assert res.force[a] == pytest.approx(scn.detection.release, rel=1e-9)    # located at F = F_off
        assert res.command[b] == pytest.approx(res.command[a], rel=1e-12, abs=1e-12)   # no jump
        jump = res.command[a] - free.evaluate(t_r, res.x[a], res.xdot[a], res.force[a])
        assert abs(jump) > 1.0                                     # the switch alone would jump
        end = b + 1
        while end < len(res.t) and res.t[end] < t_r + tau and res.mode[end] == 0:
            end += 1
        inside = np.arange(b + 1, end)                             # the ramp, until its end or a re-contact
        assert len(inside) > 3
        tt = res.t[inside]
        want = [free.evaluate(t, x, v, f) + jump * (1 - (t - t_r) / tau)
                for t, x, v, f in zip(tt, res.x[inside], res.xdot[inside], res.force[inside])]
        np.testing.assert_allclose(res.command[inside], want, rtol=1e-9, atol=1e-9)


def test_continuous_detection_has_no_debounce_and_stability_reads_the_modes():
    """The debounce counts samples; the continuous run declares contact at the crossing
    whatever it says, and `semidamp stability` analyses the laws switched at the surface."""
    runs = [_run(_scenario(**{"detection.debounce": n}))[0].detector.events for n in (1, 5)]
    assert runs[0] == runs[1]
    st = sd.stability(_scenario())
    assert isinstance(st["stable"], bool) and st["modes"]
    from semidamp.cli import main
    assert main(["stability", "paper-fig5", "--set", "controller.surface=unknown"]) in (0, 1)
    assert main(["simulate", "paper-fig5", "--set", "controller.surface=unknown"]) == 0


def test_the_known_surface_loop_ignores_detection():
    scn = _scenario(**{"controller.surface": 0.002})
    ctrl, res = _run(scn)
    assert not hasattr(ctrl, "detector") and not [e for e in res.events if e.kind.startswith("F_")]
    assert math.isfinite(sd.contact_metrics(res)["peak_force_N"])


def test_the_learner_fits_stiffness_and_offset_in_continuous_time():
    """OffsetLS gated on the detected contact, fed at the estimator's samples: x_s and k̂ as
    in the sampled loops (tests/test_surface.py), F_d reached."""
    from semidamp.control import make_loop
    o = {"estimator.method": "ls", "controller.surface": "unknown", "controller.period": 0.0,
         "environment.surface": -0.003, "trajectory.kind": "constant_velocity", "trajectory.start": X0,
         "trajectory.velocity": 0.05, "initial.position": X0, "initial.velocity": 0.05, "sim.duration": 0.5}
    scn = sd.load_scenario("paper-fig8-learning", o)
    loop = make_loop(scn)
    res = sd.simulate(scn, controller=loop.controller)
    ctrl = loop.controller
    assert res.success and ctrl.fit.estimate.n_updates > 100
    assert abs(ctrl.surface) < 1e-6                                # plant frame: the true surface is x = 0
    assert res.k_hat[-1] == pytest.approx(scn.environment.stiffness, rel=0.01)
    assert res.x_fd[-1] == pytest.approx(scn.x_fd, rel=0.01)
    assert sd.contact_metrics(res)["final_force_N"] == pytest.approx(scn.controller.force_desired, rel=0.01)
