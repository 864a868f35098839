"""The compile option of the kernels' functions that borrow their arrays.

:func:`borrowed` is ``numba.njit(cache=True)`` for a function that only reads and writes
the arrays its caller passes (it allocates none and returns none). It is compiled without
numba's reference-counting runtime (the ``_nrt`` option): the caller owns every array for
the whole call, so the atomic NRT_incref / NRT_decref pair numba otherwise puts around each
array argument of each call protects nothing. Those pairs were 18-28 % of the kernels' time
on runs with many events or special periods (``perf``); without them the bouncing 1 kHz set of ``bench_sweep`` runs
in 0.85x the time, every figure the same to the bit.

The rule for a borrowed function: it allocates no array, returns none (alone or in a
tuple), and calls no function that returns a new one. numba refuses the first at compile
time ("NRT required but not enabled"), but not the other two: a borrowed function that
returns its argument to a reference-counted caller lets the caller free it, and one that
calls a function returning a new array leaks it. No function here does either.

numba's on-disk cache keys a function by its own source file, not by this option: after
changing :func:`borrowed`, clear ``src/semidamp/batch/__pycache__/*.nb[ic]`` (the tests'
cache, ``.numba-cache``, is keyed by every source file and needs nothing).
"""

from __future__ import annotations

from numba import njit

__all__ = ["borrowed"]


def borrowed(fn):
    """Compile ``fn`` as ``njit(cache=True)`` without reference counting (see the module)."""
    return njit(cache=True, _nrt=False)(fn)
