"""The hybrid simulator: :func:`simulate` runs a scenario and returns a :class:`SimResult`."""

from __future__ import annotations

from ..contact import make_contact
from ..control import make_controller
from ..params import Scenario
from ..plant import make_plant
from .continuous import run_continuous
from .result import Event, Segment, SimResult, assemble
from .sampled import run_sampled

__all__ = ["simulate", "SimResult", "Event", "Segment"]


def simulate(scenario: Scenario, *, controller=None) -> SimResult:
    """Simulate a scenario.

    Parameters
    ----------
    scenario : Scenario
        ``controller.period == 0`` selects continuous-time control (the paper's
        simulations); ``> 0`` selects sampled control with a zero-order hold.
    controller : Controller, optional
        Use this controller object instead of the scenario's hybrid controller (the
        same objects run on a robot).

    Returns
    -------
    SimResult
        ``success`` is False (with the reason in ``message``) when the run diverged or
        chattered; the arrays then cover the part that ran.
    """
    plant = make_plant(scenario.plant)
    contact = make_contact(scenario.environment)
    ctrl = make_controller(scenario) if controller is None else controller
    run = run_sampled if scenario.controller.period > 0 else run_continuous
    segments, events, success, message = run(scenario, ctrl, contact, plant)
    return assemble(segments, events, success, message, scenario.controller.force_desired, scenario)
