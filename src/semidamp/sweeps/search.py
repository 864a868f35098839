"""The tuner's search: a seeded Latin-hypercube start, then Nelder–Mead, in the unit cube.

One home for the search that :func:`semidamp.tune` and ``semidamp bench-control`` use, so
that every controller the benchmark compares is tuned by the same method with the same
budget. The caller maps the unit cube [0, 1]^p onto its own box and scores a point;
:func:`minimise` only decides which points to score:

1. the caller's start (its own gains), then ``max(4, budget // 3)`` Latin-hypercube
   points (capped by the budget), all seeded;
2. Nelder–Mead (scipy) from the best of them, with an initial simplex of 0.15 of the box
   pointing inward, within the box, until the budget of *distinct* points is spent;
3. if Nelder–Mead converges first, seeded uniform points until it is: every search scores
   exactly ``budget`` distinct points, so "the same budget" is exact.

A score is a float (lower is better) or a tuple compared lexicographically; Nelder–Mead
sees :func:`scalar` of it. :func:`feasibility_score` builds the tune's lexicographic
score of an infeasible candidate.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["minimise", "feasibility_score", "PENALTY", "TIERS"]

#: Score of the best infeasible candidate: ``PENALTY·(1 + tier + fraction)``, above any feasible value.
PENALTY = 1e12
#: The constraint tiers of an infeasible candidate, worst first: a higher tier always scores worse.
TIERS = ("unstable", "failed", "contact_losses", "peak")


class _Spent(Exception):
    """The budget is spent (ends Nelder–Mead)."""


def feasibility_score(objective: float | None, *, unstable: float = 0.0, failed: float = 0.0,
                      losses: float = 0.0, peak_excess: float = 0.0) -> tuple[float, str | None]:
    """The score of a candidate: its objective when feasible, else a lexicographic penalty.

    An infeasible candidate scores ``PENALTY·(1 + tier + f)``, where ``tier`` counts the
    tiers of :data:`TIERS` below its worst violated one (so a stability failure always
    scores worse than a failed run, a failed run worse than a contact loss, and a loss
    worse than a peak over its bound), and ``f = v/(1 + v)`` in [0, 1) grades the
    violation ``v`` of that tier. Convergence is thus never traded for a smaller peak.

    Parameters
    ----------
    objective : float or None
        The worst-case objective [s or N], None when it has no value.
    unstable : float
        How far the certificate is from holding (the most negative margin, as a positive
        number; 0: holds).
    failed : float
        Fraction of the points whose run failed or has no objective value.
    losses : float
        Mean contact losses per point.
    peak_excess : float
        ``max(0, worst peak / bound − 1)``.

    Returns
    -------
    score : float
    violated : str or None
        The worst violated tier, or None when feasible.
    """
    parts = (unstable, failed, losses, peak_excess)
    for i, (name, v) in enumerate(zip(TIERS, parts)):
        if v > 0 or math.isnan(v):
            v = math.inf if math.isnan(v) else v
            f = 1.0 if math.isinf(v) else v / (1.0 + v)
            return PENALTY * (1.0 + (len(TIERS) - 1 - i) + f), name
    if objective is None or not math.isfinite(objective):      # no value though no run failed
        return PENALTY * (2.0 + len(TIERS) - 1 - TIERS.index("failed")), "failed"
    return float(objective), None


def minimise(score: Callable[[np.ndarray], float], p: int, budget: int, rng: np.random.Generator,
             start: np.ndarray | None = None, *, step: float = 0.15) -> dict[tuple, float]:
    """Score exactly ``budget`` distinct points of [0, 1]^p, in the order the search visits them.

    Parameters
    ----------
    score : callable
        ``score(z) -> float`` for a point ``z`` of the unit cube (shape (p,)); called once
        per distinct point (the result is cached here).
    p : int
        Dimensions (>= 1).
    budget : int
        Distinct points scored (>= 1).
    rng : numpy.random.Generator
        Seeds the Latin-hypercube start.
    start : ndarray, optional
        The first point (e.g. the scenario's own gains), scored before the design.
    step : float
        Size of Nelder–Mead's initial simplex, as a fraction of the box.

    Returns
    -------
    dict of tuple to float
        Every point scored (``tuple(z)``) → its score, in the order scored.
    """
    cache: dict[tuple, float] = {}

    def scored(z) -> float:
        z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
        key = tuple(z.tolist())
        if key not in cache:
            if len(cache) >= budget:
                raise _Spent
            cache[key] = float(score(z))
        return cache[key]

    n_start = max(1, min(budget, max(4, budget // 3)))
    lhs = (np.argsort(rng.random((n_start, p)), axis=0) + rng.random((n_start, p))) / n_start
    starts = ([np.asarray(start, dtype=float)] if start is not None else []) + list(lhs)
    try:
        for z in starts:
            scored(z)
    except _Spent:
        return cache
    best = np.array(min(cache, key=lambda k: cache[k]))
    if len(cache) < budget:
        from scipy.optimize import minimize
        simplex = np.vstack([best] + [np.clip(best + step * np.eye(p)[j] * (1 if best[j] < 0.5 else -1), 0, 1)
                                      for j in range(p)])
        try:
            minimize(scored, best, method="Nelder-Mead", bounds=[(0.0, 1.0)] * p,
                     options={"initial_simplex": simplex, "maxfev": 4 * budget, "xatol": 1e-5, "fatol": 0.0})
        except _Spent:
            pass
    try:                               # Nelder–Mead converged early: the budget is spent on
        while len(cache) < budget:     # seeded uniform points, so every search scores exactly `budget`
            scored(rng.random(p))
    except _Spent:
        pass
    return cache
