"""Benchmark: one dense evaluation of a plant region, closed form against scipy's expm.

Each row is one regime of the held-input plant M ẍ + c ẋ + k x = u at a step of the
size event location asks for inside a sub-step (ρ dt = 0.1, the sub-steps of the
sampled loop have ρ h <= 0.25; the free cases use dt = 1 ms). semidamp's
:meth:`~semidamp.sim.propagate.HeldInput2.evaluate` returns (x, ẋ, ẍ) after dt; the
peer is what the sampled loop's general path does today for the same answer:
``z = scipy.linalg.expm(A * dt) @ [x, v, u]`` on the 3×3 augmented matrix, then
ẍ = A[1] @ z. Both get the same plain floats; the two answers must agree (the check
fails above 1e-13 relative to |x| + dt |ẋ| + dt² |ẍ|).

Times are the best of repeats of a timed loop over many calls, per call. Run from
the repository root: ``python -m benchmarks.bench_propagate``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from semidamp.sim.propagate import HeldInput2

from ._common import best_of, print_table, sig

GOAL = 2e-6              # [s] an evaluate, the target of the redesign
AGREE = 1e-13            # relative agreement with expm demanded
CALLS, REPEAT = 20000, 5
STATE = (1e-3, -0.05, 2.0)     # x [m], ẋ [m/s], u [N]


def _zeta(M, zeta, k):
    return M, 2.0 * zeta * math.sqrt(k * M), k


REGIMES = {
    "underdamped ζ = 0.1": _zeta(1.0, 0.1, 1e4),
    "paper fig. 5 contact, ζ = 1.005": _zeta(10.0, 1.005, 5e3),
    "critical ζ = 1": _zeta(1.0, 1.0, 1e4),
    "overdamped ζ = 3": _zeta(1.0, 3.0, 1e4),
    "tiny k (1e-6 N/m, M = 10 kg)": (10.0, 0.5, 1e-6),
    "large k (1e12 N/m)": _zeta(1.0, 0.3, 1e12),
    "free, friction": (2.0, 3.0, 0.0),
    "free, no friction": (2.0, 0.0, 0.0),
}


def _peer(A, dt, x, v, u):
    z = expm(A * dt) @ np.array([x, v, u])
    return float(z[0]), float(z[1]), float(A[1] @ z)


def main() -> None:
    print(f"one dense evaluation (x, ẋ, ẍ after dt) of a plant region, best of {REPEAT} × {CALLS} calls\n")
    rows = []
    for name, (M, c, k) in REGIMES.items():
        p = HeldInput2(M, c, k)
        dt = 0.1 / p.rho if p.rho > 0.0 else 1e-3
        if name.startswith("tiny"):
            dt = 0.5                    # ρ = 0.05/s: the step of a fast sampled loop
        A = np.array([[0.0, 1.0, 0.0], [-k / M, -c / M, 1.0 / M], [0.0, 0.0, 0.0]])
        ours = p.evaluate(*STATE, dt)
        theirs = _peer(A, dt, *STATE)
        unit = abs(theirs[0]) + dt * abs(theirs[1]) + dt * dt * abs(theirs[2])
        diff = max(abs(ours[0] - theirs[0]), dt * abs(ours[1] - theirs[1]), dt * dt * abs(ours[2] - theirs[2])) / unit
        if diff > AGREE:
            raise RuntimeError(f"{name}: closed form and expm differ by {diff:.1e}")
        ev = p.evaluate
        t_ours, _ = best_of(lambda: [ev(*STATE, dt) for _ in range(CALLS)], REPEAT)
        t_peer, _ = best_of(lambda: [_peer(A, dt, *STATE) for _ in range(CALLS // 20)], REPEAT)
        t_ours, t_peer = t_ours / CALLS, t_peer / (CALLS // 20)
        met = "met" if t_ours <= GOAL else "not met"
        rows.append((name, sig(p.rho * dt), sig(t_ours * 1e6), f"≤ {GOAL * 1e6:g} ({met})", sig(t_peer * 1e6),
                     sig(t_ours / t_peer, 2) + "×", f"{diff:.0e}"))
    print_table(("regime", "ρ dt", "evaluate [µs]", "goal [µs]", "expm peer [µs]", "semidamp / peer",
                 "rel. diff"), rows)


if __name__ == "__main__":
    main()
