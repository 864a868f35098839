"""Benchmark: the per-period and per-event cost of semidamp's sampled loops, against peers in the same run.

Rows (the speed table of issue 8):

- **sampled force mode, per period**: ``paper-fig4`` with T = 1e-4 s in steady
  contact (one event, the touch at t = 1 s). semidamp's cost is the marginal one,
  (time of a 12 s run − time of a 2 s run) / periods in between, so set-up, the
  approach and the touch cancel. Peers, all started from semidamp's own sample at
  t = 2 s and run over the same periods:

  a. a compiled exact recursion (C, ``gcc -O2``, one ctypes call for all periods;
     :mod:`benchmarks._compiled`): x, ẋ ← Φ·[x, ẋ, F_c] with the hybrid law of eq. (3)
     and the same per-period test for a possible surface crossing;
  b. the same recursion in plain Python floats, with its samples kept in a list and
     turned into an array as a simulator must: the floor of a Python loop without
     the controller protocol;
  c. ``scipy.signal.dlsim`` on the closed loop in contact (linear there, since
     λ = 0): the NumPy way, a Python loop of 2-element array products per sample.
     It has no crossing test, so it does less work than the others.

  Each peer's samples must agree with semidamp's (the largest |Δx| is printed; the
  check fails above 1e-12 m), so every peer computes the same trajectory.
- **speed mode, per period**: ``ur10-balloon-semiactive`` (T = 10 ms, λ = 2e4), as
  shipped (LS learner at every sample) and with the known environment
  (``estimator.method = none``); marginal cost between a 5 s and a 45 s run. Peer: the
  C recursion of section 5.2 from t = 0, v_cmd,k = v_cmd,k−1 + T (F_c,k − F_k)/M with
  an ideal actuator (x advances by ẋ T, the touch located exactly on the straight
  line), with the same LS learner where semidamp has one; its final x, ẋ (and k̂)
  must agree with semidamp's.
- **sampled force mode, per event**: ``paper-fig4`` with T = 1e-3 s, which bounces
  (hundreds of contact/release events in 1.5 s). semidamp's cost per event is
  (run time − periods × the per-period cost above) / events. Peer: every one of
  those events located again by ``scipy.optimize.brentq`` on the closed-form
  solution of its plant region (roots of M s² + (b + b_e) s + k_e, held F_c), from
  the grid point before the event to the end of its period, bracketing a dip by the
  zero of ẋ first; the largest |Δt_e| against semidamp's event times is printed.

Times are the best of repeats for every side. Run from the repository root:
``python -m benchmarks.bench_loops`` (``make bench``).
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq
from scipy.signal import dlsim

import semidamp as sd

from ._common import best_of, per_unit, print_table, sig
from ._compiled import build, law_params

AGREE = 1e-12           # [m] largest allowed |Δx| between a peer and semidamp
T_SAMPLED = 1e-4        # [s] the sampled force-mode case
SETTLED, LONG = 2.0, 12.0
T_SPEED_SHORT, T_SPEED_LONG = 5.0, 45.0
C_PERIODS = 200_000     # periods of one compiled speed-mode run (steady contact)


def zoh_map(M: float, b: float, ke: float, be: float, T: float) -> np.ndarray:
    """Exact ZOH map over T of z = [x, ẋ, u] for M ẍ + (b + b_e) ẋ + k_e x = u (eqs. 1, 2)."""
    A = np.array([[0.0, 1.0, 0.0], [-ke / M, -(b + be) / M, 1.0 / M], [0.0, 0.0, 0.0]])
    return expm(A * T)


def python_zoh(k0: int, n: int, T: float, x: float, v: float, phi: np.ndarray, p: np.ndarray,
               ke: float, be: float, limit: float) -> np.ndarray:
    """Peer (b): periods k0 .. k0+n−1 of the ZOH loop in contact, in Python floats.

    Returns the samples (rows t, x, ẋ, F_c, mode, b_v); stops at a possible crossing.
    """
    c00, c01, c02, c10, c11, c12 = (float(phi[i, j]) for i in (0, 1) for j in (0, 1, 2))
    mc, kp1, kd, kp2, bf, lam, bvmax, fd, _, _, xfd, _ = (float(q) for q in p[:12])
    xd = [float(q) for q in p[12:]]
    rows = []
    add = rows.append
    for k in range(k0, k0 + n):
        t = k * T
        if x >= 0.0:                                       # eqs. (3), (9), x >= 0
            bv = min(lam * abs(x - xfd), bvmax)
            u = fd + kp2 * (fd - (ke * x + be * v)) - (bf + bv) * v
            mode = 1
        else:                                              # eq. (3), x < 0
            pos = sum(c * t ** i for i, c in enumerate(xd))
            vel = sum(i * c * t ** (i - 1) for i, c in enumerate(xd) if i)
            acc = sum(i * (i - 1) * c * t ** (i - 2) for i, c in enumerate(xd) if i > 1)
            u, mode, bv = mc * acc + kp1 * (pos - x) + kd * (vel - v), 0, 0.0
        add((t, x, v, u, mode, bv))
        x1 = c00 * x + c01 * v + c02 * u
        v1 = c10 * x + c11 * v + c12 * u
        if x1 <= 0.0 or x1 > limit or (v < 0.0 < v1 and min(x, x1) <= 2.0 * T * max(-v, v1)):
            break
        x, v = x1, v1
    return np.array(rows, dtype=float)


def dlsim_peer(n: int, T: float, x: float, v: float, phi: np.ndarray, scn) -> np.ndarray:
    """Peer (c): the closed loop in contact as one discrete LTI system, by scipy.signal.dlsim.

    F_c = (1 + k_p2) F_d − k_p2 k_e x − (k_p2 b_e + b_f) ẋ (eq. 3 with λ = 0), so
    s_{k+1} = (Φ_s + Φ_u K) s_k + Φ_u (1 + k_p2) F_d. Returns x at the samples.
    """
    c, e = scn.controller, scn.environment
    if c.lam != 0.0:
        raise ValueError("the dlsim peer needs a linear law in contact (λ = 0)")
    K = np.array([[-c.kp2 * e.stiffness, -(c.kp2 * e.damping + c.bf)]])
    A = phi[:2, :2] + phi[:2, 2:3] @ K
    B = phi[:2, 2:3] * (1.0 + c.kp2) * c.force_desired
    _, y, _ = dlsim((A, B, np.array([[1.0, 0.0]]), np.zeros((1, 1)), T), np.ones(n), x0=np.array([x, v]))
    return y[:, 0]


def sampled_periods(peers) -> tuple[float, list[tuple]]:
    """The per-period rows of the sampled force loop; returns semidamp's cost [s] too."""
    T = T_SAMPLED

    def run(n):
        return sd.simulate(sd.load_scenario("paper-fig4", {"controller.period": T, "sim.duration": n * T}))

    n1, n2 = round(SETTLED / T), round(LONG / T)
    cost, res = per_unit(run, n1, n2, repeat=5)
    if not (res.success and len(res.events) == 1 and res.events[0].t < SETTLED):
        raise RuntimeError(f"expected one touch before {SETTLED} s, got {len(res.events)} events ({res.message})")
    scn = res.scenario
    n = n2 - n1
    i0 = int(np.flatnonzero(res.t == n1 * T)[0])
    x0, v0, ours = float(res.x[i0]), float(res.xdot[i0]), res.x[i0:i0 + n]
    e, pl = scn.environment, scn.plant
    phi = zoh_map(pl.mass, pl.friction, e.stiffness, e.damping, T)
    p = law_params(scn)
    case = f"paper-fig4, T = {T:g} s, {SETTLED:g}→{LONG:g} s in contact ({n} periods)"
    peer_runs = [("Python floats, same recursion", 3,
                  lambda: python_zoh(n1, n, T, x0, v0, phi, p, e.stiffness, e.damping,
                                     scn.sim.divergence_limit)[:, 1]),
                 ("scipy.signal.dlsim, closed loop (no crossing test)", 3,
                  lambda: dlsim_peer(n, T, x0, v0, phi, scn))]
    if peers is not None:
        peer_runs.insert(0, ("C exact ZOH recursion (gcc -O2, ctypes)", 20,
                             lambda: peers.zoh_force(n1, n, T, scn.sim.divergence_limit, x0, v0, phi, p,
                                                     True)[3][:, 1]))
    rows = []
    for name, repeat, fn in peer_runs:
        t_peer, xs = best_of(fn, repeat)
        rows.append(("sampled force mode, per period", case, cost, name, t_peer / n, agreement(xs, ours)))
    return cost, rows


