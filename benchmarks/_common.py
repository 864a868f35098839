"""Timing and reporting helpers shared by the benchmark scripts.

Every benchmark times both sides of a comparison with the same helper, in the same
process and run, and reports the best of repeats (the least disturbed by the other
jobs on a shared machine).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

__all__ = ["best_of", "per_unit", "fresh_python", "peak_rss", "print_table", "sig"]


def best_of(fn, repeat: int) -> tuple[float, object]:
    """Best wall time [s] of ``repeat`` calls of ``fn()``, and the last call's result."""
    out, best = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def peak_rss() -> int:
    """Peak resident set size of this process [bytes], for a fresh interpreter's memory figures.

    On Linux it is ``VmHWM`` of ``/proc/self/status``, the high-water mark of this process's
    own memory map. ``getrusage(RUSAGE_SELF).ru_maxrss`` is not that: Linux carries the
    parent's high-water mark into a child across fork (or vfork) + exec, so a fresh
    interpreter started by a benchmark that has compiled the kernels (~400 MiB) reports the
    parent's peak until it exceeds it. Elsewhere it falls back to ``ru_maxrss``.
    """
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import resource
    scale = 1 if sys.platform == "darwin" else 1024          # bytes on macOS, KiB elsewhere
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def per_unit(run, small: int, large: int, repeat: int) -> tuple[float, object]:
    """Marginal cost [s] of one unit (a period, say), from two sizes of the same job.

    ``run(n)`` does the job with ``n`` units; the cost is the difference of the best
    times of ``run(large)`` and ``run(small)`` over ``large − small``, so setup, the
    approach to contact and assembly overheads that do not grow with ``n`` cancel.
    Returns the cost and ``run(large)``'s result.
    """
    t_small, _ = best_of(lambda: run(small), repeat)
    t_large, out = best_of(lambda: run(large), repeat)
    return (t_large - t_small) / (large - small), out


def fresh_python(code: str) -> dict:
    """Run ``code`` in a fresh interpreter (this one's executable and environment) and
    return the JSON object it prints as its last line of output."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def print_table(head: tuple[str, ...], rows: list[tuple]) -> None:
    """Print a Markdown table (cells already formatted as text)."""
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(str(c) for c in row) + " |")


def sig(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` significant digits, trailing zeros kept, no exponent
    below 10**digits (``4.00``, ``0.0104``, ``1630``)."""
    if not math.isfinite(value):
        return "—"
    if abs(value) >= 10 ** (digits - 1):
        return f"{value:.0f}"
    return f"{value:#.{digits}g}"
