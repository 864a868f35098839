"""Benchmark: ``contact_metrics`` against ``simulate`` of the same run, measured in the same run.

The peer of each row is the simulation that produced the result: issue 8 asks that
the metrics cost at most 2× the ``simulate`` time of the same run. Cases: continuous
``paper-fig4`` (one event), the bouncing sampled ``paper-fig4`` at T = 1e-3 s
(hundreds of events) and the speed-mode ``ur10-balloon-semiactive``. Times are the
best of repeats for both sides.

Run from the repository root: ``python -m benchmarks.bench_metrics`` (``make bench``).
"""

from __future__ import annotations

import semidamp as sd

from ._common import best_of, print_table, sig

GOAL = 2.0
CASES = (("paper-fig4", {}, 5), ("paper-fig4", {"controller.period": 1e-3}, 2),
         ("ur10-balloon-semiactive", {}, 3))


def main() -> None:
    print("semidamp metrics benchmark: contact_metrics vs simulate of the same run (best of repeats)\n")
    rows = []
    for name, ov, repeat in CASES:
        scn = sd.load_scenario(name, ov)
        t_sim, res = best_of(lambda: sd.simulate(scn), repeat)
        t_met, _ = best_of(lambda: sd.contact_metrics(res), repeat)
        case = name + "".join(f", {k.split('.')[-1]} = {v:g}" for k, v in ov.items())
        ratio = t_met / t_sim
        rows.append((case, len(res.events), sig(t_met * 1e3), sig(t_sim * 1e3), sig(ratio) + "×",
                     f"≤ {GOAL:g}× ({'met' if ratio <= GOAL else 'not met'})"))
    print_table(("case", "events", "contact_metrics [ms]", "simulate [ms] (peer)", "metrics / simulate", "goal"),
                rows)


if __name__ == "__main__":
    main()
