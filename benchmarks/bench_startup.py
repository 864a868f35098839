"""Benchmark: ``import semidamp`` time and the peak memory of a long sampled run, against peers in the same run.

- **Import time**: ``import semidamp`` in a fresh interpreter, timed inside it with
  ``time.perf_counter`` around the import alone (interpreter start-up excluded), best
  of N; the peer is ``import numpy`` measured the same way, the two interleaved so
  that the machine's load hits both alike. It also lists which heavy modules
  ``import semidamp`` pulls in (``scipy.signal``, ``scipy.optimize``,
  ``scipy.integrate``, ``matplotlib``, …), read from ``sys.modules``.
- **Peak memory**: in a fresh interpreter, the peak resident set size
  (:func:`~benchmarks._common.peak_rss`: ``VmHWM``) of a 150 s run of ``paper-fig4`` at
  T = 1e-4 s (1.5 million periods); the peer is the size of what the run returns,
  the total ``nbytes`` of every array the :class:`~semidamp.SimResult` holds (t, x,
  xdot, force, command, mode, in_contact, damping, k_hat, b_hat, x_fd, the estimator
  columns and each segment's arrays; views counted once). The baseline is the peak
  RSS of the same process after ``import semidamp`` and before the run.

Run from the repository root: ``python -m benchmarks.bench_startup`` (``make bench``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._common import fresh_python, print_table, sig

IMPORT_REPEATS = 7
HEAVY = ("scipy", "scipy.linalg", "scipy.signal", "scipy.optimize", "scipy.integrate", "scipy.stats",
         "matplotlib", "matplotlib.pyplot", "tqdm")
IMPORT_GOAL, MEMORY_GOAL = 0.3, 2.0     # [s]; peak RSS / returned bytes
RUN = {"controller.period": 1e-4, "sim.duration": 150.0}

_IMPORT = """
import json, sys, time
t0 = time.perf_counter()
import {module}
seconds = time.perf_counter() - t0
print(json.dumps({{"seconds": seconds, "heavy": [m for m in {heavy!r} if m in sys.modules]}}))
"""

_MEMORY = """
import json, time
import semidamp as sd
from benchmarks._common import peak_rss
from benchmarks.bench_startup import held_nbytes
base = peak_rss()
scn = sd.load_scenario("paper-fig4", {run!r})
t0 = time.perf_counter()
res = sd.simulate(scn)
seconds = time.perf_counter() - t0
peak = peak_rss()
print(json.dumps({{"base": base, "peak": peak, "held": held_nbytes(res), "rows": len(res.t),
                  "segments": len(res.segments), "seconds": seconds, "ok": res.success}}))
"""


def held_nbytes(res) -> int:
    """Bytes of every NumPy array a SimResult and its segments hold (each buffer once)."""
    buffers = {}
    for obj in (res, *res.segments):
        for f in dataclasses.fields(obj):
            a = getattr(obj, f.name)
            if isinstance(a, np.ndarray):
                while isinstance(a.base, np.ndarray):   # a view: count the array it views
                    a = a.base
                buffers[id(a)] = a.nbytes
    return sum(buffers.values())


def import_rows() -> tuple[list[tuple], list[str]]:
    """Best-of import times of semidamp and numpy, and the heavy modules semidamp pulls."""
    best = {"semidamp": float("inf"), "numpy": float("inf")}
    heavy = []
    for _ in range(IMPORT_REPEATS):
        for module in best:
            r = fresh_python(_IMPORT.format(module=module, heavy=HEAVY))
            best[module] = min(best[module], r["seconds"])
            if module == "semidamp":
                heavy = r["heavy"]
    ours, peer = best["semidamp"], best["numpy"]
    met = "met" if ours <= IMPORT_GOAL else "not met"
    return [("`import semidamp` [s]", sig(ours), f"≤ {IMPORT_GOAL:g} ({met})", "`import numpy`", sig(peer),
             sig(ours / peer) + "×")], heavy


def memory_rows() -> tuple[list[tuple], dict]:
    """Peak RSS of the long run against the bytes it returns, and the import baseline."""
    r = fresh_python(_MEMORY.format(run=RUN))
    if not r["ok"]:
        raise RuntimeError("the 150 s run did not complete")
    mb = 2.0 ** 20
    ratio = r["peak"] / r["held"]
    met = "met" if ratio <= MEMORY_GOAL else "not met"
    rows = [("peak RSS of the run [MiB]", sig(r["peak"] / mb), f"≤ {MEMORY_GOAL:g}× returned ({met})",
             "arrays returned [MiB]", sig(r["held"] / mb), sig(ratio) + "×"),
            ("peak RSS − import baseline [MiB]", sig((r["peak"] - r["base"]) / mb), "",
             "arrays returned [MiB]", sig(r["held"] / mb), sig((r["peak"] - r["base"]) / r["held"]) + "×"),
            ("RSS after `import semidamp` only [MiB]", sig(r["base"] / mb), "", "", "", "")]
    return rows, r


def main() -> None:
    print(f"semidamp start-up and memory benchmark (fresh interpreters; import time best of {IMPORT_REPEATS})\n")
    rows, heavy = import_rows()
    mem, r = memory_rows()
    print_table(("measure", "semidamp", "goal", "peer", "peer", "semidamp / peer"), rows + mem)
    print(f"\nheavy modules loaded by `import semidamp`: {', '.join(heavy) or 'none'}")
    print(f"long run: paper-fig4 with {RUN}: {r['rows']} output rows in {r['segments']} segments, "
          f"{r['seconds']:.1f} s; {r['held'] / r['rows']:.0f} returned bytes per output row")


if __name__ == "__main__":
    main()
