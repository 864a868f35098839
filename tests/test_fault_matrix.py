"""The fault matrix of issue 13 on the sampled loop, the speed-mode loop and the robot
runtime, on the simulated robot and on the MuJoCo twin: no non-finite command, a finite
force, and the stated policy (hold, stop, flag)."""

import math

import numpy as np
import pytest

import semidamp as sd
from semidamp.robot import RobotWrapper
from semidamp.robot.runner import run
from semidamp.robot.sim import SimRobot

LOOPS = {"sampled": ("paper-fig5", {"controller.period": 1e-4, "sim.duration": 1.3}),
         "speed": ("ur10-balloon-semiactive", {"sim.duration": 1.5})}
FAULTS = ([("noise", {"sensor.force_noise": s}) for s in (0.1, 1.0, 5.0)]
          + [("delay", {"sensor.force_delay": d}) for d in (0, 1, 2, 3)]
          + [("dropout", {"sensor.force_dropout": p, "sensor.seed": 4}) for p in (0.2, 0.5)]
          + [("bias", {"sensor.force_bias": b}) for b in (-1.0, 2.0)])


@pytest.mark.parametrize("loop", LOOPS)
@pytest.mark.parametrize("fault, overrides", FAULTS, ids=[f"{f}-{list(o.values())[0]:g}" for f, o in FAULTS])
def test_sensor_faults_in_the_simulated_loops(loop, fault, overrides):
    """Policy in simulation: run on (the controller sees the faulty reading), flag a
    dropout in ``extras["sensor_dropouts"]``; a run that goes unstable fails with its
    reason. Never a non-finite command or force."""
    name, base = LOOPS[loop]
    res = sd.simulate(sd.load_scenario(name, {**base, **overrides}))
    assert np.isfinite(res.command).all() and np.isfinite(res.force).all()
    assert res.success or res.message
    if fault == "dropout":
        assert res.extras["sensor_dropouts"]["force"] > 0


def _twin(scn):
    pytest.importorskip("mujoco")
    from semidamp.robot.axis import ContactAxis
    from semidamp.twin.robot import MujocoRobot
    rp = scn.robot
    return MujocoRobot(scn, axis=ContactAxis(axis=rp.axis, surface=rp.surface, frame=rp.frame))


#: The robots of the runtime's rows: the 1-DOF simulated robot and the MuJoCo UR10 twin.
ROBOTS = {"sim": SimRobot, "twin": _twin}


class Frozen(RobotWrapper):
    """The robot's readings freeze for ``n`` periods from period 100 (a dropped link: the
    same sample, the same timestamp), or turn NaN/inf."""

    def __init__(self, scn, n=0, value=None, robot="sim"):
        super().__init__(ROBOTS[robot](scn))
        self.n, self.value, self.k, self.last, self.sent = n, value, 0, None, []

    def read(self):
        s = self.robot.read()
        self.k += 1
        if 100 <= self.k < 100 + self.n:
            return self.last._replace(time=s.time)
        if self.value is not None and self.k == 100:
            return s._replace(wrench=(0.0, 0.0, self.value, 0.0, 0.0, 0.0))
        self.last = s
        return s

    def command_speed(self, twist, acceleration):
        self.sent.append(twist)
        self.robot.command_speed(twist, acceleration)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("n", [1, 2, 3, 5, 10, 20])
def test_consecutive_dropouts_on_the_robot_are_held_then_stop_as_stale(n, robot):
    """Policy on a robot: up to stale_periods − 1 = 2 frozen readings are used as they
    are (held); the third stops the run (``stale``), with nothing sent after it."""
    scn = sd.load_scenario("ur10-balloon-semiactive", {"sim.duration": 2.0})
    robot = Frozen(scn, n=n, robot=robot)
    with robot:
        s = run(scn, robot, stale_periods=3)
    assert all(math.isfinite(c) for tw in robot.sent for c in tw)
    if n < 3:
        assert s.stopped_by == "duration"
    else:
        assert s.stopped_by == "stale" and s.periods == 99 + 2


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_readings_on_the_robot_stop_before_anything_is_sent(value, robot):
    scn = sd.load_scenario("ur10-balloon-semiactive", {"sim.duration": 2.0})
    robot = Frozen(scn, value=value, robot=robot)
    with robot:
        s = run(scn, robot)
    assert s.stopped_by == "nonfinite" and s.periods == 99
    assert all(math.isfinite(c) for tw in robot.sent for c in tw)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("sigma", [0.1, 1.0, 5.0])
def test_force_noise_on_the_robot_keeps_commands_finite_and_force_bounded(sigma, robot):
    """The -real sensor with σ up to 5 N (half of F_d): the run completes or stops at the
    force limit (4·F_d here), never a non-finite command."""
    scn = sd.load_scenario("ur10-balloon-semiactive-real", {"sensor.force_noise": sigma, "sim.duration": 2.0})
    robot = Frozen(scn, robot=robot)
    with robot:
        s = run(scn, robot, force_limit=40.0)
    assert s.stopped_by in ("duration", "force_limit")
    assert all(math.isfinite(c) for tw in robot.sent for c in tw)
    assert math.isfinite(s.max_force_N)


# ---------------------------------------------------------------- bias drift
#: Force-sensor bias drifts [N/s]: b(t) = r·t from t = 0 (a sensor zeroed at the start).
DRIFTS = (0.1, 1.0, -1.0, 5.0, -5.0)


@pytest.fixture(scope="module")
def undrifted():
    """Each loop's run without drift (the reference of the force bound)."""
    return {loop: sd.simulate(sd.load_scenario(name, base)) for loop, (name, base) in LOOPS.items()}


