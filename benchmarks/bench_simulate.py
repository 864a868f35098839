"""Benchmark: semidamp's simulator against scipy's solve_ivp, measured in the same run.

Continuous control (``paper-fig5``, ``paper-fig8``): the peer is solve_ivp RK45 with
rtol = 1e-9, atol = 1e-12 and terminal contact/release events (restarting at each);
accuracy is the error in peak force and settling instant against solve_ivp DOP853 at
rtol = 1e-12, atol = 1e-15. Sampled control (``paper-fig4`` with T = 5e-4 s, 1.5 s):
the peer integrates the same zero-order-hold loop with solve_ivp, one call per period
(DOP853, rtol = 1e-12, with the contact event located and the period restarted).

Run from the repository root: ``python -m benchmarks.bench_simulate`` (``make bench``).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

import semidamp as sd
from reference.ivp import reference_run

from ._common import best_of, print_table


def zoh_peer(scn):
    """The sampled loop with solve_ivp, one call per period (plus a restart at contact)."""
    M, ke, be = scn.plant.mass, scn.environment.stiffness, scn.environment.damping
    c = scn.controller
    T, n = c.period, int(round(scn.sim.duration / c.period))
    y, contact = np.array([scn.initial.position, scn.initial.velocity]), False

    def rhs(t, s, u, contact):
        F = ke * s[0] + be * s[1] if contact else 0.0
        return [s[1], (u - F) / M]

    def surface(t, s, u, contact):
        return s[0]
    surface.terminal = True
    for k in range(n):
        t = k * T
        x, v = y
        F = ke * x + be * v if contact else 0.0
        if x < 0:                                                  # eq. (3)
            u = c.mass * 2.0 + c.kp1 * (t * t - 1 - x) + c.kd * (2 * t - v)
        else:
            u = c.force_desired + c.kp2 * (c.force_desired - F) - c.bf * v
        t_a = t
        while True:
            surface.direction = -1 if contact else 1
            sol = solve_ivp(rhs, (t_a, t + T), y, method="DOP853", rtol=1e-12, atol=1e-15,
                            args=(u, contact), events=surface)
            y = sol.y[:, -1]
            if sol.t_events[0].size and sol.t_events[0][0] > t_a and sol.t[-1] < t + T:
                t_a, contact = float(sol.t_events[0][0]), not contact
                y[0] = 0.0
                continue
            break
    return y


def main() -> None:
    rows = []
    print("semidamp simulate benchmark (best of repeats for both sides, same machine, same run)\n")
    for name in ("paper-fig5", "paper-fig8"):
        scn = sd.load_scenario(name)
        t_ours, res = best_of(lambda: sd.simulate(scn), 15)
        t_peer, peer = best_of(lambda: reference_run(scn, method="RK45", rtol=1e-9, atol=1e-12), 5)
        ref = reference_run(scn, method="DOP853", rtol=1e-12, atol=1e-15)
        m = sd.contact_metrics(res)
        pk_ref, st_ref = ref.peak_force(), ref.settled_at()
        err_ours = (abs(m["peak_force_N"] - pk_ref), abs(m["settled_at_s"] - st_ref))
        err_peer = (abs(peer.peak_force() - pk_ref), abs(peer.settled_at() - st_ref))
        rows.append((f"{name} (continuous)", "solve_ivp RK45 rtol 1e-9 + events", t_ours, t_peer,
                     f"peak {err_ours[0]:.1e} N, settle {err_ours[1]:.1e} s",
                     f"peak {err_peer[0]:.1e} N, settle {err_peer[1]:.1e} s"))
    scn = sd.load_scenario("paper-fig4", {"controller.period": 5e-4})
    t_ours, res = best_of(lambda: sd.simulate(scn), 15)
    t_peer, y_peer = best_of(lambda: zoh_peer(scn), 3)
    dx = abs(res.x[-1] - y_peer[0])
    rows.append(("paper-fig4, T = 5e-4 s (sampled)", "solve_ivp DOP853 per period", t_ours, t_peer,
                 "exact ZOH (expm)", f"final |Δx| vs ours {dx:.1e} m"))

    head = ("case", "peer", "semidamp [ms]", "peer [ms]", "speed-up", "semidamp accuracy", "peer accuracy")
    print_table(head, [(case, peer, f"{a * 1e3:.1f}", f"{b * 1e3:.1f}", f"{b / a:.0f}x", ea, eb)
                       for case, peer, a, b, ea, eb in rows])
    print("\ntargets: >= 50x on paper-fig5 (continuous) and on the sampled paper-fig4; fig8 reported.")


if __name__ == "__main__":
    main()
