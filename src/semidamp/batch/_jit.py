"""The compile option of the kernels' functions that borrow their arrays.

:func:`borrowed` is ``numba.njit(cache=True)`` for a function that only reads and writes
the arrays its caller passes (it allocates none and returns none). It is compiled without
numba's reference-counting runtime (the ``_nrt`` option): the caller owns every array for
the whole call, so the atomic NRT_incref / NRT_decref pair numba otherwise puts around each
array argument of each call protects nothing. Those pairs were 18-28 % of the kernels' time
on event-heavy runs (``perf``); without them the bouncing 1 kHz set of ``bench_sweep`` runs
in 0.85x the time, every figure the same to the bit. A function that allocates, or calls
one that does, does not compile this way (numba: "NRT required but not enabled"), so the
option cannot sit on the wrong function unnoticed.
"""

from __future__ import annotations

from numba import njit

__all__ = ["borrowed"]


def borrowed(fn):
    """Compile ``fn`` as ``njit(cache=True)`` without reference counting (see the module)."""
    return njit(cache=True, _nrt=False)(fn)
