"""The compiled speed-mode loop against the scalar simulator + contact_metrics, scenario by scenario.

A seeded random set built from the ``ur10-*`` scenarios (section 5.2, speed mode at
100/125 Hz and faster), with ideal sensors: k_e from a balloon's to a stiff plate's, b_e
down to 0 (bouncing), random gains and λ, the robot's lag, command delay, acceleration
limit and speed saturation on and off, anti-windup on and off, the approach speed, runs
that start in contact or stop at a small ``sim.max_events``, and 40 % that learn k_e with
the LS learner (section 4). ``make test`` checks the first ``BATCH_N`` (default 60);
``BATCH_N=1000`` runs all 1,000.
"""

import dataclasses
import math
import os

import numpy as np
import pytest

import semidamp as sd
from semidamp.analysis.metrics import METRIC_KEYS, RESOLUTION_KEYS

pytest.importorskip("numba")
from semidamp import batch  # noqa: E402
from semidamp.batch import speed  # noqa: E402
from tests.test_batch import _close as close  # noqa: E402  (the same 1e-9 rule)

N = int(os.environ.get("BATCH_N", "60"))
N_FOLLOW = int(os.environ.get("BATCH_N", "40"))    # the ideal-follower set (batch-check: BATCH_N)
N_SENSE = int(os.environ.get("BATCH_N", "30"))     # the sensor-model set (batch-check: BATCH_N)
BASES = ("ur10-balloon-semiactive", "ur10-balloon-bf50", "ur10-balloon-bf500", "ur10-plate-semiactive",
         "ur10-plate-bf1800", "ur10-balloon-semiactive-real", "ur10-plate-semiactive-real")
_IDEAL = {"estimator.method": "none", "sensor.force_period": 0.0, "sensor.force_noise": 0.0,
          "sensor.force_cutoff": 0.0, "sensor.position_noise": 0.0, "sensor.velocity_noise": 0.0}


def random_scenarios(n: int, seed: int = 16):
    """n seeded speed-mode scenarios of the kernel's shape (ideal sensors; the known
    environment or the LS learner)."""
    rng = np.random.default_rng(seed)
    out = [sd.load_scenario("ur10-balloon-semiactive-real", dict(_IDEAL, **{   # bounces until max_events
        "environment.stiffness": 26914.6, "environment.damping": 28.59, "controller.mass": 2.0287, "controller.kp2": 22.77,
        "controller.bf": 316.82, "controller.lam": 254713.8, "controller.period": 0.0010522, "actuator.lag": 0.001591,
        "actuator.accel_limit": math.inf, "actuator.delay": 3, "actuator.max_speed": 0.1923, "actuator.anti_windup": True,
        "initial.velocity": 0.02176, "trajectory.velocity": 0.02176, "estimator.method": "ls", "sim.duration": 1.43,
        "sim.max_events": 30}))]
    for _ in range(n - len(out)):
        o = dict(_IDEAL)
        o["controller.period"] = float(rng.choice([0.01, 0.008, np.exp(rng.uniform(np.log(1e-3), np.log(1e-2)))]))
        o["environment.stiffness"] = float(np.exp(rng.uniform(np.log(1e3), np.log(3e5))))
        o["environment.damping"] = float(rng.choice([0.0, rng.uniform(0, 40)]))
        o["controller.bf"] = float(rng.uniform(0, 2000))
        o["controller.kp2"] = float(rng.uniform(1, 50))
        o["controller.mass"] = float(rng.uniform(2, 30))
        if rng.random() < 0.5:
            o["controller.lam"] = float(np.exp(rng.uniform(np.log(1e3), np.log(1e6))))
            if rng.random() < 0.5:
                o["controller.bv_max"] = float(rng.uniform(20, 3000))
        else:
            o["controller.lam"] = 0.0
        # τ >= T/2: the scalar refiner has its series there (below, its bounded search of
        # an extremum is good to ~1e-7 only, so it cannot be the oracle at 1e-9)
        lag = float(rng.choice([0.0, o["controller.period"] * rng.uniform(0.5, 3.0)]))
        acc = float(np.exp(rng.uniform(np.log(0.1), np.log(10)))) if lag == 0.0 or rng.random() < 0.6 else math.inf
        o.update({"actuator.lag": lag, "actuator.accel_limit": acc, "actuator.delay": int(rng.integers(0, 4)),
                  "actuator.anti_windup": bool(rng.random() < 0.4)})
        if rng.random() < 0.2:
            o["actuator.max_speed"] = float(rng.uniform(0.02, 0.2))
        vel = float(rng.uniform(0.005, 0.1))
        o.update({"trajectory.velocity": vel, "initial.velocity": vel, "sim.duration": float(rng.uniform(1.0, 3.0))})
        r = rng.random()
        if r < 0.1:                                   # starts in contact, at rest or moving
            o.update({"initial.position": float(rng.uniform(0, 2e-3)),
                      "initial.velocity": float(rng.uniform(-0.05, 0.05)),
                      "trajectory.start": 0.0, "trajectory.velocity": 0.0})
        elif r < 0.2:
            o["sim.max_events"] = int(rng.integers(2, 12))
        if rng.random() < 0.4:                        # the LS learner of section 4 (else the known k_e)
            o["estimator.method"] = "ls"
            o["estimator.k0"] = float(rng.choice([50.0, np.exp(rng.uniform(np.log(10), np.log(1e5)))]))
        out.append(sd.load_scenario(str(rng.choice(BASES)), o))
    return out


