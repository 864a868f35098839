"""Controllers: one protocol (:class:`~semidamp.control.base.Controller`), several laws."""

from __future__ import annotations

from typing import NamedTuple

from ..params import Scenario
from .admittance import AdmittanceContact
from .base import (CONTACT, FREE, Command, Controller, Guard, Law, Measurement, PiecewiseAffine,
                   PiecewiseController, StateBlock)
from .detection import ContactDetector, DetectedController
from .force import ForceController, SemiActiveForceController
from .hybrid import HybridController
from .impedance import ImpedanceTrackingContact
from .learning import Learning
from .position import PositionController
from .registry import KINDS
from .slow_approach import SlowApproachFree
from .speed import SpeedMode
from .stateful import StatefulController
from .surface_fit import OffsetLS
from .switched import StatefulSwitchedController, SwitchedController, switched

__all__ = ["Command", "Controller", "Guard", "Law", "Measurement", "PiecewiseController",
           "PositionController", "ForceController", "SemiActiveForceController",
           "HybridController", "SpeedMode", "Learning", "PiecewiseAffine", "StateBlock",
           "make_controller", "make_speed_mode", "make_loop", "ControlLoop", "FREE", "CONTACT",
           "KINDS", "SwitchedController", "StatefulSwitchedController", "StatefulController", "switched",
           "AdmittanceContact", "ImpedanceTrackingContact", "SlowApproachFree", "ContactDetector",
           "DetectedController", "OffsetLS", "believed_surface"]


def believed_surface(scenario: Scenario) -> tuple[float, float, bool]:
    """(x_b, x_e, unknown): where the controller believes the surface is and where its free
    law expects it [m], in the plant's x (the true surface at 0), and whether it is unknown.

    x_b = ``controller.surface`` − ``environment.surface`` (for ``unknown``, the nominal 0
    of the world frame); x_e = ``slow_approach.expected`` − ``environment.surface`` when
    that is set, else x_b.
    """
    c, env = scenario.controller, scenario.environment
    unknown = c.surface == "unknown"
    x_b = (0.0 if unknown else c.surface) - env.surface
    expected = scenario.slow_approach.expected
    x_e = x_b if expected is None else expected - env.surface
    return x_b, x_e, unknown


def make_controller(scenario: Scenario, *, stiffness: float | None = None):
    """The controller of a scenario: ``controller.kind``'s laws (:data:`KINDS`), switched
    at the surface the controller believes in, or by force detection when it is unknown.

    ``paper`` with the surface known where it is gives today's
    :class:`HybridController` (eq. 3 when λ = 0, eq. 9 otherwise), to the bit.

    Parameters
    ----------
    scenario : Scenario
    stiffness : float, optional
        k used for x_fd = x_s + F_d / k; defaults to the true ``environment.stiffness``.

    """
    c = scenario.controller
    k = scenario.environment.stiffness if stiffness is None else stiffness
    x_b, x_e, unknown = believed_surface(scenario)
    # unknown: the contact law waits at the true surface (x = 0, where the detector will latch
    # it) until detection places it; that is also where its modes are described for analysis
    free, contact = KINDS[c.kind](scenario, stiffness=k, surface=0.0 if unknown else x_b, expected=x_e)
    if unknown:
        d = scenario.detection
        return DetectedController(free, contact, ContactDetector(d.threshold, d.release, d.debounce),
                                  blend=d.blend, nominal=0.0, stiffness=k, blend_time=d.blend_time)
    if c.kind == "paper" and x_b == 0.0:
        return HybridController(free, contact)                          # eqs. (3), (9) as the paper
    return switched(free, contact, x_b)


def make_speed_mode(scenario: Scenario, controller) -> SpeedMode:
    """The speed mode of a scenario (section 5.2) around a force ``controller``:
    M = ``controller.mass``, T = ``controller.period``, and ``actuator.max_speed``,
    ``actuator.accel_limit`` and ``actuator.anti_windup``."""
    c, a = scenario.controller, scenario.actuator
    return SpeedMode(controller, c.mass, c.period, max_speed=a.max_speed, accel_limit=a.accel_limit,
                     anti_windup=a.anti_windup)


class ControlLoop(NamedTuple):
    """The PC side of one run: the controller, its learning and, in speed mode, the
    speed-mode law around it (what :func:`make_loop` builds).

    Attributes
    ----------
    controller : Controller
        Reset, with x_fd from the estimator's prior k₀ (floored at k_min) when one runs.
    learning : Learning
    speed : SpeedMode or None
        Reset to ``initial.velocity``; None in force mode.
    """

    controller: object
    learning: Learning
    speed: SpeedMode | None


def make_loop(scenario: Scenario, *, controller=None, estimator=None) -> ControlLoop:
    """The controller, learner and speed mode of a scenario, ready for the first sample:
    what :func:`semidamp.simulate` and the robot runner both run.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller, optional
        Use this one instead of the scenario's hybrid controller (a :class:`SpeedMode`
        is taken as the speed mode itself).
    estimator : Estimator, optional
        Use this one instead of the scenario's ``estimator.method``.

    With ``controller.surface = "unknown"`` and a learner, the learner is
    :class:`OffsetLS` (k, b and the surface offset together, gated on the detected
    contact; ``estimator.method`` only switches learning on); an ``estimator`` passed
    here is used as given.
    """
    from ..estimation import estimator_from_params
    est = estimator_from_params(scenario.estimator) if estimator is None else estimator
    if controller is None:
        k = None if est is None else max(scenario.estimator.k0, scenario.estimator.k_min)  # z₀ until learned
        controller = make_controller(scenario, stiffness=k)
    if isinstance(controller, DetectedController) and est is not None and estimator is None:
        p = scenario.estimator      # an unknown surface: fit k, b and the offset together (surface_fit)
        est = OffsetLS(p.k0, p.b0, p0_k=p.p0_k, p0_b=p.p0_b, p0_offset=scenario.detection.p0_offset)
        controller.attach(est)
    controller.reset()
    learning = Learning.from_scenario(scenario, est, controller)
    speed = None
    if scenario.actuator.mode == "velocity":
        speed = controller if isinstance(controller, SpeedMode) else make_speed_mode(scenario, controller)
        speed.reset(velocity=scenario.initial.velocity)       # the robot is already moving at ẋ0
    return ControlLoop(controller, learning, speed)
