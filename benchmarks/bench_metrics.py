"""Benchmark: ``contact_metrics`` against ``simulate`` of the same run, in one process.

For each run it times ``simulate`` and ``contact_metrics`` on its result (best of
interleaved repeats, so both see the same machine load) and prints the ratio
metrics / simulate; the goal of issue 8 is at most 2. The runs: continuous
``paper-fig4`` and ``paper-fig8``, two with many contact events — ``paper-fig4`` with
b_e = 0 for 10 s (an undamped surface: it bounces) and ``paper-fig4`` sampled at
T = 1 ms (predicted unstable: it chatters off the surface) — and the speed-mode
``ur10-balloon-semiactive``. It also times metrics on the CSV that ``simulate --log``
writes (read and computed on the samples).

Run from the repository root: ``python -m benchmarks.bench_metrics`` (``make bench``).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import semidamp as sd
from semidamp.results import as_log

from ._common import print_table, sig

GOAL = 2.0
RUNS = (
    ("paper-fig4 (continuous)", "paper-fig4", {}),
    ("paper-fig8 (continuous, λ > 0)", "paper-fig8", {}),
    ("paper-fig4, b_e = 0, 10 s (bounces)", "paper-fig4", {"environment.damping": 0.0, "sim.duration": 10.0}),
    ("paper-fig4, T = 1 ms (chatters)", "paper-fig4", {"controller.period": 1e-3}),
    ("ur10-balloon-semiactive (speed mode)", "ur10-balloon-semiactive", {}),
)


def interleaved(fns, repeat: int) -> list[float]:
    """Best time [s] of each function over ``repeat`` interleaved rounds."""
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def main() -> None:
    """Print the table."""
    print("semidamp metrics benchmark: contact_metrics vs simulate of the same run "
          "(best of interleaved repeats)\n")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, name, overrides in RUNS:
            scn = sd.load_scenario(name, overrides)
            res = sd.simulate(scn)
            path = Path(tmp) / "run.csv"
            as_log(res).to_csv(path)
            repeat = 15 if len(res.t) < 10_000 else 5
            t_sim, t_met, t_csv = interleaved([lambda: sd.simulate(scn), lambda: sd.contact_metrics(res),
                                               lambda: sd.contact_metrics(path, force_desired=res.force_desired)],
                                              repeat)
            ratio = t_met / t_sim
            rows.append((label, len(res.contact_events), sig(t_met * 1e3), sig(t_sim * 1e3), sig(ratio) + "×",
                         f"≤ {GOAL:g}× ({'met' if ratio <= GOAL else 'not met'})", sig(t_csv * 1e3)))
    print_table(("run", "events", "contact_metrics [ms]", "simulate [ms] (peer)", "metrics / simulate", "goal",
                 "metrics on its CSV [ms]"), rows)


if __name__ == "__main__":
    main()
