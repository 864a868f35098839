"""The hybrid simulator: :func:`simulate` runs a scenario and returns a :class:`SimResult`."""

from __future__ import annotations

from ..contact import make_contact
from ..control import make_controller, make_speed_mode
from ..control.learning import Learning
from ..control.speed import SpeedMode
from ..estimation import estimator_from_params
from ..params import Scenario
from ..plant import make_plant
from ..sensors import SampleNoise, make_sensors
from .continuous import run_continuous
from .result import Event, Segment, SimResult, assemble
from .sampled import run_sampled
from .velocity import run_velocity

__all__ = ["simulate", "SimResult", "Event", "Segment"]


def simulate(scenario: Scenario, *, controller=None, estimator=None) -> SimResult:
    """Simulate a scenario.

    Parameters
    ----------
    scenario : Scenario
        ``controller.period == 0`` selects continuous-time control (the paper's
        simulations); ``> 0`` selects sampled control with a zero-order hold, in force
        mode or, with ``actuator.mode = "velocity"``, the UR10's speed mode.
    controller : Controller, optional
        Use this controller object instead of the scenario's hybrid controller (the
        same objects run on a robot). In speed mode a force controller is wrapped in
        the scenario's :class:`~semidamp.control.speed.SpeedMode`.
    estimator : Estimator, optional
        Use this estimator instead of the scenario's ``estimator.method``.

    Returns
    -------
    SimResult
        ``success`` is False (with the reason in ``message``) when the run diverged or
        chattered; the arrays then cover the part that ran.
    """
    plant = make_plant(scenario.plant)
    contact = make_contact(scenario.environment)
    est = estimator_from_params(scenario.estimator) if estimator is None else estimator
    if controller is None:
        k = None if est is None else max(scenario.estimator.k0, scenario.estimator.k_min)  # z₀ until learned
        ctrl = make_controller(scenario, stiffness=k)
    else:
        ctrl = controller
    ctrl.reset()
    learning = Learning.from_scenario(scenario, est, ctrl)
    sensors = make_sensors(scenario.sensor)
    if isinstance(ctrl, SpeedMode) and (scenario.actuator.mode != "velocity"
                                        or ctrl.period != scenario.controller.period):
        raise ValueError(f"a SpeedMode (period {ctrl.period:g} s) needs actuator.mode = velocity and "
                         f"controller.period = {ctrl.period:g} (the scenario has {scenario.actuator.mode!r}, "
                         f"{scenario.controller.period:g} s)")
    if scenario.actuator.mode == "velocity":
        speed = ctrl if isinstance(ctrl, SpeedMode) else make_speed_mode(scenario, ctrl)
        speed.reset(velocity=scenario.initial.velocity)       # the robot is already moving at ẋ0
        segments, events, success, message = run_velocity(scenario, speed, contact, learning, sensors)
    elif scenario.controller.period > 0:
        segments, events, success, message = run_sampled(scenario, ctrl, contact, plant, learning, sensors)
    else:
        noise = SampleNoise(scenario.sensor.force_noise, scenario.sensor.seed)
        segments, events, success, message = run_continuous(scenario, ctrl, contact, plant, learning, noise)
    res = assemble(segments, events, success, message, scenario.controller.force_desired, scenario)
    res.set_estimates(learning.log, known=(scenario.environment.stiffness, scenario.environment.damping)
                      if est is None else None)
    res.extras["sensor_dropouts"] = sensors.dropouts
    return res
