"""An unknown surface (issue 12): detection by force with hysteresis and debounce, the
latched surface, no false triggers under the ``-real`` noise, the learner of k, b and the
offset, and the return to free motion without a jump in the command."""

import math

import numpy as np
import pytest

import semidamp as sd
from semidamp.control import (ContactDetector, DetectedController, Measurement, PositionController,
                              SemiActiveForceController, make_controller, make_loop)
from semidamp.trajectory import PolynomialTrajectory

FD = 10.0


def _unknown(base="paper-fig5", **ov):
    o = {"estimator.method": "none", "controller.surface": "unknown", "controller.period": 1e-3,
         "trajectory.kind": "constant_velocity", "trajectory.start": -0.01, "trajectory.velocity": 0.05,
         "initial.position": -0.01, "initial.velocity": 0.05, "sim.duration": 0.6}
    o.update(ov)
    return sd.load_scenario(base, o)


@pytest.mark.parametrize("debounce", [1, 3, 5])
def test_trigger_delay_is_the_debounce_and_the_latch_is_within_one_sample_of_the_surface(debounce):
    scn = _unknown(**{"detection.debounce": debounce, "environment.surface": 0.004})
    ctrl = make_controller(scn)
    res = sd.simulate(scn, controller=ctrl)
    T, d = scn.controller.period, scn.detection
    k = np.arange(round(0.6 / T))
    s = res.sample(k * T)                                    # what the controller read
    over = np.flatnonzero(s["force"] >= d.threshold)
    t_det, kind, _ = ctrl.detector.events[0]
    assert kind == "contact"
    assert t_det == pytest.approx((over[0] + debounce - 1) * T, abs=1e-12)      # delay = debounce − 1 samples
    v_touch = res.contact_events[0].xdot
    # latched where the force was last <= F_off: within one sample's travel or F_off/k_e of x = 0
    lat = ctrl.detector.latched
    assert -v_touch * T - 1e-15 <= lat <= d.release / scn.environment.stiffness + 1e-15


def test_no_false_trigger_in_free_motion_at_the_real_noise_levels_with_bias():
    """The -real sensors (force σ = 0.1 N with a 15 Hz low-pass at 100 Hz, position and
    velocity noise) plus a 0.3 N force bias on a robot holding still 0.1 m from the surface,
    and a moving robot read by a 1 kHz raw channel (σ = 0.1 N, 0.3 N bias): no contact."""
    real = sd.load_scenario("ur10-balloon-semiactive-real").sensor
    cases = [sd.load_scenario("ur10-balloon-semiactive", {
                 "controller.surface": "unknown", "initial.position": -0.1, "trajectory.start": -0.1,
                 "trajectory.velocity": 0.0, "initial.velocity": 0.0, "sim.duration": 30.0,
                 **{f"sensor.{k}": getattr(real, k) for k in ("force_period", "force_noise", "force_cutoff",
                                                               "position_noise", "velocity_noise", "seed")},
                 "sensor.force_bias": 0.3}),
             _unknown(**{"trajectory.start": -5.0, "initial.position": -5.0, "sim.duration": 10.0,
                         "sensor.force_noise": 0.1, "sensor.force_bias": 0.3, "sensor.seed": 3})]
    for scn in cases:
        ctrl = make_controller(scn, stiffness=50.0)
        res = sd.simulate(scn, controller=ctrl)
        assert res.success and float(np.max(res.x)) < 0
        assert ctrl.detector.events == [] and not ctrl.in_contact
        assert set(np.unique(res.mode)) == {0}


def test_unknown_surface_learner_fits_stiffness_and_offset():
    """F = k(x − x_l) + b ẋ + c: the fitted x_s is the true surface, k̂ within 2 %."""
    scn = _unknown("paper-fig8-learning", **{"estimator.method": "ls", "environment.surface": -0.003,
                                              "controller.period": 2e-4, "sim.duration": 0.5})
    loop = make_loop(scn)
    res = sd.simulate(scn, controller=loop.controller)
    ctrl = loop.controller
    assert ctrl.fit is not None and ctrl.fit.estimate.n_updates > 100
    assert abs(ctrl.surface) < 1e-6                          # plant frame: the true surface is x = 0
    assert abs(ctrl.detector.latched) > abs(ctrl.surface)    # the fit moved the latch
    assert res.k_hat[-1] == pytest.approx(scn.environment.stiffness, rel=0.02)
    assert res.x_fd[-1] == pytest.approx(scn.x_fd, rel=0.02)
    m = sd.contact_metrics(res)
    assert m["settling_time_s"] is not None and m["final_force_N"] == pytest.approx(FD, rel=0.02)


