"""Benchmark: the compiled speed-mode loop against simulate + contact_metrics, in the same run.

Periods per second on one core of :func:`semidamp.batch.speed.run_speed_batch` (the
speed-mode loop of section 5.2 with event location and every metric on the fly) and of
the scalar path (:func:`semidamp.simulate` + :func:`semidamp.contact_metrics`) on the
same scenarios, their ratio, and the largest relative difference of any figure over the
runs the kernel keeps (the ones it flags go to the scalar path in :func:`semidamp.batch.run`):

- the seeded scenarios of ``tests/test_batch_speed.py`` (lag, delay, acceleration
  limit, saturation and anti-windup on and off);
- the realistic UR10 actuator of the ``ur10-*-real`` scenarios on every run (8 ms lag,
  one period of delay, 0.25 m/s² acceleration limit), ideal sensors, k_e, b_e, b_f and
  λ random: the goal's case, the speed-mode loop with lag and acceleration limit;
- the ``ur10-plate-semiactive`` and ``ur10-balloon-semiactive`` scenarios themselves (the
  ideal follower, lag 0, with the LS learner of section 4), k_e, b_e and λ random: issue
  11's example sweep;
- the ``ur10-*-real`` scenarios with their sensor model (noise, a low-pass on F) and
  variants (``tests/test_batch_speed.py``'s sensed set).

Run from the repository root: ``python -m benchmarks.bench_batch_speed`` (``make bench``).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from ._common import best_of, print_table, sig

N_RANDOM = 1000        # scenarios of the test set, timed on both paths
N_REAL = 1000          # scenarios with the realistic actuator, timed on both paths
N_FOLLOW = 1000        # ur10-*-semiactive variants (the ideal follower), timed on both paths
N_SENSE = 1000         # ur10-*-real variants with their sensor model, timed on both paths


def real_scenarios(n: int, seed: int = 3):
    """n ur10-*-real variants (the realistic actuator), known environment, ideal sensors."""
    import semidamp as sd
    sys.path.insert(0, "tests")
    from test_batch_speed import _IDEAL
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        plate = rng.random() < 0.5
        o = dict(_IDEAL)
        o["environment.stiffness"] = float(np.exp(rng.uniform(np.log(3e4), np.log(3e5)) if plate
                                                  else rng.uniform(np.log(1e3), np.log(4e3))))
        o["environment.damping"] = float(rng.uniform(0, 40) if plate else rng.uniform(0, 3))
        o["controller.bf"] = float(rng.uniform(100, 2000) if plate else rng.uniform(20, 600))
        o["controller.lam"] = float(rng.choice([0.0, np.exp(rng.uniform(np.log(1e4), np.log(1e6)))]))
        out.append(sd.load_scenario("ur10-plate-semiactive-real" if plate else "ur10-balloon-semiactive-real", o))
    return out


def follower_scenarios(n: int, seed: int = 5):
    """n variants of ur10-plate-semiactive and ur10-balloon-semiactive as they are (ideal
    follower, LS learner), k_e, b_e and λ random over the ranges of issue 11's sweep."""
    import semidamp as sd
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        plate = rng.random() < 0.5
        o = {"environment.stiffness": float(np.exp(rng.uniform(np.log(1e3), np.log(3e5)) if plate
                                                   else rng.uniform(np.log(1e3), np.log(4e3)))),
             "environment.damping": float(rng.uniform(0, 40)),
             "controller.lam": float(np.exp(rng.uniform(np.log(1e4), np.log(1e7))))}
        out.append(sd.load_scenario("ur10-plate-semiactive" if plate else "ur10-balloon-semiactive", o))
    return out


def _periods(scns) -> int:
    return sum(math.ceil(s.sim.duration / s.controller.period - 1e-9) for s in scns)


def compare(label: str, scns) -> list[tuple]:
    """Rows of the table for one set: the kernel and the scalar path on the same scenarios."""
    import semidamp as sd
    from semidamp.analysis.metrics import METRIC_KEYS
    from semidamp.batch.accum import N_OUT
    from semidamp.batch.sensing import noise_table
    from semidamp.batch.speed import parameters, run_speed_batch
    P = np.stack([parameters(s) for s in scns])
    OUT, ST = np.empty((len(P), N_OUT)), np.empty((len(P), 5))
    Z, index = noise_table(scns, np.ceil(P[:, 10] / P[:, 9] - 1e-9))
    run_speed_batch(P[:2], OUT[:2], ST[:2], Z, index[:2])             # compile (or load the cache)
    t_kernel, _ = best_of(lambda: run_speed_batch(P, OUT, ST, Z, index), 3)
    t0 = time.perf_counter()
    refs = [sd.contact_metrics(sd.simulate(s)) for s in scns]
    t_scalar = time.perf_counter() - t0
    worst, flagged = 0.0, int(np.count_nonzero(ST[:, 4]))
    for row, st, ref in zip(OUT, ST, refs):
        if st[4]:
            continue
        for j, k in enumerate(METRIC_KEYS):
            if ref[k] not in (None, 0) and not isinstance(ref[k], bool):
                worst = max(worst, abs(row[j] - ref[k]) / abs(ref[k]))
    n = _periods(scns)
    k_rate, s_rate = n / t_kernel, n / t_scalar
    return [(f"kernel, {label}", f"{len(scns)} scenarios, {n:.3g} periods", sig(t_kernel, 3) + " s",
             f"{k_rate:.3g}", "≥ 5e7", f"{k_rate / s_rate:.0f}×", f"{worst:.1e} ({flagged} flagged)"),
            (f"simulate + contact_metrics, {label}", "same", sig(t_scalar, 3) + " s", f"{s_rate:.3g}", "", "1×", "")]


def main() -> None:
    sys.path.insert(0, "tests")
    from test_batch_speed import random_scenarios, sensed_scenarios
    print("### compiled speed-mode loop against the scalar path (one core)\n")
    rows = (compare("test set", random_scenarios(N_RANDOM)) + compare("UR10 lag + accel. limit", real_scenarios(N_REAL))
            + compare("ur10-*-semiactive (ideal follower)", follower_scenarios(N_FOLLOW))
            + compare("ur10-*-real with sensors", sensed_scenarios(N_SENSE)))
    print_table(("path", "work", "time", "periods/s", "goal", "ratio", "largest rel. difference"), rows)


if __name__ == "__main__":
    main()
