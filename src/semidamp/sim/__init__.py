"""The hybrid simulator: :func:`simulate` runs a scenario and returns a :class:`SimResult`."""

from __future__ import annotations

from ..contact import make_contact
from ..control import make_loop
from ..control.speed import SpeedMode
from ..params import Scenario
from ..plant import make_plant
from ..sensors import SampleNoise, make_sensors
from .continuous import run_continuous
from .result import Event, Segment, SimResult, assemble
from .sampled import run_sampled
from .velocity import run_velocity

__all__ = ["simulate", "SimResult", "Event", "Segment"]


def _numerical(exc: ValueError) -> bool:
    """A ValueError that NumPy/SciPy raise on non-finite numbers (LinAlgError, or
    "array must not contain infs or NaNs")."""
    import numpy as np
    return isinstance(exc, np.linalg.LinAlgError) or "inf" in str(exc) or "NaN" in str(exc)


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
        ``success`` is False (with the reason in ``message``) when the run diverged,
        chattered, would exceed the stated work limit, or left double precision; the
        arrays then cover the part that ran (nothing, for a numerical failure).
    """
    plant = make_plant(scenario.plant)
    contact = make_contact(scenario.environment)
    if isinstance(controller, SpeedMode) and (scenario.actuator.mode != "velocity"
                                              or controller.period != scenario.controller.period):
        raise ValueError(f"a SpeedMode (period {controller.period:g} s) needs actuator.mode = velocity and "
                         f"controller.period = {controller.period:g} (the scenario has "
                         f"{scenario.actuator.mode!r}, {scenario.controller.period:g} s)")
    ctrl, learning, speed = make_loop(scenario, controller=controller, estimator=estimator)
    est = learning.estimator
    sensors = make_sensors(scenario.sensor)
    try:
        if speed is not None:
            segments, events, success, message = run_velocity(scenario, speed, contact, learning, sensors)
        elif scenario.controller.period > 0:
            segments, events, success, message = run_sampled(scenario, ctrl, contact, plant, learning, sensors)
        else:
            noise = SampleNoise(scenario.sensor.force_noise, scenario.sensor.seed)
            segments, events, success, message = run_continuous(scenario, ctrl, contact, plant, learning, noise)
    except (ArithmeticError, MemoryError, ValueError) as exc:
        if isinstance(exc, ValueError) and not _numerical(exc):
            raise
        # the scenario's numbers leave double precision (e.g. k_e/M of 1e30 1/s²): a clean failed run
        segments, events, success = [], [], False
        message = f"numerical failure: {type(exc).__name__}: {exc} (the scenario's numbers overflow double precision)"
    res = assemble(segments, events, success, message, scenario.controller.force_desired, scenario)
    res.set_estimates(learning.log, known=(scenario.environment.stiffness, scenario.environment.damping)
                      if est is None else None)
    res.extras["sensor_dropouts"] = sensors.dropouts
    res.extras["estimator_constraints"] = getattr(est, "constraints", None)   # k_min, activity (None: no learner)
    bad = _first_nonfinite(res)
    if bad is not None:                          # a non-finite state or command is never a success:
        name, row = bad                          # the run ends before it, and says so
        message = f"non-finite {name} at t={float(res.t[row]):.6g} s" if res.success else res.message
        keep, left = [], row
        for seg in segments:
            if left <= 0:
                break
            n = len(seg.t)
            keep.append(seg if n <= left else _head(seg, left))
            left -= n
        t_bad = float(res.t[row])
        res = assemble(keep, [e for e in events if e.t < t_bad], False, message,
                       scenario.controller.force_desired, scenario)
        res.set_estimates([e for e in learning.log if e[0] < t_bad],
                          known=(scenario.environment.stiffness, scenario.environment.damping)
                          if est is None else None)
        res.extras["sensor_dropouts"] = sensors.dropouts
        res.extras["estimator_constraints"] = getattr(est, "constraints", None)
    return res


def _first_nonfinite(res):
    """(column, row) of the first non-finite x, ẋ, F or F_c of a result, or None."""
    import numpy as np
    first = None
    for name in ("x", "xdot", "force", "command"):
        col = getattr(res, name)
        if col is not None and len(col):
            bad = ~np.isfinite(col)
            if bad.any() and (first is None or int(np.argmax(bad)) < first[1]):
                first = name, int(np.argmax(bad))
    return first


def _head(seg: Segment, n: int) -> Segment:
    """The first n rows of a segment (its dense solution is the same law from the same start)."""
    from dataclasses import replace
    cut = {k: getattr(seg, k)[:n] for k in ("t", "z", "mode", "damping", "command") if getattr(seg, k) is not None}
    return replace(seg, **cut)
