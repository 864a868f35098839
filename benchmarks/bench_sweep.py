"""Benchmark: the batched kernel against simulate + contact_metrics, in the same run.

- **Throughput**: periods per second on one core of :func:`semidamp.batch.lanes.run_lanes`
  (the sampled force loop with event location and every metric on the fly, the approaches
  of ``LANES`` runs side by side) on the seeded scenarios of ``tests/test_batch.py``,
  against the scalar path (:func:`semidamp.simulate` + :func:`semidamp.contact_metrics`)
  on the same scenarios; the ratio of the two, and the largest relative difference of
  any figure. A second row times the per-run loop
  (:func:`semidamp.batch.sampled.run_serial`) on the same rows, interleaved with the
  first, with the number of runs whose figures differ from it in any bit. A third row
  times :func:`semidamp.batch.run` end to end (parameter rows built in Python, flagged
  runs re-run on the scalar path), what :func:`semidamp.sweep` pays.
- **Scaling**: wall time of the kernel against N (:data:`KILOHERTZ` variants, 1 s at 1 kHz, in
  chunks of ``CHUNK``) from 1e2 to ``N_BIG``, and 2 worker processes against 1.
- **Memory**: peak RSS of a fresh process running ``N_BIG`` such scenarios in chunks
  (only the figures are kept).

Run from the repository root: ``python -m benchmarks.bench_sweep`` (``make bench``);
``--big N`` changes ``N_BIG``.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from ._common import best_of, fresh_python, print_table, sig

N_EQUIV = 1000         # scenarios timed on both paths (the 1,000)
N_BIG = 1_000_000      # the largest scaling size and the memory run
CHUNK = 20_000
N_WORKERS = 200_000    # scenarios of the 1-vs-2-worker comparison

_MEMORY = """
import json, time
import numpy as np
from benchmarks._common import peak_rss
from benchmarks.bench_sweep import kilohertz_params
from semidamp.batch.sampled import ST_SIZE
from semidamp.batch.lanes import run_lanes
from semidamp.batch.accum import N_OUT
n, chunk = {n}, {chunk}
run_lanes(kilohertz_params(2), np.empty((2, N_OUT)), np.empty((2, ST_SIZE)))   # load the compiled kernel
base = peak_rss()
t0 = time.perf_counter()
peaks = np.empty(n)
for a in range(0, n, chunk):
    P = kilohertz_params(min(chunk, n - a), seed=a)
    OUT, ST = np.empty((len(P), N_OUT)), np.empty((len(P), ST_SIZE))
    run_lanes(P, OUT, ST)
    peaks[a:a + len(P)] = OUT[:, 2]
seconds = time.perf_counter() - t0
print(json.dumps({{"base": base, "peak": peak_rss(),
                  "seconds": seconds, "periods": n * 1000, "finite": int(np.isfinite(peaks).sum())}}))
