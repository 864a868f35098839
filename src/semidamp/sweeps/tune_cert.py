"""The stability certificate of ``semidamp tune``: every linear mode stable over a box.

At each point of the uncertainty box the verdict is :func:`semidamp.stability`'s, exact
per linear mode (free motion; contact with the virtual damping b_v frozen over
[0, b_v at first touch]). The box is covered by a grid of ``points`` values per key
(log-spaced for a ``log:`` range); every cell with a corner whose |margin| (1 − spectral
radius of a sampled loop, −max Re(eigenvalue) of a continuous one) is below ``near``, or
whose corners disagree, is halved along every key, ``levels`` times. The certificate
holds when every point evaluated is stable.

What it certifies, stated plainly: stability of every *frozen* linear mode at every
grid point, with the grid refined where the margin nears 0. It is not a proof between
grid points, and for λ > 0 the frozen-b_v modes are a conservative model of the
switching loop (b_v moves with x; the loop may converge where a frozen mode does not,
and a sequence of stable modes need not converge): :func:`semidamp.tune` therefore
reports the simulated verdict beside it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Certificate", "certify", "margins", "STATEMENT"]

#: How the certificate is stated wherever it is reported.
STATEMENT = ("every linear mode (free motion; contact with b_v frozen over [0, b_v at first touch]) has "
             "spectral radius < 1 (sampled) or Re(eigenvalue) < 0 (continuous) at every point of a grid "
             "over the uncertainty box refined where the margin nears 0; frozen-b_v modes are conservative "
             "for λ > 0, so the simulated verdict is reported beside it")


@dataclass(frozen=True)
class Certificate:
    """The result of :func:`certify`.

    Parameters
    ----------
    holds : bool
        Every evaluated point is stable.
    points : int
        Number of points of the box evaluated.
    worst_margin : float
        Smallest margin over them: 1 − ρ (sampled) or −max Re(λ) [1/s] (continuous).
    worst_point : dict of str to float
        Where it was found (uncertain key → value).
    spectral_radius : float or None
        Largest spectral radius found (None for continuous control).
    unstable : int
        Number of unstable points.
    kind : str
        ``"discrete"`` or ``"continuous"``.
    grid : ndarray, shape (points, n_keys + 1)
        Every evaluated point (uncertain values) and its margin, last column.
    """

    holds: bool
    points: int
    worst_margin: float
    worst_point: dict
    spectral_radius: float | None
    unstable: int
    kind: str
    grid: np.ndarray = field(repr=False, compare=False)

    def summary(self) -> dict:
        """The certificate as plain values (JSON-friendly), with :data:`STATEMENT`."""
        return {"holds": self.holds, "points": self.points, "worst_margin": self.worst_margin,
                "worst_point": dict(self.worst_point), "spectral_radius": self.spectral_radius,
                "unstable": self.unstable, "kind": self.kind, "statement": STATEMENT}


def margins(data: dict, follows: bool, keys, values: np.ndarray) -> np.ndarray:
    """Stability margin of the worst mode at each point (one task of an executor).

    Parameters
    ----------
    data, follows
        The base scenario (see :func:`semidamp.sweeps.run.point_scenario`).
    keys : sequence of str
        The keys set at each point.
    values : ndarray, shape (n, len(keys))
        The points.

    Returns
    -------
    ndarray, shape (n, 2)
        Column 0: the margin (1 − ρ for a sampled loop, −max Re(λ) [1/s] for a
        continuous one; −inf when the point cannot be built or analysed); column 1:
        the spectral radius (NaN for continuous control).
    """
    from ..analysis.stability import stability_verdict
    from .run import point_builder
    out = np.empty((len(values), 2))
    build = point_builder(data, follows, keys)
    for i, v in enumerate(values):
        try:
            _, rho, margin = stability_verdict(build(v))
            out[i, 0] = margin
            out[i, 1] = np.nan if rho is None else rho
        except Exception:  # noqa: BLE001 - a point that cannot be analysed is not certified
            out[i] = (-np.inf, np.nan)
    return out


def _spread(ranges, u: np.ndarray) -> np.ndarray:
    return np.column_stack([r.spread(u[:, j]) for j, r in enumerate(ranges)]) if len(ranges) else u


def certify(data: dict, follows: bool, fixed_keys, fixed_values, ranges, *, points: int = 5, levels: int = 3,
            near: float = 0.05, run=None) -> Certificate:
    """Certify stability over the box of ``ranges`` with ``fixed_keys`` set to ``fixed_values``.

    Parameters
    ----------
    data, follows
        The base scenario (see :func:`semidamp.sweeps.run.point_scenario`).
    fixed_keys : sequence of str
        Keys held at one value (the gains being certified).
    fixed_values : sequence of float
        Their values.
    ranges : sequence of Range
        The uncertainty box.
    points : int
        Grid values per key before refinement, >= 2.
    levels : int
        Refinement levels (each halves the cells near the boundary).
    near : float
        A cell is refined when a corner's |margin| is below this (1 − ρ for sampled
        loops; for continuous loops, relative to the largest |margin| on the grid).
    run : callable, optional
        ``run(keys, values) -> margins`` (see :func:`margins`), e.g. through an
        executor; default: here.

    Returns
    -------
    Certificate
    """
    keys = list(fixed_keys) + [r.key for r in ranges]
    fixed = np.asarray(fixed_values, dtype=float)
    d = len(ranges)
    if run is None:
        def run(k, v):
            return margins(data, follows, k, v)
    step = 1.0 / (points - 1)
    known: dict[tuple, tuple[float, float]] = {}

    def evaluate(units: list[tuple]) -> None:
        new = [u for u in dict.fromkeys(units) if u not in known]
        if not new:
            return
        u = np.array(new, dtype=float).reshape(len(new), d)
        vals = np.column_stack([np.tile(fixed, (len(new), 1)), _spread(ranges, u)])
        res = run(keys, vals)
        for k, r in zip(new, res):
            known[k] = (float(r[0]), float(r[1]))

    axis = [i * step for i in range(points)]
    evaluate(list(itertools.product(axis, repeat=d)))
    cells = [(tuple(i * step for i in idx), step) for idx in itertools.product(range(points - 1), repeat=d)]
    scale = max((abs(m) for m, _ in known.values() if np.isfinite(m)), default=1.0) or 1.0
    discrete = any(np.isfinite(r) for _, r in known.values())
    thresh = near if discrete else near * scale
    for _ in range(levels):
        todo = []
        for lo, h in cells:
            corner = [known[tuple(a + b * h for a, b in zip(lo, c))] for c in itertools.product((0, 1), repeat=d)]
            ms = [m for m, _ in corner]
            if min(abs(m) for m in ms) < thresh or (min(ms) <= 0 < max(ms)):
                todo.append((lo, h))
        if not todo:
            break
        half = [(tuple(a + b * h / 2 for a, b in zip(lo, c)), h / 2) for lo, h in todo
                for c in itertools.product((0, 1), repeat=d)]
        evaluate([tuple(a + b * h for a, b in zip(lo, c)) for lo, h in half
                  for c in itertools.product((0, 1), repeat=d)])
        cells = half
    units = list(known)
    u = np.array(units, dtype=float).reshape(len(units), d)
    vals = _spread(ranges, u)
    m = np.array([known[k][0] for k in units])
    rho = np.array([known[k][1] for k in units])
    w = int(np.argmin(m))
    return Certificate(holds=bool(np.all(m > 0)), points=len(units), worst_margin=float(m[w]),
                       worst_point={r.key: float(vals[w, j]) for j, r in enumerate(ranges)},
                       spectral_radius=float(np.nanmax(rho)) if np.isfinite(rho).any() else None,
                       unstable=int(np.sum(~(m > 0))), kind="discrete" if discrete else "continuous",
                       grid=np.column_stack([vals, m]))
