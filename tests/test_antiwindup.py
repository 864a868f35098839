"""Anti-windup of the speed-mode law (issue 9): back-calculation against the speed limit,
the robot's acceleration and a runtime's safety clip; the plain law unchanged; config.

The analytic cases use dyadic numbers (T = 2⁻⁷ s, M = 8 kg, so T/M = 2⁻¹⁰) so that every
expected sample is exact in binary and is compared with ``==``.
"""

import math

import numpy as np
import pytest

import semidamp as sd
from semidamp.control import Command, make_speed_mode
from semidamp.control.speed import SpeedMode
from semidamp.params import ActuatorParams, ParameterError

T, M = 2.0 ** -7, 8.0           # T/M = 2⁻¹⁰ s/kg
DV = 1.0 / 64                   # the change per period of a force error of 16 N: T·16/M [m/s]


class Scripted:
    """A force law that returns the next F_c [N] of a script at each step."""

    def __init__(self, forces):
        self.forces = list(forces)
        self.k = 0

    def reset(self):
        self.k = 0

    def set_stiffness(self, stiffness):
        pass

    def step(self, t, measurement):
        u = self.forces[self.k]
        self.k += 1
        return Command(u, 1, 0.0, None)


def commands(speed, n, force=0.0):
    """v_cmd of n steps of ``speed`` with the measured force F = ``force`` [N]."""
    return np.array([speed.step(k * T, (0.0, 0.0, force)).velocity for k in range(n)])


def robot(v_cmd, a):
    """Velocity of a robot that moves towards each command at most a·T per period
    (speedL's acceleration limit, no lag or delay), from rest."""
    r, out = 0.0, []
    for v in v_cmd:
        r += min(max(v - r, -a * T), a * T)
        out.append(r)
    return np.array(out)


@pytest.mark.parametrize("anti_windup", [False, True])
def test_speed_limit_leaves_the_limit_the_first_period_the_error_reverses(anti_windup):
    """A constant error of +16 N drives v_cmd into max_speed = 3.5/64 m/s, then −16 N. The
    law as shipped already clips its state there, so both settings give the same samples:
    the command leaves the limit the first period the error reverses (k = 6)."""
    forces = [16.0] * 6 + [-16.0] * 8
    speed = SpeedMode(Scripted(forces), M, T, max_speed=3.5 * DV, anti_windup=anti_windup)
    v = commands(speed, len(forces))
    expected = np.array([1, 2, 3, 3.5, 3.5, 3.5, 2.5, 1.5, 0.5, -0.5, -1.5, -2.5, -3.5, -3.5]) * DV
    assert np.array_equal(v, expected)
    assert v[5] == 3.5 * DV and v[6] < 3.5 * DV


def test_acceleration_clip_and_what_the_plain_law_does_against_it():
    """a = 0.5 m/s² (a·T = 1/256 m/s) against an error worth 1/64 m/s per period, reversed
    at k = 8. With anti-windup the command ramps by a·T and turns at k = 8. The plain law
    integrates k/64 while an accel-limited robot reaches only (k+1)/256: it winds up, and
    the robot keeps accelerating the wrong way for four periods after the reversal."""
    a = 0.5
    forces = [16.0] * 8 + [-16.0] * 8
    aw = commands(SpeedMode(Scripted(forces), M, T, accel_limit=a, anti_windup=True), len(forces))
    k = np.arange(16)
    expected_aw = np.where(k < 8, k + 1, 15 - k) / 256
    assert np.array_equal(aw, expected_aw)
    assert np.all(np.abs(np.diff(np.r_[0.0, aw])) <= a * T)
    assert np.array_equal(robot(aw, a), aw)                 # the robot follows it exactly

    plain = commands(SpeedMode(Scripted(forces), M, T, accel_limit=a), len(forces))
    expected_plain = np.where(k < 8, k + 1, 15 - k) / 64
    assert np.array_equal(plain, expected_plain)
    r = robot(plain, a)
    # the robot's velocity (k+1)/256 keeps rising until the falling command meets it at k = 12
    np.testing.assert_array_equal(r[:12], (k[:12] + 1) / 256)
    assert r[12] == r[11] and r[13] < r[12]
    assert np.argmax(r) > np.argmax(robot(aw, a)) + 3


@pytest.mark.parametrize("anti_windup", [False, True])
def test_sent_back_calculates_only_with_anti_windup(anti_windup):
    speed = SpeedMode(Scripted([16.0] * 4), M, T, anti_windup=anti_windup)
    v0 = speed.step(0.0, (0.0, 0.0, 0.0)).velocity
    assert v0 == DV
    speed.sent(0.25 * DV)                                   # a runtime's safety clip sent less
    v1 = speed.step(T, (0.0, 0.0, 0.0)).velocity
    assert v1 == (1.25 * DV if anti_windup else 2 * DV)