def agreement(peer_x: np.ndarray, ours: np.ndarray) -> str:
    """'max |Δx| …' of a peer's samples against semidamp's; raises when they disagree."""
    if len(peer_x) != len(ours):
        raise RuntimeError(f"peer stopped after {len(peer_x)} of {len(ours)} periods")
    dx = float(np.max(np.abs(peer_x - ours)))
    if not dx <= AGREE:
        raise RuntimeError(f"peer disagrees with semidamp: max |Δx| = {dx:.3g} m")
    return "identical samples" if dx == 0.0 else f"max |Δx| {dx:.0e} m"


def speed_periods(peers) -> list[tuple]:
    """The per-period rows of the speed-mode loop."""
    rows = []
    for label, ov in (("LS learner (as shipped)", {}), ("known environment", {"estimator.method": "none"})):
        scn = sd.load_scenario("ur10-balloon-semiactive", ov)
        T, act = scn.controller.period, scn.actuator
        if act.lag or math.isfinite(act.accel_limit) or act.delay:
            raise RuntimeError("the compiled speed-mode peer assumes an ideal actuator")

        def run(n, ov=ov):
            return sd.simulate(sd.load_scenario("ur10-balloon-semiactive", {**ov, "sim.duration": n * T}))

        n1, n2 = round(T_SPEED_SHORT / T), round(T_SPEED_LONG / T)
        cost, res = per_unit(run, n1, n2, repeat=5)
        case = f"ur10-balloon-semiactive, {label}, {T_SPEED_SHORT:g}→{T_SPEED_LONG:g} s ({n2 - n1} periods)"
        if peers is None:
            rows.append(("speed mode, per period", case, cost, "(no C compiler)", math.nan, ""))
            continue
        est = scn.estimator
        learner = None if est.method == "none" else (est.k0, est.b0, est.p0_k, est.p0_b, est.k_min)
        if learner is not None and (est.method != "ls" or est.period != T):
            raise RuntimeError("the compiled speed-mode peer has the LS learner at every period only")
        p, limit = law_params(scn), scn.sim.divergence_limit

        def peer(n, learner=learner, p=p, T=T, limit=limit, max_events=scn.sim.max_events):
            return peers.speed_loop(n, T, n * T, limit, scn.initial.position, scn.initial.velocity, p,
                                    learner, max_events)
        check = peer(n2)
        dx = max(abs(check["x"] - res.x[-1]), abs(check["xdot"] - res.xdot[-1]) * T)
        dk = abs(check["k"] - res.est_k[-1]) if learner is not None else 0.0
        if not (dx <= AGREE and dk <= 1e-9 * scn.environment.stiffness and len(check["events"]) == len(res.events)):
            raise RuntimeError(f"compiled speed-mode peer disagrees: |Δx| {dx:.3g} m, |Δk̂| {dk:.3g} N/m, "
                               f"{len(check['events'])} vs {len(res.events)} events")
        note = f"final |Δx|, T|Δẋ| {dx:.0e} m" + (f", |Δk̂| {dk:.0e} N/m" if learner is not None else "")
        t_peer, _ = best_of(lambda: peer(C_PERIODS), 10)
        rows.append(("speed mode, per period", case, cost, "C recursion of section 5.2 (gcc -O2)",
                     t_peer / C_PERIODS, note))
    return rows


