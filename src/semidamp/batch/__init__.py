"""Batched kernels: many scenarios of one shape at once, metrics on the fly (issue 11).

:func:`run` takes a list of scenarios and returns, for each, what the scalar path
(:func:`semidamp.simulate` + :func:`semidamp.contact_metrics`) gives: the metrics dict,
success and message. Scenarios the compiled loop reproduces exactly are run there
(:mod:`semidamp.batch.sampled`: the sampled force loop with ideal sensors, no learner
and the bilateral surface, any λ, the approaches of many runs side by side in
:mod:`semidamp.batch.lanes`; :mod:`semidamp.batch.speed`: the speed-mode loop);
every other one, and every run the kernel flags as undecidable (see
:mod:`semidamp.batch.accum`), runs on the scalar path.
:func:`unsupported` says why a scenario is not for the kernel.

Needs numba (the ``sweep`` extra); the first call compiles (cached on disk).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["run", "unsupported", "parameters"]


def unsupported(scenario) -> str | None:
    """Why the compiled loop cannot run ``scenario`` exactly, or None when it can.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str or None
    """
    c = scenario.controller
    if c.period <= 0:
        return "continuous-time control (the continuous loop stays scalar)"
    if c.kind != "paper":
        return f"a baseline controller (controller.kind = {c.kind}): not in the batched kernel"
    from ..control import believed_surface
    x_b, _, unknown = believed_surface(scenario)
    if unknown or x_b != 0.0:
        return ("a surface the controller detects or believes elsewhere (controller.surface = "
                f"{c.surface!r}): not in the batched kernel yet")
    if scenario.actuator.mode != "force":
        from .speed import unsupported as speed_unsupported
        return speed_unsupported(scenario)
    if scenario.estimator.method != "none":
        return f"a learner (estimator.method = {scenario.estimator.method}): not in the batched kernel yet"
    if not scenario.sensor.ideal:
        return "a sensor model: not in the batched kernel yet"
    if scenario.environment.unilateral:
        return "a unilateral surface (a second guard): not in the batched kernel yet"
    return None


def parameters(scenario) -> np.ndarray:
    """The kernel's parameter row of a scenario (:data:`~semidamp.batch.sampled.P_SIZE` values).

    Parameters
    ----------
    scenario : Scenario
    """
    from .sampled import P_SIZE
    c, e, pl, s, i = scenario.controller, scenario.environment, scenario.plant, scenario.sim, scenario.initial
    offset = _offset(scenario)
    p = np.zeros(P_SIZE)
    p[:18] = (pl.mass, pl.friction, e.stiffness, e.damping, c.force_desired, c.kp2, c.bf, c.lam, c.bv_max,
              c.period, s.duration, i.position, i.velocity, s.divergence_limit, s.max_events, c.kp1, c.kd,
              len(offset))
    p[18:18 + len(offset)] = offset
    return p


_OFFSETS: dict = {}


def _offset(scenario) -> tuple[float, ...]:
    """The ascending offsets of p(t) in the free-motion law (eq. (3)), from the controller
    :func:`~semidamp.control.make_controller` builds; remembered per (M, k_p1, k_d, x_d),
    all that eq. (3)'s p(t) = M ẍ_d + k_p1 x_d + k_d ẋ_d reads (the controller costs
    ~20 µs to build, and a sweep seldom varies these)."""
    c = scenario.controller
    key = (c.mass, scenario.plant.mass, c.kp1, c.kd, scenario.trajectory)
    got = _OFFSETS.get(key)
    if got is None:
        from ..control import make_controller
        if len(_OFFSETS) >= 4096:
            _OFFSETS.clear()
        got = _OFFSETS[key] = make_controller(scenario).position.law(()).offset
    return got


def _message(code: int, t: float, events: int, limit: float) -> str:
    from .sampled import FAIL_CHATTER, FAIL_DIVERGED, FAIL_EVENTS
    if code == FAIL_DIVERGED:
        return f"diverged at t={t:.6g} s (|x| > {limit:g} m)"
    if code == FAIL_EVENTS:
        return f"stopped after {events} events at t={t:.6g} s (sim.max_events)"
    if code == FAIL_CHATTER:
        return (f"chattering on guard 'surface' at t={t:.6g} s "
                "(sliding motion along a switching surface is not supported)")
    return "completed"


def _figures(vals, status, limit: float) -> tuple[dict, bool, str, str]:
    """(metrics, success, message, "batch") of one kernel row: its figures ``vals``
    (``accum.N_OUT``) and status (``sampled.ST_SIZE``)."""
    from ..analysis.metrics import METRIC_KEYS
    m = {k: (None if math.isnan(vals[n]) else float(vals[n])) for n, k in enumerate(METRIC_KEYS)}
    if m["contact_losses"] is not None:
        m["contact_losses"] = int(m["contact_losses"])
    m.update(refined=True, resolution_s=float(vals[16]), force_resolution_N=float(vals[17]))
    msg = _message(int(status[1]), float(status[2]), int(status[3]), limit)
    return m, bool(status[0]), msg, "batch"


def _scalar(scenario):
    from ..analysis import contact_metrics
    from ..sim import simulate
    res = simulate(scenario)
    return contact_metrics(res), res.success, res.message


def run(scenarios, *, fallback: bool = True) -> list[tuple[dict, bool, str, str]]:
    """Simulate scenarios and return their metrics, batched where the kernel can.

    Parameters
    ----------
    scenarios : sequence of Scenario
    fallback : bool
        Run the scenarios the kernel flags on the scalar path (True), or return the
        kernel's figures for them anyway (False, for tests of the kernel itself).

    Returns
    -------
    list of (metrics, success, message, path)
        ``metrics`` has the keys of :func:`semidamp.contact_metrics`; ``path`` is
        ``"batch"`` or ``"scalar"``.
    """
    scenarios = list(scenarios)
    out: list = [None] * len(scenarios)
    ok = [unsupported(s) is None for s in scenarios]
    idx = [j for j, s in enumerate(scenarios) if ok[j] and s.actuator.mode == "force"]
    speed = [j for j, s in enumerate(scenarios) if ok[j] and s.actuator.mode != "force"]
    if speed:                                   # the speed-mode loop (batch/speed.py)
        from .speed import run_speed
        for j, r in zip(speed, run_speed([scenarios[j] for j in speed], fallback=fallback)):
            out[j] = r
    if idx:
        from .accum import N_OUT
        from .lanes import run_lanes
        from .sampled import ST_SIZE
        P = np.stack([parameters(scenarios[j]) for j in idx])
        OUT, ST = np.empty((len(idx), N_OUT)), np.empty((len(idx), ST_SIZE))
        run_lanes(P, OUT, ST)
        for row, j in enumerate(idx):
            if fallback and ST[row, 4]:
                continue
            out[j] = _figures(OUT[row], ST[row], scenarios[j].sim.divergence_limit)
    for j, s in enumerate(scenarios):
        if out[j] is None:
            out[j] = (*_scalar(s), "scalar")
    return out