def _close(got, ref) -> bool:
    return close(None, got, ref)


@pytest.fixture(scope="module")
def compared():
    scns = random_scenarios(N)
    assert all(speed.unsupported(s) is None for s in scns)
    got = batch.run(scns, fallback=False)
    flags = [r is None for r in speed.run_speed(scns)]          # flagged by the kernel
    rows = []
    for scn, (m, ok, msg, path), flag in zip(scns, got, flags):
        res = sd.simulate(scn)
        rows.append((scn, m, ok, msg, path, flag, sd.contact_metrics(res), res.success, res.message))
    return rows


def test_the_set_has_every_kind_of_run(compared):
    kinds = {"unstable": 0, "diverged": 0, "bouncing": 0, "max events": 0, "lag": 0, "accel limit": 0,
             "delay": 0, "settled": 0, "learner": 0}
    for scn, *_, ref, success, message in compared:
        kinds["unstable"] += not sd.stability(scn)["stable"]
        kinds["diverged"] += message.startswith("diverged")
        kinds["max events"] += "max_events" in message
        kinds["bouncing"] += (ref["contact_losses"] or 0) > 0 and success
        kinds["lag"] += scn.actuator.lag > 0
        kinds["accel limit"] += math.isfinite(scn.actuator.accel_limit)
        kinds["delay"] += scn.actuator.delay > 0
        kinds["settled"] += ref["settling_time_s"] is not None
        kinds["learner"] += scn.estimator.method == "ls"
    assert all(kinds.values()), kinds


def test_every_metric_equals_the_scalar_path(compared):
    bad = []
    for scn, m, ok, msg, path, flag, ref, success, message in compared:
        assert path == "batch"
        if flag:                                      # undecidable here: batch.run takes the scalar path
            continue
        assert (ok, msg) == (success, message), scn
        for k in METRIC_KEYS + RESOLUTION_KEYS:
            if not _close(m[k], ref[k]):
                bad.append((scn.name, k, m[k], ref[k]))
    assert not bad, bad[:10]