class ClosedForm:
    """Exact x(τ), ẋ(τ) of M ẍ + c ẋ + k x = u (held u): one plant region of eqs. (1), (2).

    Free motion without friction (k = c = 0) is a parabola; in contact (k > 0) the
    solution is u/k plus modes e^{r τ} at the roots r of M s² + c s + k (distinct).
    """

    def __init__(self, M: float, c: float, k: float) -> None:
        self.M, self.k = M, k
        if k == 0.0 and c == 0.0:
            self.roots = None
        elif k > 0.0 and c * c != 4.0 * M * k:
            d = cmath.sqrt(c * c - 4.0 * M * k)
            self.roots = ((-c + d) / (2.0 * M), (-c - d) / (2.0 * M))
        else:
            raise NotImplementedError(f"region M={M}, c={c}, k={k}")

    def state(self, tau: float, x0: float, v0: float, u: float) -> tuple[float, float]:
        """x, ẋ at τ after (x0, v0)."""
        if self.roots is None:
            a = u / self.M
            return x0 + v0 * tau + 0.5 * a * tau * tau, v0 + a * tau
        r1, r2 = self.roots
        xe = u / self.k
        y0 = x0 - xe
        a1, a2 = (v0 - r2 * y0) / (r1 - r2), (r1 * y0 - v0) / (r1 - r2)
        e1, e2 = cmath.exp(r1 * tau), cmath.exp(r2 * tau)
        return xe + (a1 * e1 + a2 * e2).real, (r1 * a1 * e1 + r2 * a2 * e2).real

    def first_crossing(self, side: float, x0: float, v0: float, u: float, dt: float) -> float | None:
        """First τ in (0, dt] where ``side``·x reaches 0 (``side`` = +1 in contact, −1
        out), by brentq; a dip is bracketed by the zero of ẋ first (at most one extremum
        per period, as here where T is far below the oscillation period)."""
        def gx(tau):
            return side * self.state(tau, x0, v0, u)[0]

        def gv(tau):
            return self.state(tau, x0, v0, u)[1]
        knots = [0.0, dt]
        if v0 * gv(dt) < 0.0:
            knots.insert(1, brentq(gv, 0.0, dt, xtol=1e-15))
        for a, b in zip(knots, knots[1:]):
            if gx(a) > 0.0 >= gx(b):
                return brentq(gx, a, b, xtol=1e-15)
        return None