def test_plain_law_is_bit_identical_to_section_5_2():
    """anti_windup = False: v_k = v_{k−1} + (T/M)(F_c − F), clipped at max_speed (state
    included), whatever accel_limit says; recomputed here from the F_c the kernel returns
    (the gain T/M once, as the linear model and the batched loop take it)."""
    rng = np.random.default_rng(3)
    scn = sd.load_scenario("ur10-balloon-semiactive")
    T_, M_ = scn.controller.period, scn.controller.mass
    ctrl = sd.control.make_controller(scn)
    speed = SpeedMode(ctrl, M_, T_, max_speed=0.02, accel_limit=0.25, anti_windup=False)
    f = speed.kernel()
    v_prev, clipped = 0.0, 0
    for k in range(400):
        x, xd, F = rng.normal(0.0, 0.01), rng.normal(0.0, 0.05), rng.normal(10.0, 20.0)
        u, mode, bv, v = f(k * T_, x, xd, F)
        want = v_prev + (T_ / M_) * (u - F)
        want = min(max(want, -0.02), 0.02)
        clipped += abs(want) == 0.02
        assert v == want and speed.v_cmd == want
        v_prev = want
    assert clipped > 10                                     # the clip was exercised


def test_anti_windup_without_any_limit_changes_nothing():
    base = sd.simulate(sd.load_scenario("ur10-balloon-bf500"))
    on = sd.simulate(sd.load_scenario("ur10-balloon-bf500", {"actuator.anti_windup": True}))
    assert np.array_equal(base.t, on.t) and np.array_equal(base.force, on.force)


def test_linear_model_does_not_depend_on_anti_windup():
    D = np.array([[-100.0, -5.0, 0.5]])
    a = SpeedMode(Scripted([]), M, T, max_speed=0.1, accel_limit=0.25).linear(D)
    b = SpeedMode(Scripted([]), M, T, max_speed=0.1, accel_limit=0.25, anti_windup=True).linear(D)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_make_speed_mode_passes_the_actuator_settings():
    scn = sd.load_scenario("ur10-balloon-bf500-real", {"actuator.anti_windup": True, "actuator.accel_limit": 5.0})
    speed = make_speed_mode(scn, sd.control.make_controller(scn))
    assert (speed.accel_limit, speed.anti_windup, speed.max_speed) == (5.0, True, math.inf)


def test_real_variant_with_anti_windup_completes_and_differs():
    plain = sd.simulate(sd.load_scenario("ur10-balloon-bf500-real"))
    scn = sd.load_scenario("ur10-balloon-bf500-real", {"actuator.anti_windup": True})
    r = sd.simulate(scn)
    assert r.success and r.message == "completed" and r.t[-1] == pytest.approx(scn.sim.duration)
    assert sd.contact_metrics(r)["first_contact_s"] == sd.contact_metrics(plain)["first_contact_s"]
    assert not (r.force.shape == plain.force.shape and np.array_equal(r.force, plain.force))   # it acts


def test_defaults_and_shipped_scenarios():
    assert ActuatorParams().anti_windup is True             # new scenarios
    for name, _ in sd.list_scenarios():                     # the paper's keep the plain law
        assert sd.load_scenario(name).actuator.anti_windup is False, name
    for name in [n for n, _ in sd.list_scenarios() if n.endswith("-real")]:
        scn = sd.load_scenario(name)
        assert scn.actuator.accel_limit == 0.25 and "0.25 m/s^2" in scn.notes and "a=5" in scn.notes


@pytest.mark.parametrize("value, shown", [(1, "1"), ("yes", "'yes'"), (None, "None"), (0.0, "0.0")])
def test_config_rejects_a_non_bool_in_one_line(value, shown):
    with pytest.raises(ParameterError) as e:
        ActuatorParams(anti_windup=value)
    assert str(e.value) == f"actuator.anti_windup={shown}: must be true or false"


@pytest.mark.parametrize("kwargs, match", [({"accel_limit": 0.0}, "accel_limit=0.0"),
                                           ({"accel_limit": -1.0}, "accel_limit=-1.0"),
                                           ({"anti_windup": 1}, "anti_windup=1")])
def test_speed_mode_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SpeedMode(Scripted([]), M, T, **kwargs)


def test_cli_set_anti_windup(capsys):
    import json

    from semidamp.cli import main
    code = main(["simulate", "ur10-balloon-bf500-real", "--set", "actuator.anti_windup=true", "--json"])
    out, _ = capsys.readouterr()
    assert code == 0 and json.loads(out)["success"] is True
    code = main(["simulate", "ur10-balloon-bf500-real", "--set", "actuator.anti_windup=maybe"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].endswith("actuator.anti_windup='maybe': must be true or false")