def test_release_returns_to_free_motion_without_a_jump_in_the_command():
    traj = PolynomialTrajectory((-0.01, 0.05))
    force = SemiActiveForceController(FD, 100.0, 1.0, 0.0, math.inf, 1e4)
    free = PositionController(1.0, 5000.0, 100.0, traj)
    n = 8
    ctrl = DetectedController(free, force, ContactDetector(1.0, 0.5, 2), blend=n)
    T, cmds = 1e-3, []
    meas = [Measurement(1e-3, 0.0, 10.0)] * 5 + [Measurement(-1e-4, -0.1, 0.0)] * 14
    for i, m in enumerate(meas):
        cmds.append(ctrl.step(i * T, m).force)
    k_r = 5 + 1                                              # released at the second quiet sample
    assert ctrl.detector.events[-1][0] == pytest.approx(k_r * T)
    u_free = [free.law(()).evaluate(i * T, *meas[i][:3]) for i in range(len(meas))]
    u_contact = force.law(()).evaluate(k_r * T, *meas[k_r][:3])
    assert cmds[k_r] == pytest.approx(u_contact, rel=1e-14)      # the release sample keeps the contact value
    delta = u_contact - u_free[k_r]
    for j in range(n + 3):                                       # then Δ(1 − j/N) onto the free law
        want = u_free[k_r + j] + delta * max(0.0, 1.0 - j / n)
        assert cmds[k_r + j] == pytest.approx(want, rel=1e-12, abs=1e-9)
    steps = np.abs(np.diff(cmds[k_r - 1:]))
    assert steps.max() < 0.2 * abs(delta)                        # no step near the switch's own jump


def test_release_and_recontact_in_a_bouncing_run():
    """The section 5.1 gains at T = 1.2 ms (unstable in contact) bounce: every release and
    re-contact is declared, alternating, and the blend keeps every release step small."""
    scn = _unknown("paper-fig4", **{"controller.period": 1.2e-3, "trajectory.velocity": 0.3,
                                    "initial.velocity": 0.3, "sim.duration": 0.3})
    ctrl = make_controller(scn)
    res = sd.simulate(scn, controller=ctrl)
    kinds = [k for _, k, _ in ctrl.detector.events]
    assert kinds.count("release") >= 1 and kinds[0] == "contact"
    assert all(a != b for a, b in zip(kinds, kinds[1:]))        # alternating
    T, n = scn.controller.period, scn.detection.blend
    s = res.sample(np.arange(round(0.3 / T)) * T)
    u, free = s["command"], ctrl.position.law(())
    for t, kind, _ in ctrl.detector.events:
        k = round(t / T)
        if kind == "release" and k + n < len(u):
            jump = abs(u[k] - free.evaluate(k * T, s["x"][k], s["xdot"][k], s["force"][k]))  # without the blend
            assert jump > 10.0
            assert np.max(np.abs(np.diff(u[k:k + n + 1]))) < 0.3 * jump      # spread over the blend


def test_a_wrong_belief_switches_at_the_believed_surface():
    """controller.surface = 0, environment.surface = −2 mm: the surface is 2 mm closer than
    believed, so the tool touches it 2 mm before the controller switches (x_b = +2 mm).
    (F_d = 30 N lies beyond x_b; with F_d = 10 N, below x_b, the loop slides on x = x_b.)"""
    scn = sd.load_scenario("paper-fig5", {"environment.surface": -0.002, "controller.force_desired": 30.0, "trajectory.kind": "constant_velocity",
                                          "trajectory.start": -0.01, "trajectory.velocity": 0.05,
                                          "initial.position": -0.01, "initial.velocity": 0.05, "sim.duration": 0.5})
    ctrl = make_controller(scn)
    assert ctrl.surface == pytest.approx(0.002)
    res = sd.simulate(scn)
    switched = res.t[np.flatnonzero(res.mode == 1)[0]]
    assert res.sample([switched])["x"][0] == pytest.approx(0.002, abs=1e-9)
    assert res.contact_events[0].t < switched