def event_brackets(res, T: float) -> list[tuple]:
    """For every event: the grid point before it in its segment, the region and the
    period end (ClosedForm key, side, t_a, x_a, ẋ_a, held F_c, dt, semidamp's t_e)."""
    out = []
    for seg, ev in zip(res.segments, res.events):
        j = int(np.searchsorted(seg.t, ev.t, side="left")) - 1
        if j < 0:
            continue
        ta = float(seg.t[j])
        t_end = (math.floor(ta / T + 1e-9) + 1) * T
        x, v, u = (float(q) for q in seg.z[j, :3])
        out.append(((seg.ke, seg.be), 1.0 if seg.contact else -1.0, ta, x, v, u, t_end - ta, ev.t))
    return out


def sampled_events(per_period: float) -> list[tuple]:
    """The per-event row of the sampled force loop."""
    scn = sd.load_scenario("paper-fig4", {"controller.period": 1e-3})
    T = scn.controller.period
    t_run, res = best_of(lambda: sd.simulate(scn), 3)
    n_ev, n_per = len(res.events), math.ceil(scn.sim.duration / T - 1e-9)
    cost = (t_run - n_per * per_period) / n_ev
    br = event_brackets(res, T)
    pl = scn.plant
    forms = {key: ClosedForm(pl.mass, pl.friction + key[1], key[0]) for key in {b[0] for b in br}}

    def peer():
        return [forms[key].first_crossing(side, x, v, u, dt) for key, side, ta, x, v, u, dt, _ in br]
    t_peer, taus = best_of(peer, 5)
    missed = sum(tau is None for tau in taus)
    dt = max(abs(b[2] + tau - b[7]) for b, tau in zip(br, taus) if tau is not None)
    note = f"max |Δt_e| {dt:.0e} s over {len(br) - missed} of {n_ev} events"
    case = f"paper-fig4, T = {T:g} s, {scn.sim.duration:g} s: {n_ev} events, {n_per} periods"
    return [("sampled force mode, per event", case, cost, "scipy brentq on the closed-form 2×2 solution",
             t_peer / len(br), note)]


GOALS = {"sampled force mode, per period": 1e-6, "speed mode, per period": 5e-6,
         "sampled force mode, per event": 50e-6}


def main() -> None:
    print("semidamp loop benchmark: µs per period / per event (best of repeats, same machine, same run)\n")
    peers = build()
    if peers is None:
        print("(no C compiler found: the compiled peers are skipped)\n")
    per_period, rows = sampled_periods(peers)
    rows += speed_periods(peers)
    rows += sampled_events(per_period)
    table = []
    for loop, case, ours, peer, theirs, note in rows:
        goal = GOALS[loop]
        table.append((loop, case, sig(ours * 1e6), f"≤ {goal * 1e6:g} ({'met' if ours <= goal else 'not met'})",
                      peer, sig(theirs * 1e6), sig(ours / theirs) + "×", note))
    print_table(("loop", "case", "semidamp [µs]", "goal [µs]", "peer", "peer [µs]", "semidamp / peer",
                 "peer agreement"), table)


if __name__ == "__main__":
    main()
