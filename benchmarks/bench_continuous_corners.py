"""Benchmark: the cost of one continuous bench-control run at the slowest grid corners,
with the surface unknown against the same case with the surface known (the peer), in one run.

Cases: k_e = 1e6 N/m, b_e ∈ {0, 50} N·s/m, v_c ∈ {0.03, 2} m/s, each contestant with its
tuned values of ``docs/bench/continuous/results.parquet``. One row per (case, contestant):
the wall time of what ``semidamp bench-control`` does per run (``simulate``, then
``contact_metrics``, then ``stability``), split into the three, known and unknown, and
the ratio unknown/known; the totals at the end are what a full continuous run of the grid
must budget for at these corners. Run from the repository root:
``python -m benchmarks.bench_continuous_corners [--repeat N] [--contestants a,b]``.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np

from ._common import print_table


def _timed(scn):
    import semidamp as sd
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        t0 = time.perf_counter()
        res = sd.simulate(scn)
        t1 = time.perf_counter()
        sd.contact_metrics(res)
        t2 = time.perf_counter()
        sd.stability(scn)
        t3 = time.perf_counter()
    return (t1 - t0, t2 - t1, t3 - t2), res


def main(argv=None) -> None:
    """Print the table (see the module)."""
    import pandas as pd

    from semidamp.bench.cases import case_scenario, make_cases
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="best of N per run (default 1: they are long)")
    ap.add_argument("--contestants", help="a subset, comma-separated")
    args = ap.parse_args(argv)
    df = pd.read_parquet("docs/bench/continuous/results.parquet")
    tuned = {r.contestant: json.loads(r.params) for r in df.drop_duplicates("contestant").itertuples()}
    if args.contestants:
        tuned = {k: tuned[k] for k in args.contestants.split(",")}
    grid = {"stiffness": (1e6,), "damping": (0.0, 50.0), "speed": (0.03, 2.0), "surface": ("known", "unknown")}
    cases = make_cases(grid, ["continuous"])
    pairs = [(k, u) for k, u in zip(cases[::2], cases[1::2])]
    _timed(case_scenario(cases[-1], "fixed-damping", tuned.get("fixed-damping", {})))   # warm up: imports, caches
    rows, total = [], {"known": 0.0, "unknown": 0.0}
    for known, unknown in pairs:
        for name, params in tuned.items():
            out = {}
            for case in (known, unknown):
                best = None
                for _ in range(args.repeat):
                    parts, res = _timed(case_scenario(case, name, params))
                    best = parts if best is None or sum(parts) < sum(best) else best
                out[case.surface] = (best, res)
                total[case.surface] += sum(best)
            (tk, rk), (tu, ru) = out["known"], out["unknown"]
            rows.append([known.id.rsplit("/", 1)[0], name, f"{sum(tk):.2f}", "/".join(f"{v:.1f}" for v in tk),
                         len(rk.events), f"{sum(tu):.2f}", "/".join(f"{v:.1f}" for v in tu), len(ru.events),
                         f"{sum(tu) / sum(tk):.2f}", f"{ru.success}"])
    print_table(["case", "contestant", "known [s]", "sim/metrics/stab", "events", "unknown [s]",
                 "sim/metrics/stab", "events", "unknown/known", "unknown ok"], rows)
    print(f"\ntotal: known {total['known']:.1f} s, unknown {total['unknown']:.1f} s over {len(rows)} pairs "
          f"(ratio {total['unknown'] / total['known']:.2f})")


if __name__ == "__main__":
    main()
