"""Benchmark: ``contact_metrics`` on runs with many DOP853 regions, batched against segment by segment.

A continuous run whose law has state-dependent damping has one ODE (DOP853) segment
per contact region. The new path refines them all together
(:class:`~semidamp.analysis.odebatch.OdeBatch`, dense output through
:class:`~semidamp.sim.dop853.Dop853Table`); the peer is the segment-by-segment path
it replaces, kept callable (``DenseRefiner.batch = False`` and
``Segment.tabled = False``: scipy's ``OdeSolution`` and ``minimize_scalar`` per
segment). Both run on the same result in the same process, interleaved, best of
repeats (one of the peer on the slow case: ~30 s); the table also says whether every metric is bit for bit the same.

The runs: ``bench-control``'s slow continuous case (slow-approach, k_e = 1e6,
b_e = 0, v_c = 0.3: about 2,400 regions; its simulation alone takes ~20 s), the
ordinary ``paper-fig4`` (no DOP853 region: the ratio shows the overhead is nil),
``paper-fig8`` and ``paper-fig8-learning``.

Run from the repository root: ``python -m benchmarks.bench_metrics_dense``.
"""

from __future__ import annotations

import math

import semidamp as sd
from semidamp.analysis.dense import DenseRefiner
from semidamp.sim.result import Segment

from ._common import print_table, sig

SLOW = ("continuous/1e+06/0/0.3/known", "slow-approach")


#: The slow-approach values the tuner chose for the continuous class in the bench run of
#: 2026-12-19 (docs/bench/continuous at 496e23b), pinned here so the case stays the same
#: when those docs are regenerated.
SLOW_PARAMS = {
    "controller.bf": 15.21586909003721,
    "controller.bv_max": 3751.0518494247494,
    "controller.kp2": 68.70702604229797,
    "controller.lam": 38339.63972370677,
    "slow_approach.distance": 0.025732806232246844,
    "slow_approach.speed": 0.039741767187562574,
}


def slow_scenario():
    """The slow continuous bench case (:data:`SLOW`) with :data:`SLOW_PARAMS`."""
    from semidamp.bench.cases import case_scenario, make_cases
    case = next(c for c in make_cases(loops=["continuous"]) if c.id == SLOW[0])
    return case_scenario(case, SLOW[1], SLOW_PARAMS)


def metrics(res, batched: bool) -> dict:
    """``contact_metrics(res)`` on the new path (True) or the segment-by-segment one."""
    DenseRefiner.batch = Segment.tabled = batched
    try:
        return sd.contact_metrics(res)
    finally:
        DenseRefiner.batch = Segment.tabled = True


def same(a: dict, b: dict) -> bool:
    """Every metric bit for bit equal (NaN equal to NaN)."""
    def eq(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
    return a.keys() == b.keys() and all(eq(a[k], b[k]) for k in a)


def main() -> None:
    """Print the table."""
    import time
    print("semidamp dense-metrics benchmark: contact_metrics, DOP853 segments batched vs segment by segment "
          "(same result, interleaved, best of repeats)\n")
    runs = [("bench-control slow case " + "/".join(SLOW), slow_scenario, (5, 1)),   # (batched, peer) repeats
            ("paper-fig4 (continuous)", lambda: sd.load_scenario("paper-fig4"), (7, 7)),
            ("paper-fig8 (continuous, λ > 0)", lambda: sd.load_scenario("paper-fig8"), (7, 7)),
            ("paper-fig8-learning", lambda: sd.load_scenario("paper-fig8-learning"), (5, 5))]
    rows = []
    for label, make, repeat in runs:
        res = sd.simulate(make())
        regions = sum(s.A is None for s in res.segments)
        best = {True: math.inf, False: math.inf}
        out = {}
        for k in range(max(repeat)):
            for batched in (True, False):
                if k >= repeat[not batched]:
                    continue
                t0 = time.perf_counter()
                out[batched] = metrics(res, batched)
                best[batched] = min(best[batched], time.perf_counter() - t0)
        rows.append((label, regions, sig(best[True] * 1e3), sig(best[False] * 1e3),
                     sig(best[False] / best[True]) + "×", "yes" if same(out[True], out[False]) else "NO"))
    print_table(("run", "DOP853 regions", "batched [ms]", "segment by segment [ms] (peer)", "speed-up",
                 "metrics bit-identical"), rows)


if __name__ == "__main__":
    main()
