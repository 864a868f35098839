"""An independent reference for the hybrid system, written directly from the paper's
equations with ``scipy.integrate.solve_ivp`` and terminal events.

It shares no code with semidamp's simulator (only the scenario parameters), so the
tests (``tests/test_sim.py``) use it as an oracle and the benchmarks
(``benchmarks/bench_simulate.py``) as the peer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar


@dataclass
class RefRun:
    pieces: list            # (t0, t1, dense solution, in_contact)
    events: list            # (t, "contact" | "release")
    fd: float
    ke: float
    be: float

    def force(self, t: float) -> float:
        for t0, t1, sol, contact in self.pieces:
            if t0 <= t <= t1:
                x, v = sol(t)
                return self.ke * x + self.be * v if contact else 0.0
        raise ValueError(t)

    def peak_force(self) -> float:
        best = 0.0
        for t0, t1, sol, contact in self.pieces:
            if not contact or t1 <= t0:
                continue
            ts = np.linspace(t0, t1, 20001)
            xs, vs = sol(ts)
            f = self.ke * xs + self.be * vs
            i = int(np.argmax(f))
            lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
            r = minimize_scalar(lambda t: -(self.ke * sol(t)[0] + self.be * sol(t)[1]), bounds=(lo, hi),
                                method="bounded", options={"xatol": 1e-14})
            best = max(best, f[i], -r.fun)
        return float(best)

    def settled_at(self, band_frac: float = 0.02) -> float | None:
        band = band_frac * self.fd
        t_last = None
        for t0, t1, sol, contact in self.pieces:
            ts = np.linspace(t0, t1, 200001 if contact else 2001)
            if contact:
                xs, vs = sol(ts)
                f = self.ke * xs + self.be * vs
            else:
                f = np.zeros_like(ts)
            out = np.flatnonzero(np.abs(f - self.fd) > band)
            if out.size:
                j = out[-1]
                if j + 1 < len(ts) and contact:
                    sgn = np.sign(f[j] - self.fd)
                    t_last = brentq(lambda t: sgn * (self.ke * sol(t)[0] + self.be * sol(t)[1] - self.fd) - band,
                                    ts[j], ts[j + 1], xtol=1e-15)
                else:
                    t_last = ts[j]
        return t_last


def reference_run(scn, *, method: str = "DOP853", rtol: float = 1e-12, atol: float = 1e-15) -> RefRun:
    """Continuous-time hybrid loop of eqs. (1)–(3), (9) with solve_ivp and terminal events."""
    M, b = scn.plant.mass, scn.plant.friction
    ke, be, uni = scn.environment.stiffness, scn.environment.damping, scn.environment.unilateral
    c = scn.controller
    Mc, kp1, kd, kp2, bf, lam, bvmax, fd = c.mass, c.kp1, c.kd, c.kp2, c.bf, c.lam, c.bv_max, c.force_desired
    xfd = fd / ke
    coeffs = np.asarray(scn.trajectory.polynomial(), dtype=float)
    p = np.polynomial.Polynomial(coeffs)
    dp, ddp = p.deriv(1), p.deriv(2)

    def rhs(t, y, contact):
        x, v = y
        if contact:
            F = ke * x + be * v
            if uni:
                F = max(F, 0.0)
            bv = min(lam * abs(x - xfd), bvmax)
            Fc = fd + kp2 * (fd - F) - (bf + bv) * v          # eq. (9)
        else:
            F = 0.0
            Fc = Mc * ddp(t) + kp1 * (p(t) - x) + kd * (dp(t) - v)  # eq. (3)
        return [v, (Fc - b * v - F) / M]                       # eq. (1)

    def surface(t, y, contact):
        return y[0]
    surface.terminal = True

    t, y = 0.0, np.array([scn.initial.position, scn.initial.velocity])
    contact = y[0] > 0
    pieces, events = [], []
    T = scn.sim.duration
    while t < T:
        surface.direction = -1 if contact else 1
        sol = solve_ivp(rhs, (t, T), y, method=method, rtol=rtol, atol=atol, args=(contact,),
                        events=surface, dense_output=True)
        if sol.t_events[0].size and sol.t_events[0][0] > t:
            te = float(sol.t_events[0][0])
            pieces.append((t, te, sol.sol, contact))
            y = sol.sol(te)
            y[0] = 0.0
            contact = not contact
            events.append((te, "contact" if contact else "release"))
            t = te
        else:
            pieces.append((t, float(sol.t[-1]), sol.sol, contact))
            break
    return RefRun(pieces, events, fd, ke, be)