@pytest.mark.parametrize("rate", DRIFTS)
def test_force_bias_drift_in_the_sampled_loop(rate, undrifted):
    """Policy: run on, unflagged. A slow bias is indistinguishable from contact force,
    so the loop regulates the measured force F + r·t: the true force ends at F_d − r·t,
    the drift one for one, within the settling band. Commands stay finite and the force
    stays below the undrifted peak plus |r|·duration."""
    from semidamp.analysis.metrics import SETTLING_BAND
    name, base = LOOPS["sampled"]
    scn = sd.load_scenario(name, {**base, "sensor.force_drift": rate})
    res = sd.simulate(scn)
    fd, t_end = scn.controller.force_desired, res.t[-1]
    assert res.success and np.isfinite(res.command).all() and np.isfinite(res.force).all()
    assert res.force.max() <= undrifted["sampled"].force.max() + abs(rate) * t_end
    assert abs(res.force[-1] - (fd - rate * t_end)) <= SETTLING_BAND * fd


@pytest.mark.parametrize("rate", [r for r in DRIFTS if abs(r) <= 1.0])
def test_slow_force_bias_drift_in_the_speed_mode_loop(rate, undrifted):
    """Speed mode with its learner (ur10-balloon-semiactive, ls): up to 1 N/s the run
    goes on without a contact loss, the measured force ends where the undrifted run's
    does (within the settling band), and the peak stays below the undrifted peak plus
    |r|·duration."""
    from semidamp.analysis.metrics import SETTLING_BAND
    name, base = LOOPS["speed"]
    scn = sd.load_scenario(name, {**base, "sensor.force_drift": rate})
    res = sd.simulate(scn)
    ref, t_end = undrifted["speed"], res.t[-1]
    assert res.success and np.isfinite(res.command).all() and np.isfinite(res.force).all()
    assert sd.contact_metrics(res)["contact_losses"] == 0
    assert res.force.max() <= ref.force.max() + abs(rate) * t_end
    assert abs(res.force[-1] + rate * t_end - ref.force[-1]) <= SETTLING_BAND * scn.controller.force_desired


@pytest.mark.parametrize("rate", [r for r in DRIFTS if abs(r) > 1.0])
def test_fast_force_bias_drift_drives_the_speed_mode_learner_to_its_floor(rate):
    """At 5 N/s the bias at touch (≈ ±1.5 N at t ≈ 0.3 s) is most of the first contact
    samples' force, so the learner is pulled to k̂ = k_min (10 N/m here), x_fd =
    F_d / k_min = 1 m, and the loop loses contact. What holds: finite commands and
    forces, and success with the run completed. What does not: the force bound (the
    peak is 51 N at +5 N/s, 173 N at −5 N/s, against 17 N undrifted; see the README's
    reliability table). On the robot the force limit stops it
    (:func:`test_force_bias_drift_on_the_robot`)."""
    name, base = LOOPS["speed"]
    scn = sd.load_scenario(name, {**base, "sensor.force_drift": rate})
    res = sd.simulate(scn)
    assert res.success and np.isfinite(res.command).all() and np.isfinite(res.force).all()
    assert res.est_k.min() == scn.estimator.k_min
    assert sd.contact_metrics(res)["contact_losses"] > 0


def _drifting_robot(rate, robot="sim"):
    scn = sd.load_scenario("ur10-balloon-semiactive", {"sim.duration": 2.0, "sensor.force_drift": rate})
    robot = Frozen(scn, robot=robot)
    with robot:
        s = run(scn, robot, force_limit=40.0)
    assert all(math.isfinite(c) for tw in robot.sent for c in tw)
    return s


@pytest.fixture(scope="module")
def undrifted_robot():
    return {}


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("rate", DRIFTS)
def test_force_bias_drift_on_the_robot(rate, robot, undrifted_robot):
    """The robot runtime, force limit 4·F_d: up to 1 N/s the run completes with the peak
    below the undrifted one plus |r|·duration. At 5 N/s, on the simulated robot the force
    limit stops it (the speed-mode learner is pulled to k_min and the force spikes); on the
    twin, whose servos yield, +5 N/s completes (the reading runs ahead, the arm backs off:
    peak 15 N) and −5 N/s ends in the twin's own protective stop (the arm presses on until a
    servo lags its reference by 0.1 rad). Every stop is named; never a non-finite command."""
    if robot not in undrifted_robot:
        undrifted_robot[robot] = _drifting_robot(0.0, robot)
    s, ref = _drifting_robot(rate, robot), undrifted_robot[robot]
    assert ref.stopped_by == "duration" and math.isfinite(s.max_force_N)
    if abs(rate) <= 1.0:
        assert s.stopped_by == "duration" and s.max_force_N <= ref.max_force_N + abs(rate) * 2.0
    else:
        expect = {"sim": {5.0: "force_limit", -5.0: "force_limit"},
                  "twin": {5.0: "duration", -5.0: "protective_stop"}}[robot][rate]
        assert s.stopped_by == expect
        assert s.max_force_N <= 40.0 * 1.1 or s.stopped_by != "duration"


def test_the_drift_stage_is_linear_in_time_and_constant_without_a_rate():
    from semidamp.signals import Bias
    d = Bias(0.5, 2.0)
    assert [d(t, 1.0, 1e-3) for t in (0.0, 0.25, 3.0)] == [1.5, 2.0, 7.5]
    assert Bias(0.3)(5.0, 0.1, 1e-3) == 0.1 + 0.3                  # rate 0: u + b, operation for operation
    with pytest.raises(ValueError, match="rate=nan"):
        Bias(0.0, math.nan)
    with pytest.raises(sd.ParameterError, match="sensor.force_drift"):
        sd.load_scenario("paper-fig5", {"sensor.force_drift": math.inf})
