"""Continuous-time control (the paper's simulations).

The closed loop is piecewise: each region of the guard signs has one control
:class:`~semidamp.control.base.Law` and one contact piece. Linear regions (every
region when λ = 0) are solved exactly by matrix exponentials on a grid finer than a
quarter of the fastest time scale; regions with b_v = λ|x − x_fd| are integrated with
DOP853 at ``sim.rtol``/``sim.atol``. Guard crossings are located on the dense solution
(see :mod:`semidamp.sim.events`) and the solution restarts on the other side. With an
unknown surface (a :class:`~semidamp.control.detection.DetectedController`) the
controller's modes switch at force thresholds located the same way
(:mod:`semidamp.sim.detect`).
"""

from __future__ import annotations

import math

import numpy as np

from ..closedloop import continuous_matrix, region_accel
from ..control.base import Law, PiecewiseAffine
from ..control.detection import DetectedController
from .common import diverged, too_many_rows, too_many_steps
from .detect import EventDetection
from .engine import Switching
from .linear import expm, power_orbit, spectral_radius2
from .result import Event, Segment

__all__ = ["run_continuous"]

CHUNK = 4096
#: Steps between re-anchored states of a linear orbit (a power of two).
ANCHOR = 64
#: DOP853 steps may span this many output-grid steps; error control keeps them far
#: shorter than any motion that could cross a guard and come back within one step.
MAX_STEP_FACTOR = 20.0


def _grid_step(rho: float, output_step: float) -> float:
    return min(output_step, 0.25 / rho) if rho > 0 else output_step


def _rate(A: np.ndarray, n: int) -> float:
    """Fastest rate [1/s] of the first n (dynamic) states of an augmented matrix."""
    if n == 2:
        return spectral_radius2(A)
    return float(np.max(np.abs(np.linalg.eigvals(A[:n, :n]))))


def _orbit(P: np.ndarray, PK: np.ndarray, z: np.ndarray, n: int) -> np.ndarray:
    """States after 0..n steps of Φ: anchors every K steps by Φᴷ, Φʲ from each anchor.

    Powering Φ n times multiplies its rounding error by n; re-anchoring keeps the
    error near (n/K + K)·ε instead of n·ε.
    """
    K = len(P)
    n_anchor = n // K + 1
    anchors = power_orbit(PK, z, n_anchor - 1)
    Z = np.tensordot(anchors, P, axes=([1], [2])).reshape(-1, len(z))
    return Z[: n + 1]


def _linear(A, z0, t0, t_end, h, sw):
    """Exact solution of ż = A z from t0 until t_end or the first guard crossing."""
    phi = expm(A * h)
    P = np.empty((ANCHOR, len(z0), len(z0)))
    P[0] = np.eye(len(z0))
    filled, power = 1, phi
    while filled < ANCHOR:
        P[filled: 2 * filled] = P[:filled] @ power
        filled *= 2
        power = power @ power
    PK = expm(A * (ANCHOR * h))
    ts, zs = [np.array([t0])], [z0[None, :]]
    tc, z = t0, z0
    while True:
        remaining = t_end - tc
        nfull = int(math.floor(remaining / h * (1 + 1e-12)))
        n = min(nfull, CHUNK)
        with np.errstate(over="ignore", invalid="ignore"):
            Zc = _orbit(P, PK, z, n) if n > 0 else z[None, :]
        tcs = tc + h * np.arange(n + 1)
        last = n == nfull and t_end - tcs[-1] > 1e-14 * max(1.0, abs(t_end))
        if last:
            Zc = np.vstack([Zc, expm(A * (t_end - tcs[-1])) @ Zc[-1]])
            tcs = np.append(tcs, t_end)
        elif n == nfull:
            tcs[-1] = t_end
        bad = ~np.isfinite(Zc[:, :2]).all(axis=1) | (np.abs(Zc[:, 0]) > sw.limit)
        nb = int(np.argmax(bad)) if bad.any() else None
        with np.errstate(over="ignore", invalid="ignore"):   # a diverging orbit: cut at nb below
            Acc = Zc @ A[1]
        grid_t, grid_z = tcs, Zc

        def evaluate(t, grid_t=grid_t, grid_z=grid_z):
            j = min(max(int(np.searchsorted(grid_t, t, side="right")) - 1, 0), len(grid_t) - 1)
            zz = expm(A * (t - grid_t[j])) @ grid_z[j]
            return zz[0], zz[1], float(A[1] @ zz)

        stop = nb if nb is not None else len(tcs)
        hit = sw.locate(tcs[:stop], Zc[:stop, 0], Zc[:stop, 1], Acc[:stop], evaluate) if stop > 1 else None
        if hit is not None:
            te, gi = hit
            j = min(max(int(np.searchsorted(tcs, te, side="right")) - 1, 0), len(tcs) - 1)
            ze = expm(A * (te - tcs[j])) @ Zc[j]
            keep = tcs[1:j + 1] if tcs[j] < te else tcs[1:j]
            nk = len(keep)
            ts += [keep, np.array([te])]
            zs += [Zc[1:1 + nk], ze[None, :]]
            return np.concatenate(ts), np.vstack(zs), (te, gi), None
        if nb is not None:
            ts.append(tcs[1:nb + 1])
            zs.append(Zc[1:nb + 1])
            return np.concatenate(ts), np.vstack(zs), None, diverged(float(tcs[nb]), sw.limit)
        ts.append(tcs[1:])
        zs.append(Zc[1:])
        tc, z = float(tcs[-1]), Zc[-1]
        if n == nfull:
            return np.concatenate(ts), np.vstack(zs), None, None