def test_few_runs_are_left_to_the_scalar_path(compared):
    # the kernel flags what it cannot decide as the scalar path does (accum's cases, e.g. a
    # flat-topped peak of F from the tiny ramps of a lag-0 robot, and two peaks that tie to
    # rounding in a limit cycle): 30 of the 1,000 (3.0 %), 4 of the first 60
    flagged = sum(1 for row in compared if row[5])
    assert flagged <= max(4, len(compared) * 4 // 100), flagged


def test_run_routes_speed_mode_and_falls_back_with_a_reason():
    ok = sd.load_scenario("ur10-balloon-bf50-real", dict(_IDEAL, **{"sim.duration": 1.5}))
    learner = sd.load_scenario("ur10-balloon-bf50-real", dict(_IDEAL, **{"sim.duration": 0.5,
                                                                          "estimator.method": "rls"}))
    real = sd.load_scenario("ur10-balloon-bf50-real", {"sim.duration": 0.5, "sensor.force_quantization": 0.01})
    assert batch.unsupported(ok) is None
    assert "learner" in batch.unsupported(learner) and "speed mode" in batch.unsupported(learner)
    assert "sensor.force_quantization = 0.01" in batch.unsupported(real)
    got = batch.run([ok, learner, real])
    assert [g[3] for g in got] == ["batch", "scalar", "scalar"]
    for scn, (m, *_rest) in zip((learner, real), got[1:]):
        assert m == sd.contact_metrics(sd.simulate(scn))
    ref = sd.contact_metrics(sd.simulate(ok))
    assert all(_close(got[0][0][k], ref[k]) for k in METRIC_KEYS)


def follower_scenarios(n: int, seed: int = 16):
    """The set of :func:`random_scenarios` with the ideal follower (lag 0, no acceleration
    limit: the ``ur10-*`` scenarios' robot, whose velocity jumps to v_r at every sample)."""
    return [dataclasses.replace(s, actuator=dataclasses.replace(s.actuator, lag=0.0, accel_limit=math.inf))
            for s in random_scenarios(n, seed)]


@pytest.fixture(scope="module")
def followed():
    scns = follower_scenarios(N_FOLLOW)
    assert all(batch.unsupported(s) is None for s in scns)
    got = batch.run(scns, fallback=False)
    flags = [r is None for r in speed.run_speed(scns)]
    rows = []
    for scn, g, flag in zip(scns, got, flags):
        res = sd.simulate(scn)
        rows.append((scn, g, flag, res, sd.contact_metrics(res)))
    return rows


def test_the_ideal_follower_equals_the_scalar_path(followed):
    # the peak of F next to a velocity jump is a one-sided limit, above every logged sample:
    # the set must have such runs, or it would not test the left limits
    left = 0
    for scn, (m, ok, msg, path), flag, res, ref in followed:
        assert path == "batch"
        log = sd.as_log(res)
        left += ref["peak_force_N"] is not None and ref["peak_force_N"] > float(np.max(log.force)) + 1e-9
        if flag:
            continue
        assert (ok, msg) == (res.success, res.message), scn
        bad = [(k, m[k], ref[k]) for k in METRIC_KEYS + RESOLUTION_KEYS if not _close(m[k], ref[k])]
        assert not bad, (scn.name, bad)
    assert left >= len(followed) // 4, left
    # flagged (then run on the scalar path): peaks that tie to rounding in a limit cycle, and one
    # flat-topped peak: 2 of the first 40, 11 of the first 200, 38 of the 1,000
    flagged = sum(1 for row in followed if row[2])
    assert flagged <= max(4, len(followed) * 6 // 100), flagged


def sensed_scenarios(n: int, seed: int = 7):
    """The five ``ur10-*-real`` scenarios (noise, a 15 Hz low-pass on F, an 8 ms lag, one
    period of delay, 0.25 m/s²), then n − 5 seeded variants: k_e, b_e, λ, the sensor seed,
    an offset on F, a drift of x, the force sensor's period, a low-pass on ẋ, and a third
    with the ideal follower."""
    rng = np.random.default_rng(seed)
    names = [n[0] for n in sd.list_scenarios() if n[0].endswith("-real")]
    out = [sd.load_scenario(name) for name in names][:n]
    while len(out) < n:
        o = {"environment.stiffness": float(np.exp(rng.uniform(np.log(1e3), np.log(3e5)))),
             "environment.damping": float(rng.uniform(0, 40)), "sensor.seed": int(rng.integers(0, 5)),
             "controller.lam": float(rng.choice([0.0, np.exp(rng.uniform(np.log(1e4), np.log(1e7)))])),
             "sim.duration": float(rng.uniform(1, 4))}
        if rng.random() < 0.3:
            o["sensor.force_bias"] = float(rng.uniform(-1, 1))
        if rng.random() < 0.3:
            o["sensor.position_drift"] = float(rng.uniform(-1e-4, 1e-4))
        if rng.random() < 0.3:
            o["sensor.force_period"] = float(rng.choice([0.0, 0.02, 0.005]))
        if rng.random() < 0.3:
            o["sensor.velocity_cutoff"] = float(rng.uniform(1, 20))
        if rng.random() < 0.3:
            o.update({"actuator.lag": 0.0, "actuator.accel_limit": math.inf})
        out.append(sd.load_scenario(str(rng.choice(names)), o))
    return out


def test_a_sensor_model_equals_the_scalar_path():
    # the law, the speed mode and the learner read the measured x, ẋ, F (noise drawn as the
    # scalar path draws it); the robot and the figures stay on the true state
    scns = sensed_scenarios(N_SENSE)
    assert all(batch.unsupported(s) is None and not s.sensor.ideal for s in scns)
    got = batch.run(scns, fallback=False)
    flags = [r is None for r in speed.run_speed(scns)]
    for scn, (m, ok, msg, path), flag in zip(scns, got, flags):
        assert path == "batch"
        if flag:
            continue
        res = sd.simulate(scn)
        ref = sd.contact_metrics(res)
        assert (ok, msg) == (res.success, res.message), scn
        bad = [(k, m[k], ref[k]) for k in METRIC_KEYS + RESOLUTION_KEYS if not _close(m[k], ref[k])]
        assert not bad, (scn.name, bad)
    assert sum(flags) <= max(2, len(scns) * 4 // 100), sum(flags)      # 0 of 300 here


@pytest.mark.parametrize("quiet", [False, True])
def test_the_noise_is_what_the_scalar_path_draws(quiet):
    # one generator per run, seeded with sensor.seed, every channel in the order of the reads;
    # a channel with nothing set returns the true value, as Channel.read does
    from semidamp.batch import sensing
    from semidamp.sensors import make_sensors
    extra = {"sensor.position_noise": 0.0} if quiet else {}
    scn = sd.load_scenario("ur10-plate-semiactive-real", {"sensor.force_period": 0.02, **extra})
    T = scn.controller.period
    Z, index = sensing.noise_table([scn], [400])
    q, st, zi = sensing.row(scn.sensor, T), sensing.new_state(), 0
    suite = make_sensors(scn.sensor)
    rng = np.random.default_rng(3)
    for k in range(400):
        x, v, f = rng.normal(size=3)
        want = suite.read(k * T, x, v, f, T)
        xm, vm, fm, zi = sensing.measure(q, k * T, x, v, f, Z[index[0]], zi, st)
        assert (xm, vm, fm) == want, k
    assert zi == (1 if quiet else 2) * 400 + 200     # x and ẋ every period (x: none if quiet), F every other
    P = np.stack([speed.parameters(scn)])
    with pytest.raises(ValueError, match="need Z"):              # never a read past the draws
        speed.run_speed_batch(P, np.empty((1, 18)), np.empty((1, 5)))
    with pytest.raises(ValueError, match="draws a row"):
        speed.run_speed_batch(P, np.empty((1, 18)), np.empty((1, 5)), Z[:, :10], index)


def test_the_sensor_row_is_computed_once_per_section_and_period(monkeypatch):
    """``sensing.row`` keeps each (section, period)'s row: the same values as computing it,
    a copy each time, and −0.0 apart from 0.0 (keyed to the bit)."""
    from semidamp.batch import sensing
    s = sd.load_scenario("ur10-plate-semiactive-real").sensor
    T = 0.01
    monkeypatch.setattr(sensing, "_ROWS", {})
    calls = []
    compute = sensing._row
    monkeypatch.setattr(sensing, "_row", lambda *a: calls.append(a) or compute(*a))
    for _ in range(3):
        sensing.row(dataclasses.replace(s), T)            # equal sections, not the same object
    assert len(calls) == 1
    a = sensing.row(s, T)
    assert (a == sensing._row(s, T)).all()
    a[:] = -1.0
    assert (sensing.row(s, T) == sensing._row(s, T)).all()
    neg = dataclasses.replace(s, position_bias=-0.0)      # row[2]: the position channel's bias
    pos = dataclasses.replace(s, position_bias=0.0)
    assert math.copysign(1.0, sensing.row(neg, T)[2]) == -1.0 and math.copysign(1.0, sensing.row(pos, T)[2]) == 1.0
    assert (sensing.row(s, 0.02) == sensing._row(s, 0.02)).all() and not (sensing.row(s, 0.02) == a).all()