"""


#: paper-fig4 at T = 1 ms for 1 s, approaching at 0.05 m/s from 1 cm: contact at about
#: 0.2 s, then force control (the paper's x_d = t² − 1 would reach the surface only at 1 s)
KILOHERTZ = {"controller.period": 1e-3, "sim.duration": 1.0, "initial.position": -0.01,
             "trajectory.kind": "constant_velocity", "trajectory.start": -0.01, "trajectory.velocity": 0.05}


def kilohertz_params(n: int, seed: int = 0) -> np.ndarray:
    """Kernel parameter rows of n :data:`KILOHERTZ` variants (k_e, b_e, b_f random)."""
    import semidamp as sd
    from semidamp.batch import parameters
    base = parameters(sd.load_scenario("paper-fig4", KILOHERTZ))
    rng = np.random.default_rng(seed)
    P = np.tile(base, (n, 1))
    P[:, 2] = np.exp(rng.uniform(np.log(2e3), np.log(5e4), n))     # k_e
    P[:, 3] = rng.uniform(0.0, 40.0, n)                            # b_e
    P[:, 6] = rng.uniform(0.0, 900.0, n)                           # b_f
    return P


def _periods(scns) -> int:
    return sum(math.ceil(s.sim.duration / s.controller.period - 1e-9) for s in scns)


def _worst(rows, refs, keys) -> float:
    """Largest relative difference of any figure (NaN for None on the kernel's side)."""
    worst = 0.0
    for row, ref in zip(rows, refs):
        for j, k in enumerate(keys):
            r = ref[k]
            if r is None or isinstance(r, bool):
                if not (r is None and math.isnan(row[j])):
                    worst = math.inf
            elif math.isnan(row[j]):
                worst = math.inf
            elif r != 0:
                worst = max(worst, abs(row[j] - r) / abs(r))
            elif row[j] != 0:
                worst = math.inf
    return worst


def throughput_rows():
    import semidamp as sd
    from semidamp import batch
    from semidamp.analysis.metrics import METRIC_KEYS, RESOLUTION_KEYS
    from semidamp.batch.accum import N_OUT
    from semidamp.batch.lanes import LANES, run_lanes
    from semidamp.batch.sampled import ST_SIZE, run_serial
    sys.path.insert(0, "tests")
    from test_batch import random_scenarios
    scns = random_scenarios(N_EQUIV)
    P = np.stack([batch.parameters(s) for s in scns])
    OUT, ST = np.empty((len(P), N_OUT)), np.empty((len(P), ST_SIZE))
    OUT1, ST1 = np.empty_like(OUT), np.empty_like(ST)
    run_lanes(P[:2], OUT[:2], ST[:2])                                  # compile (or load the cache)
    run_serial(P[:2], OUT1[:2], ST1[:2])
    t_kernel, t_serial = math.inf, math.inf
    for _ in range(5):                                                 # interleaved: the same moments
        t_kernel = min(t_kernel, best_of(lambda: run_lanes(P, OUT, ST), 1)[0])
        t_serial = min(t_serial, best_of(lambda: run_serial(P, OUT1, ST1), 1)[0])
    differ = int((~((OUT.view(np.int64) == OUT1.view(np.int64)).all(axis=1)
                    & (ST.view(np.int64) == ST1.view(np.int64)).all(axis=1))).sum())
    t_run, _ = best_of(lambda: batch.run(scns), 3)
    t0 = time.perf_counter()
    refs = [sd.contact_metrics(sd.simulate(s)) for s in scns]
    t_scalar = time.perf_counter() - t0
    worst = _worst(OUT, refs, METRIC_KEYS + RESOLUTION_KEYS[1:])          # the order of batch.figures.finish
    flagged = int((ST[:, 4] > 0).sum())
    n = _periods(scns)
    k_rate, r_rate, s_rate, p_rate = n / t_kernel, n / t_run, n / t_scalar, n / t_serial
    return [(f"kernel `run_lanes` ({LANES} lanes, 1 core)", f"{N_EQUIV} scenarios, {n:.3g} periods",
             sig(t_kernel, 3) + " s", f"{k_rate:.3g}", "≥ 2e8", f"{k_rate / s_rate:.0f}× (goal ≥ 1000×)",
             f"{worst:.1e}"),
            ("per-run loop `run_serial`", f"same, {differ} run(s) differ from `run_lanes` in any bit",
             sig(t_serial, 3) + " s", f"{p_rate:.3g}", "", f"{p_rate / s_rate:.0f}×", ""),
            ("`batch.run` end to end", f"same, {flagged} flagged → scalar", sig(t_run, 3) + " s", f"{r_rate:.3g}",
             "", f"{r_rate / s_rate:.0f}×", ""),
            ("simulate + contact_metrics", "same", sig(t_scalar, 3) + " s", f"{s_rate:.3g}", "", "1×", "")]


def scaling_rows(n_big: int):
    from concurrent.futures import ProcessPoolExecutor
    rows = []
    _chunk((2, 0))                                                     # compile (or load the cache)
    sizes = [n for n in (100, 1_000, 10_000, 100_000, 1_000_000) if n < n_big] + [n_big]
    for n in sizes:
        jobs = [(min(CHUNK, n - a), a) for a in range(0, n, CHUNK)]
        t0 = time.perf_counter()
        for job in jobs:
            _chunk(job)
        t = time.perf_counter() - t0
        rows.append((f"N = {n:.0e}", f"1 process, {len(jobs)} chunk(s)", sig(t, 3) + " s", f"{n * 1000 / t:.3g}"))
    n = min(N_WORKERS, n_big)
    jobs = [(min(CHUNK, n - a), a) for a in range(0, n, CHUNK)]
    for workers in (1, 2):
        with ProcessPoolExecutor(workers, initializer=_chunk, initargs=((2, 0),)) as pool:
            list(pool.map(_warm, range(workers)))                        # every worker up, kernel loaded
            t0 = time.perf_counter()
            list(pool.map(_chunk, jobs))
            t = time.perf_counter() - t0
        rows.append((f"N = {n:.0e}", f"{workers} worker process(es), {len(jobs)} chunks", sig(t, 3) + " s",
                     f"{n * 1000 / t:.3g}"))
    return rows


def _warm(_):
    time.sleep(0.5)                  # held long enough that each worker takes one


def _chunk(args):
    from semidamp.batch.accum import N_OUT
    from semidamp.batch.lanes import run_lanes
    from semidamp.batch.sampled import ST_SIZE
    n, seed = args
    P = kilohertz_params(n, seed)
    OUT, ST = np.empty((n, N_OUT)), np.empty((n, ST_SIZE))
    run_lanes(P, OUT, ST)
    return float(OUT[:, 2].sum())


def main() -> None:
    big = int(float(sys.argv[sys.argv.index("--big") + 1])) if "--big" in sys.argv else N_BIG
    print("### batched kernel against the scalar path (sampled force loop)\n")
    print_table(("path", "work", "time", "periods/s/core", "goal", "ratio", "largest rel. difference"),
                throughput_rows())
    print(f"\n### scaling (paper-fig4 variants approaching at 5 cm/s, 1 s at 1 kHz, chunks of {CHUNK})\n")
    print_table(("size", "processes", "wall time", "periods/s"), scaling_rows(big))
    r = fresh_python(_MEMORY.format(n=big, chunk=CHUNK))
    print(f"\n### memory: {big:.0e} scenarios of 1 s at 1 kHz in chunks of {CHUNK}, fresh process\n")
    print_table(("peak RSS", "before the run", "time", "periods/s", "finite peaks"),
                [(f"{r['peak'] / 2**20:.0f} MiB", f"{r['base'] / 2**20:.0f} MiB", sig(r["seconds"], 3) + " s",
                  f"{r['periods'] / r['seconds']:.3g}", f"{r['finite']} of {big}")])


if __name__ == "__main__":
    main()