def _nonlinear(law: Law, plant, ke, be, y0, t0, t_end, hmax, sw, rtol, atol):
    """DOP853 integration of a region with state-dependent damping, with guard location."""
    from scipy.integrate import DOP853, OdeSolution  # imported where used: import semidamp stays light
    # M ẍ = F_c − b ẋ − F_e with F = F_e = ke x + be ẋ (eq. 1, eq. 9)
    Kx, Kv, B1 = region_accel(plant, law, ke, be)
    offset, inv_m = law.offset, 1.0 / plant.mass
    p0 = offset[0] if len(offset) == 1 else None

    def rhs(t, y):
        x, v = y
        p = p0 if p0 is not None else law.offset_at(t)
        return np.array([v, (p + Kx * x + (Kv - B1 * x) * v) * inv_m])

    solver = DOP853(rhs, t0, np.asarray(y0, dtype=float), t_end, max_step=MAX_STEP_FACTOR * hmax,
                    rtol=rtol, atol=atol)
    ts, interps = [t0], []
    x0, v0 = y0
    a0 = rhs(t0, y0)[1]
    hit, message = None, None
    while solver.status == "running":
        # at rest both of DOP853's error estimates can underflow to 0 (0/0 in its norm)
        with np.errstate(invalid="ignore", divide="ignore"):
            msg = solver.step()
        if solver.status == "failed":
            message = f"integrator failed at t={solver.t:.6g} s: {msg}"
            break
        t1 = solver.t
        x1, v1 = solver.y
        a1 = rhs(t1, solver.y)[1]
        dense = solver.dense_output()
        if sw.may_cross(x0, v0, a0, x1, v1, a1, t1 - ts[-1]):
            def evaluate(t, dense=dense):
                y = dense(t)
                return y[0], y[1], rhs(t, y)[1]
            hit = sw.locate(np.array([ts[-1], t1]), np.array([x0, x1]), np.array([v0, v1]),
                            np.array([a0, a1]), evaluate)
        interps.append(dense)
        if hit is not None:
            ts.append(hit[0])
            break
        ts.append(t1)
        message = sw.diverged(t1, x1)
        if message:
            break
        x0, v0, a0 = x1, v1, a1
    sol = OdeSolution(np.array(ts), interps) if interps else None
    t_stop = ts[-1]
    n = max(int(math.ceil((t_stop - t0) / hmax - 1e-9)), 1)
    grid = np.linspace(t0, t_stop, n + 1)
    Y = sol(grid).T if sol is not None else np.array([y0])
    if sol is None:
        grid = np.array([t0])
    return grid, Y, sol, hit, message


