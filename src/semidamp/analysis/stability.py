"""Stability of each linear mode of a scenario, before anything runs on a robot.

The loop is read from the controller object's own description (``guards()`` and
``law(signs)``, :mod:`semidamp.closedloop`), so a new controller is analysed exactly as
it is simulated. For each mode (free motion; contact with the virtual damping b_v
frozen at values over [0, b_v at first touch] = [0, min(λ·x_fd, b_v,max)]) the closed
loop is linear:

- continuous control: ṡ = A_cl s, stable when every eigenvalue has Re < 0;
- sampled force mode (zero-order hold at T): s_{k+1} = (A_d + B_d K) s_k;
- speed mode (section 5.2): the :class:`~semidamp.control.speed.SpeedMode` recursion
  v_cmd,k = v_cmd,k−1 + T(F_c − F)/M with its command delay (a shift register) and the
  robot's first-order lag τ, in the state [x, v, v_cmd,k−1, q₁..q_d]; stable when the
  spectral radius is < 1.

A controller's internal state (:class:`~semidamp.control.base.StateBlock`) joins the
state vector.

The paper's conditions (eq. 12, eq. 14's sign condition, eq. 42 and the λ bounds of
section 5.1) are evaluated at x = 0 and x = x_fd and reported with both sides; they mix
units (N/m with N·s/m and kg), so they do not enter ``stable``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..closedloop import continuous_matrix, sampled_matrix, speed_matrix
from ..control import make_controller, make_speed_mode
from ..control.base import Law, PiecewiseAffine, PiecewiseController
from ..control.speed import SpeedMode
from ..plant import make_plant

__all__ = ["stability", "stability_verdict", "mode_matrices", "mode_laws", "paper_conditions", "stable_intervals",
           "stable_ke_range", "largest_stable_period", "spectral_map", "BV_POINTS", "KE_SCAN"]

#: Number of frozen b_v values per contact mode.
BV_POINTS = 21
#: Default k_e scan of :func:`stable_ke_range` [N/m].
KE_SCAN = np.logspace(0, 7, 57)


def _region_law(controller, x: float) -> Law:
    """The law of the region a controller is in at rest at position x [m]."""
    if not isinstance(controller, (PiecewiseController, PiecewiseAffine)):   # (the class first: a
        # Protocol's isinstance inspects the methods, 15 µs a call; the answer is the same)
        raise TypeError(f"{type(controller).__name__} does not describe its law (guards(), law()): "
                        "its stability cannot be analysed")
    return controller.law(tuple(g.sign(x, 0.0) for g in controller.guards()))


def _controller(scn, controller):
    if controller is not None:
        return controller.inner if isinstance(controller, SpeedMode) else controller
    return make_controller(scn)


def mode_laws(scn, controller=None) -> tuple[Law, Law, tuple[float, float]]:
    """(free law, contact law at first touch, (lowest, highest) b_v in contact).

    Parameters
    ----------
    scn : Scenario
    controller : Controller, optional
        A controller that describes its law; default the scenario's hybrid controller.

    Returns
    -------
    free, touch : Law
        The law of the region at x = −x_fd (free motion) and at x = 0⁺ (first touch).
    bv_range : (float, float)
        The virtual damping b_v(x) [N·s/m] of the controller's regions on the way
        from the touch to x_fd (eq. 9: from min(λ·x_fd, b_v,max) down to 0); contact
        is analysed with b_v frozen over this range, or at its one value when it is
        constant.
    """
    ctrl = _controller(scn, controller)
    free = _region_law(ctrl, -scn.x_fd)
    touch = _region_law(ctrl, 0.0)
    xs = [scn.x_fd * f for f in (0.0, 0.25, 0.5, 0.75, 1.0)]
    bvs = [float(_region_law(ctrl, x).damping(x)) for x in xs]
    return free, touch, (min(bvs), max(bvs))


def mode_matrices(scn, contact: bool, bv: float = 0.0, controller=None) -> tuple[str, np.ndarray]:
    """("continuous" | "discrete", closed-loop matrix) of one linear mode.

    Parameters
    ----------
    scn : Scenario
    contact : bool
        Contact mode (b_v frozen at ``bv``) or free motion.
    bv : float or 1-D array_like
        Frozen virtual damping [N·s/m] of the contact mode; an array of values gives
        the stack of their matrices (n, ·, ·), each equal to the one built alone.
    controller : Controller, optional
        A controller that describes its law (``guards()``, ``law()``); default the
        scenario's hybrid controller with the true k_e.
    """
    if contact and np.ndim(bv) == 1:
        bv = np.asarray(bv, dtype=float)
    return _matrix(scn, contact, bv, _Loop(scn, controller))


class _Loop:
    """What every mode of one scenario shares, built once: its laws (:func:`mode_laws`),
    the plant, and in speed mode the :class:`~semidamp.control.speed.SpeedMode`."""

    def __init__(self, scn, controller=None) -> None:
        ctrl = _controller(scn, controller)            # built once, read by every mode
        self.free, self.touch, self.bv_range = mode_laws(scn, ctrl)
        self.plant = make_plant(scn.plant)
        self.speed = None
        if scn.actuator.mode == "velocity":
            self.speed = controller if isinstance(controller, SpeedMode) else make_speed_mode(scn, ctrl)


def _matrix(scn, contact: bool, bv, loop: _Loop) -> tuple[str, np.ndarray]:
    """:func:`mode_matrices` on the shared pieces of ``loop``; for the contact mode, ``bv``
    may be an array of frozen values [N·s/m]: then the stack of their matrices, each
    equal to its own (the sampled and speed-mode builders stack them in one pass)."""
    e, act = scn.environment, scn.actuator
    T = scn.controller.period
    free, touch = loop.free, loop.touch
    many = contact and np.ndim(bv) == 1
    if many and act.mode != "velocity" and T == 0:    # continuous: one matrix at a time
        return "continuous", np.stack([_matrix(scn, True, float(b), loop)[1] for b in bv])
    law = touch._replace(bv0=0.0 if many else float(bv), bv1=0.0, xc=0.0) if contact else free
    rows = bv if many else None
    ke, be = (e.stiffness, e.damping) if contact else (0.0, 0.0)
    plant = loop.plant
    if act.mode == "velocity":
        return "discrete", speed_matrix(loop.speed, law, ke, be, act.lag, act.delay, bv=rows)
    if T == 0:
        n = 2 + (0 if law.state is None else law.state.size)
        return "continuous", continuous_matrix(plant, law, ke, be, 0.0)[:n, :n]
    return "discrete", sampled_matrix(plant, law, ke, be, T, bv=rows)


def _assess(kind: str, eig: np.ndarray) -> dict[str, Any]:
    """One mode's entry of :func:`stability` from its eigenvalues."""
    if kind == "continuous":
        worst = float(np.max(eig.real))
        return {"eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
                "max_real_part": worst, "margin": -worst, "stable": worst < 0}
    rho = float(np.max(np.abs(eig)))
    return {"eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "spectral_radius": rho, "margin": 1.0 - rho, "stable": rho < 1.0}


def paper_conditions(scn) -> list[dict[str, Any]]:
    """Eqs. (12), (14), (42) and the λ bounds of section 5.1 at x = 0 and x = x_fd, SI units."""
    c, e = scn.controller, scn.environment
    M = c.mass
    xfd = c.force_desired / e.stiffness
    out = []
    for where, x in (("x = 0", 0.0), ("x = x_fd", xfd)):
        bv = min(c.lam * abs(x - xfd), c.bv_max)
        rows = [
            ("eq. (12)", "1 + b_f + λ|x − x_fd| − 2M > 0", 1 + c.bf + bv - 2 * M, 0.0, ">"),
            ("eq. (14)", "M − (b_f + λ|x − x_fd|) ≤ 0", M - (c.bf + bv), 0.0, "<="),
            ("eq. (42)", "k_p1 ≤ (k_p2 + 1) + (b_f + λx_fd) + 2k_p2k_e + k_p2k_e²", c.kp1,
             (c.kp2 + 1) + (c.bf + c.lam * xfd) + 2 * c.kp2 * e.stiffness + c.kp2 * e.stiffness ** 2, "<="),
            ("λ bound 1 (section 5.1)", "λ|x − x_fd| ≥ M − b_f", bv, M - c.bf, ">="),
            ("λ bound 2 (section 5.1)", "λx_fd ≥ k_p1 − (k_p2 + 1 + b_f + 2k_p2k_e + k_p2k_e²)", c.lam * xfd,
             c.kp1 - (c.kp2 + 1 + c.bf + 2 * c.kp2 * e.stiffness + c.kp2 * e.stiffness ** 2), ">="),
        ]
        for name, text, lhs, rhs, op in rows:
            holds = {">": lhs > rhs, "<=": lhs <= rhs, ">=": lhs >= rhs}[op]
            out.append({"condition": name, "text": text, "at": where, "lhs": float(lhs), "rhs": float(rhs),
                        "holds": bool(holds),
                        "note": "mixes units (N/m, N·s/m, kg): a change of units can change the verdict"})
    return out


def stability(scenario, controller=None) -> dict[str, Any]:
    """Stability of every linear mode of a scenario.

    The loop is read from the controller's own description (``guards()``, ``law()``;
    :mod:`semidamp.closedloop`): ``controller`` (default: the scenario's hybrid
    controller) may be any controller that describes its law.

    Returns
    -------
    dict
        ``stable`` (every mode stable over the whole b_v range), ``spectral_radius``
        (the largest over the modes, sampled loops; None for continuous control),
        ``kind``, ``modes`` (per-mode detail: free motion, and contact at each frozen
        b_v) and ``paper_conditions`` (reported, not part of ``stable``).
    """
    kind, bvs, eigs = _modes(scenario, controller)
    modes = [{"mode": "free", "b_v": None, **_assess(kind, eigs[0])}]
    modes += [{"mode": "contact", "b_v": float(bv), **_assess(kind, eig)} for bv, eig in zip(bvs, eigs[1:])]
    stable = all(m["stable"] for m in modes)
    rho = max(m["spectral_radius"] for m in modes) if kind == "discrete" else None
    return {"scenario": scenario.name, "kind": kind, "stable": bool(stable), "spectral_radius": rho,
            "modes": modes, "paper_conditions": paper_conditions(scenario)}


def stability_verdict(scenario, controller=None) -> tuple[bool, float | None, float]:
    """The summary of :func:`stability` without its per-mode detail, for sweeps and tuning.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller, optional
        As in :func:`stability`.

    Returns
    -------
    stable : bool
        Every mode stable, as ``stability(scenario)["stable"]``.
    spectral_radius : float or None
        The largest over the modes (sampled loops; None for continuous control).
    margin : float
        The worst mode's margin: 1 − ρ (sampled), −max Re(λ) [1/s] (continuous).
    """
    kind, _, eigs = _modes(scenario, controller)
    stacked = isinstance(eigs, np.ndarray)          # one row of eigenvalues per mode
    if kind == "continuous":
        worst = eigs.real.max(axis=1) if stacked else np.array([np.max(e.real) for e in eigs])
        return bool((worst < 0).all()), None, float((-worst).min())
    rhos = np.abs(eigs).max(axis=1) if stacked else np.array([np.max(np.abs(e)) for e in eigs])
    return bool((rhos < 1.0).all()), float(rhos.max()), float((1.0 - rhos).min())


def _modes(scenario, controller) -> tuple[str, np.ndarray, Any]:
    """(kind, the frozen b_v values of the contact modes, the eigenvalues of every mode:
    free motion first, then contact at each b_v; one row each of an array when the modes'
    matrices have one size, else a list)."""
    loop = _Loop(scenario, controller)            # the laws, plant and speed mode, once for every mode
    lo, hi = loop.bv_range
    bvs = np.linspace(lo, hi, BV_POINTS) if hi > lo else np.array([lo])
    kind, Phi = _matrix(scenario, False, 0.0, loop)
    contact = _matrix(scenario, True, bvs, loop)[1]          # every b_v at once
    if contact.shape[1:] == Phi.shape:            # one LAPACK call for the stack (the same geev per matrix)
        return kind, bvs, np.linalg.eigvals(np.concatenate([Phi[None], contact]))
    return kind, bvs, [np.linalg.eigvals(Phi)] + list(np.linalg.eigvals(contact))


def _with(scenario, **overrides):
    """A copy of the scenario with ``section__name=value`` overrides (validated again by
    the frozen dataclasses)."""
    sections: dict[str, dict[str, Any]] = {}
    for key, value in overrides.items():
        section, name = key.split("__")
        sections.setdefault(section, {})[name] = value
    return replace(scenario, **{s: replace(getattr(scenario, s), **kv) for s, kv in sections.items()})


def _margin(scenario) -> float:
    """Stability margin of the worst mode (> 0 stable): 1 − ρ, or −max Re(λ)."""
    return stability_verdict(scenario)[2]


def stable_intervals(scenario, key: str, values, *, refine: int = 40) -> list[list[float]]:
    """Intervals of one parameter over which every mode is stable.

    Parameters
    ----------
    scenario : Scenario
    key : str
        ``"bf"``, ``"kp2"`` (controller gains), ``"bv0"`` (λ·x_fd, the virtual damping
        at first touch: λ = bv0 / x_fd) or ``"stiffness"`` (k_e).
    values : sequence of float
        Increasing scan grid; each sign change of the margin is refined by bisection.
    refine : int
        Bisection steps per boundary.

    Returns
    -------
    list of [low, high]
        Possibly empty; ``high`` is ``inf`` when the last grid value is stable (the
        interval is taken as unbounded), ``low`` is the first grid value when the
        first one is stable.
    """
    def build(v):
        if key == "stiffness":
            return _with(scenario, environment__stiffness=float(v))
        if key == "bv0":
            return _with(scenario, controller__lam=float(v) / scenario.x_fd)
        return _with(scenario, **{f"controller__{key}": float(v)})

    vals = [float(v) for v in values]
    ok = [_margin(build(v)) > 0 for v in vals]

    def edge(a, b, ok_a):
        for _ in range(refine):
            m = 0.5 * (a + b)
            if (_margin(build(m)) > 0) == ok_a:
                a = m
            else:
                b = m
        return a if ok_a else b

    out, start = [], (vals[0] if ok[0] else None)
    for i in range(1, len(vals)):
        if ok[i] and not ok[i - 1]:
            start = edge(vals[i - 1], vals[i], False)
        elif ok[i - 1] and not ok[i]:
            out.append([start, edge(vals[i - 1], vals[i], True)])
            start = None
    if start is not None:
        out.append([start, math.inf])
    return out


def stable_ke_range(scenario, values=None) -> list[list[float]]:
    """Intervals of k_e [N/m] over which the scenario's loop is stable."""
    values = KE_SCAN if values is None else values
    return stable_intervals(scenario, "stiffness", values)


def largest_stable_period(scenario, *, t_max: float = 0.1, n: int = 60) -> float | None:
    """Largest T [s] such that every T' in (0, T] is stable (None if none on the grid)."""
    grid = np.logspace(-6, math.log10(t_max), n)
    last_ok = None
    for i, T in enumerate(grid):
        if _margin(_with(scenario, controller__period=float(T))) > 0:
            last_ok = float(T)
            continue
        if last_ok is None:
            return None
        a, b = last_ok, float(T)
        for _ in range(50):
            m = 0.5 * (a + b)
            if _margin(_with(scenario, controller__period=m)) > 0:
                a = m
            else:
                b = m
        return a
    return last_ok


def spectral_map(scenario, periods, stiffnesses) -> np.ndarray:
    """Largest spectral radius over the modes on a (T, k_e) grid, shape (len(T), len(k_e))."""
    out = np.empty((len(periods), len(stiffnesses)))
    for i, T in enumerate(periods):
        for j, k in enumerate(stiffnesses):
            out[i, j] = stability(_with(scenario, controller__period=float(T),
                                        environment__stiffness=float(k)))["spectral_radius"]
    return out
