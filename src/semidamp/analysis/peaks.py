"""Peaks of a sampled signal by topographic prominence, the rule of ``scipy.signal.find_peaks``.

Without scipy: :func:`prominent_peaks` (re-exported by :mod:`semidamp.analysis.series`)
finds the same peaks from the plateaus of the signal and the valley minima between them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["prominent_peaks"]


def prominent_peaks(y: np.ndarray, min_prominence: float) -> np.ndarray:
    """Indices of the local maxima of y whose topographic prominence is >= min_prominence.

    The same peaks as ``scipy.signal.find_peaks(y, prominence=min_prominence)``: a
    flat top counts once, at its middle sample; the prominence is the height above
    the higher of the two lowest points reached, left and right, before a strictly
    higher sample. Between consecutive peaks the signal only falls then rises, so the
    prominence follows from the peak heights and the valley minima between them.

    Parameters
    ----------
    y : ndarray, shape (n,)
        Signal.
    min_prominence : float
        Smallest prominence kept (same units as y).

    Returns
    -------
    ndarray of int
    """
    n = len(y)
    if n < 3:
        return np.zeros(0, dtype=int)
    change = np.flatnonzero(y[1:] != y[:-1]) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change - 1, [n - 1]))
    vals = y[starts]
    k = np.flatnonzero((vals[1:-1] > vals[:-2]) & (vals[1:-1] > vals[2:])) + 1
    if k.size == 0:
        return k
    p = (starts[k] + ends[k]) // 2
    a = y[p]
    v = np.minimum.reduceat(y, np.concatenate(([0], p)))   # v[i]: lowest point left of peak i
    thr = min_prominence
    lower = a - np.maximum(v[:-1], v[1:])                  # prominence >= this
    undecided = lower < thr
    if not undecided.any():
        return p
    # the lowest point before a strictly higher peak bounds the prominence from above:
    # all of a flat tail or a flat head is decided here
    upper = a - np.maximum(np.minimum.accumulate(v)[:-1], np.minimum.accumulate(v[::-1])[::-1][1:])
    undecided &= upper >= thr
    keep = ~(lower < thr)
    if undecided.any():
        left, right = _window_minima(a.tolist(), v.tolist())
        prom = a - np.maximum(left, right)
        keep |= undecided & (prom >= thr)
    return p[keep]


def _window_minima(a: list, v: list) -> tuple[list, list]:
    """Lowest valley left and right of each peak before a strictly higher peak."""
    left = _left_minima(a, v[:-1])
    right = _left_minima(a[::-1], v[:0:-1])[::-1]
    return left, right


def _left_minima(a: list, v: list) -> list:
    """One pass with a stack: v[i] is the valley just left of peak i."""
    out, stack = [0.0] * len(a), []
    for i, (ai, cur) in enumerate(zip(a, v)):
        while stack and stack[-1][0] <= ai:
            m = stack.pop()[1]
            if m < cur:
                cur = m
        out[i] = cur
        stack.append((ai, cur))
    return out