def run_continuous(scenario, controller, contact, plant, learning, noise) -> tuple[list[Segment], list[Event], bool, str]:
    """Simulate continuous-time control; returns segments, events, success and message.

    The closed loop of each region is read from the controller's description
    (``guards()``, ``law(signs)``; :mod:`semidamp.closedloop`). Segments also end at the
    estimator's sample instants, where x_fd may move; ``noise()`` is added to the
    force the estimator reads.
    """
    if not isinstance(controller, PiecewiseAffine):
        raise TypeError(f"{type(controller).__name__} does not describe its law (guards(), law()): "
                        "continuous-time control needs it; use a sampled loop (controller.period > 0)")
    sim = scenario.sim
    t, t_end = 0.0, sim.duration
    x, v = scenario.initial.position, scenario.initial.velocity
    det = EventDetection(controller) if isinstance(controller, DetectedController) else None
    guards_of, law_of = (controller.guards, controller.law) if det is None else (det.guards, det.law)
    sw = Switching(contact, controller.guards() if det is None else controller.mode_guards(), x, v, learning,
                   sim.max_events, sim.divergence_limit)
    segments: list[Segment] = []
    xi = None
    if det is not None:
        det.start(sw, t, x, v, controller.internal_state())

    def learn(t, x, v):
        ke, be = sw.piece()
        learning.sample(t, x, v, ke * x + be * v + noise())
        sw.regroup(guards_of(), x, v)

    if learning.active and sw.in_contact:   # starts in contact
        learning.start(t)
        learn(t, x, v)
    rows = 0.0                                   # output samples so far (the stated work limit)
    steps = 0.0                                  # DOP853 steps so far, at least (the stated work limit)
    while True:
        t_stop = min(learning.next, t_end, math.inf if det is None else det.stop)
        law = law_of(sw.controller_signs())
        ke, be = sw.piece()
        in_contact = sw.in_contact
        if law.linear:
            A = continuous_matrix(plant, law, ke, be, t)
            n_xi = 0 if law.state is None else law.state.size
            if xi is None:                       # the controller's internal state ξ(0)
                xi = np.asarray(controller.internal_state(), dtype=float) if n_xi else np.zeros(0)
            z0 = np.zeros(A.shape[0])
            z0[0], z0[1], z0[2:2 + n_xi], z0[2 + n_xi] = x, v, xi, 1.0
            h = _grid_step(_rate(A, 2 + n_xi), sim.output_step)
            fail = too_many_rows(rows + (t_stop - t) / h, h)
            if fail:
                return segments, sw.events, False, fail
            grid, Z, hit, fail = _linear(A, z0, t, t_stop, h, sw)
            xi = Z[-1, 2:2 + n_xi].copy()
            seg = Segment(t=grid, z=Z, ke=ke, be=be, contact=in_contact, A=A, law=law)
        else:
            kx, kv, b1 = region_accel(plant, law, ke, be)
            rho = math.sqrt(abs(kx) / plant.mass) + abs(kv - b1 * x) / plant.mass
            h = _grid_step(rho, sim.output_step)
            # DOP853 steps are capped at MAX_STEP_FACTOR·h: the rest of the run at this time scale takes
            # at least (t_end − t)/cap of them (an estimator sample ends the region, not the time scale)
            cap = MAX_STEP_FACTOR * h
            fail = too_many_rows(rows + (t_stop - t) / h, h) or too_many_steps(steps + (t_end - t) / cap, cap)
            if fail:
                return segments, sw.events, False, fail
            grid, Z, sol, hit, fail = _nonlinear(law, plant, ke, be, (x, v), t, t_stop, h, sw, sim.rtol, sim.atol)
            steps += (float(grid[-1]) - t) / cap
            seg = Segment(t=grid, z=Z[:, :2], ke=ke, be=be, contact=in_contact, sol=sol, law=law)
        segments.append(seg)
        rows += len(grid)
        if fail:
            return segments, sw.events, False, fail
        if hit is None:
            t, x, v = float(grid[-1]), float(Z[-1, 0]), float(Z[-1, 1])
            if t >= t_end:
                break
            if det is not None and t >= det.stop:   # the ramp after a release is over
                controller.end_blend()
                if not learning.due(t):
                    continue
            if sw.in_contact:                    # an estimator sample in contact
                learn(t, x, v)
            else:
                learning.tick(t)
            continue
        te, gi = hit
        xe, ve, fail = sw.cross(gi, te, float(Z[-1, 0]), float(Z[-1, 1]), t)
        seg.z[-1, 0], seg.z[-1, 1] = xe, ve      # both limits of the event lie on the guard
        if fail:
            return segments, sw.events, False, fail
        t, x, v = te, xe, ve
        if det is not None:
            det.event(sw, te, xe, ve, () if xi is None else xi)
        if t >= t_end:
            break
        if sw.events[-1].kind == "contact" and learning.active and learning.due(te):
            learn(te, xe, ve)                    # the first sample is the touch itself
    return segments, sw.events, True, "completed"
