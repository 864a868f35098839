"""Conformance over the controller registry: every ``controller.kind``, with the surface
known and unknown, runs in every loop and on the robot runner, steps as it describes
itself, resets, and gets a stability verdict (issue 12). A new kind joins by its entry
in :data:`semidamp.control.KINDS`."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm

import semidamp as sd
from semidamp.control import KINDS, Controller, DetectedController, Measurement, make_controller
from semidamp.control.stateful import region_signs
from semidamp.robot.runner import run, start_at
from semidamp.robot.sim import SimRobot

APPROACH = {"estimator.method": "none", "trajectory.kind": "constant_velocity", "trajectory.start": -0.01,
            "trajectory.velocity": 0.05, "initial.position": -0.01, "initial.velocity": 0.05,
            "slow_approach.speed": 0.02}
LOOPS = {
    "continuous": ("paper-fig5", {"sim.duration": 0.5}),
    "sampled": ("paper-fig5", {"controller.period": 1e-3, "controller.bf": 200.0, "fixed_damping.bf": 200.0,
                               "sim.duration": 0.5}),
    "speed": ("ur10-balloon-bf500", {"sim.duration": 1.5}),
}
GRID = [(k, loop, s) for k in KINDS for loop in LOOPS for s in ("known", "unknown")]


def _scenario(kind, loop, surface, **extra):
    base, ov = LOOPS[loop]
    o = {**APPROACH, **ov, "controller.kind": kind, **extra}
    if surface == "unknown":
        o.update({"controller.surface": "unknown", "environment.surface": 0.002})
    return sd.load_scenario(base, o)


@pytest.mark.parametrize("kind, loop, surface", GRID)
def test_every_kind_runs_in_every_loop_with_metrics_and_a_stability_verdict(kind, loop, surface):
    scn = _scenario(kind, loop, surface)
    ctrl = make_controller(scn)
    assert isinstance(ctrl, Controller)
    assert isinstance(ctrl, DetectedController) is (surface == "unknown")
    res = sd.simulate(scn)
    assert res.success, res.message
    m = sd.contact_metrics(res)
    assert m["first_contact_s"] is not None and m["peak_force_N"] > 0
    st = sd.stability(scn)
    assert isinstance(st["stable"], bool) and st["modes"]


@pytest.mark.parametrize("kind", KINDS)
def test_reset_restores_the_first_commands(kind):
    scn = _scenario(kind, "sampled", "unknown")
    ctrl = make_controller(scn)
    ms = [Measurement(-1e-3 + 2e-4 * i, 0.05, max(0.0, 2e3 * (-1e-3 + 2e-4 * i))) for i in range(20)]
    first = [ctrl.step(i * 1e-3, m) for i, m in enumerate(ms)]
    ctrl.reset()
    assert [ctrl.step(i * 1e-3, m) for i, m in enumerate(ms)] == first


@pytest.mark.parametrize("kind", KINDS)
def test_a_sampled_run_is_the_recursion_of_the_described_law(kind):
    """From rest in contact (lam = 0), simulate's samples equal u_k = Law(y_k) + C ξ_k,
    ξ_{k+1} = A ξ_k + B y_k + e over an exact ZOH plant (scipy's expm), region by region."""
    T = 1e-3
    scn = _scenario(kind, "sampled", "known", **{"initial.position": 8e-4, "initial.velocity": 0.0,
                                                 "controller.lam": 0.0, "controller.kp2": 5.0,
                                                 "fixed_damping.kp2": 5.0, "sim.duration": 0.2})
    res = sd.simulate(scn)
    ctrl = make_controller(scn)
    e, M = scn.environment, scn.plant.mass
    E = expm(np.array([[0.0, 1.0, 0.0], [-e.stiffness / M, -e.damping / M, 1.0 / M], [0.0, 0.0, 0.0]]) * T)
    x, v = 8e-4, 0.0
    xi = np.array(getattr(ctrl, "initial_state", lambda: ())(), dtype=float)
    X = []
    for k in range(200):
        F = e.stiffness * x + e.damping * v
        X.append(x)
        law = ctrl.law(region_signs(ctrl.guards(), x, v))
        u = law.evaluate(k * T, x, v, F)
        if law.state is not None:
            A, B, C, ee = law.state.matrices()
            u += float((C @ xi)[0])
            xi = A @ xi + B @ np.array([x, v, F]) + ee
        assert x > 0
        x, v = (E @ np.array([x, v, u]))[:2]
    np.testing.assert_allclose(res.sample(np.arange(200) * T)["x"], X, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("kind, surface", [(k, s) for k in KINDS for s in ("known", "unknown")])
def test_the_robot_runner_equals_simulate(kind, surface):
    """`semidamp run --robot sim --fast` builds the controller through make_loop too."""
    scn = _scenario(kind, "speed", surface)
    with SimRobot(scn) as robot:
        summary = run(scn, robot)
    got = robot.result()
    ref = sd.simulate(replace(scn, trajectory=start_at(scn, scn.initial.position).trajectory))
    assert summary.stopped_by == "duration"
    np.testing.assert_allclose(got.force, ref.force, rtol=1e-9, atol=0)
