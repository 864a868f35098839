"""Benchmark: ``contact_metrics`` against ``simulate`` of the same run, in one process.

For each run it times ``simulate`` and ``contact_metrics`` on its result (best of
interleaved repeats, so both see the same machine load) and prints the ratio
metrics / simulate; the goal of issue 8 is at most 2. The runs: continuous
``paper-fig4`` and ``paper-fig8``, and two with many contact events — ``paper-fig4``
with b_e = 0 for 10 s (an undamped surface: it bounces) and ``paper-fig4`` sampled at
T = 1 ms (predicted unstable: it chatters off the surface). It also times metrics on
the CSV that ``simulate --log`` writes (read and computed on the samples).

Run from the repository root: ``python -m benchmarks.bench_metrics``.
"""

from __future__ import annotations

import os

# tiny matrices: BLAS threads only contend; set before NumPy loads
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import semidamp as sd  # noqa: E402
from semidamp.results import as_log  # noqa: E402

RUNS = (
    ("paper-fig4 (continuous)", "paper-fig4", {}),
    ("paper-fig8 (continuous, λ > 0)", "paper-fig8", {}),
    ("paper-fig4, b_e = 0, 10 s (bounces)", "paper-fig4", {"environment.damping": 0.0, "sim.duration": 10.0}),
    ("paper-fig4, T = 1 ms (chatters)", "paper-fig4", {"controller.period": 1e-3}),
)


def best_of(fns, repeat: int) -> list[float]:
    """Best time [s] of each function over ``repeat`` interleaved rounds."""
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def main() -> None:
    print("contact_metrics vs simulate (best of interleaved repeats, same run, same process)\n")
    head = ("run", "events", "simulate [ms]", "metrics [ms]", "metrics / simulate", "CSV metrics [ms]")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        for label, name, overrides in RUNS:
            scn = sd.load_scenario(name, overrides)
            res = sd.simulate(scn)
            path = Path(tmp) / "run.csv"
            as_log(res).to_csv(path)
            repeat = 15 if len(res.t) < 10_000 else 5
            t_sim, t_met, t_csv = best_of([lambda: sd.simulate(scn), lambda: sd.contact_metrics(res),
                                           lambda: sd.contact_metrics(path, force_desired=res.force_desired)],
                                          repeat)
            print(f"| {label} | {len(res.contact_events)} | {t_sim * 1e3:.2f} | {t_met * 1e3:.2f} | "
                  f"{t_met / t_sim:.2f}x | {t_csv * 1e3:.2f} |")
    print("\ngoal (issue 8): metrics / simulate <= 2 on every run.")


if __name__ == "__main__":
    main()
