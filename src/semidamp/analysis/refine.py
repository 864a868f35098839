"""How the metrics read a log between its samples: refined on a dense solution, or not.

:func:`semidamp.contact_metrics` asks three questions of a log — where is the extremum
near a grid peak, where does the force cross the settling band between two samples,
and what is an integral over the run — and a refiner answers them:

- :class:`DenseRefiner` answers on the dense solution of a simulation. On a linear
  segment every output is a polynomial in the local time of a grid interval (its
  Taylor series, :meth:`~semidamp.sim.segment.Segment.series`), so extrema and
  crossings are roots found by safeguarded Halley/Newton iterations on exact
  derivatives, all intervals at once; a nonlinear (ODE) segment uses Brent's methods
  on its dense output (:mod:`semidamp.analysis.dense`). Integrals use 5-point Gauss–Legendre quadrature on every grid interval,
  split at the sign changes of the integrand (located among 9 probes per interval).
- :class:`SampleRefiner` answers on the samples alone: extrema are the sampled
  peaks, crossings are interpolated linearly, integrals use the trapezoid rule.
"""

from __future__ import annotations

import numpy as np

from .dense import DenseRefiner

__all__ = ["DenseRefiner", "SampleRefiner", "make_refiner"]


def make_refiner(log):
    """The refiner of a log: dense when it carries a simulation's segments.

    Parameters
    ----------
    log : Log

    Returns
    -------
    DenseRefiner or SampleRefiner
    """
    dense = getattr(log, "dense", None)
    if dense is not None and getattr(dense, "segments", None):
        return DenseRefiner(log, dense.segments)
    return SampleRefiner(log)


class SampleRefiner:
    """Figures read off the samples (linear interpolation, trapezoid rule).

    The three methods are what :func:`~semidamp.contact_metrics` asks of any refiner
    (:class:`DenseRefiner` answers the same questions on a dense solution).

    Parameters
    ----------
    log : Log

    Attributes
    ----------
    refined : bool
        False: the figures are good to the log's resolution.
    """

    refined = False

    def __init__(self, log) -> None:
        self.log = log

    def extrema(self, prev, peak, nxt, key, sign) -> tuple[np.ndarray, np.ndarray]:
        """Extremum of ``key`` at each sampled peak: here the sample itself.

        Parameters
        ----------
        prev, peak, nxt : ndarray of int
            Rows of each peak and of its neighbours on the grid (repeated times dropped).
        key : str or array of str
            ``"x"`` or ``"force"``, one for all peaks or one per peak.
        sign : float or ndarray
            +1 for a maximum, −1 for a minimum.

        Returns
        -------
        t, value : ndarray
            Instants [s] and values [m or N].
        """
        key = np.broadcast_to(np.asarray(key), (len(peak),))
        return self.log.t[peak], np.where(key == "x", self.log.x[peak], self.log.force[peak])

    def left_limits(self, rows: np.ndarray) -> np.ndarray:
        """F_e [N] at the end of the grid intervals that end at ``rows``: here the samples."""
        return self.log.force[rows].astype(float)

    def crossing(self, piece: int, ta: float, tb: float, fa: float, fb: float, sgn: float, level: float) -> float:
        """Instant in [ta, tb] where sgn·F_e − level falls through zero (here linearly
        interpolated between the samples).

        Parameters
        ----------
        piece : int
            Piece of both samples.
        ta, tb : float
            The two samples' times [s].
        fa, fb : float
            F_e at them [N].
        sgn : float
            ±1, the side of the band.
        level : float
            sgn·F_d + band [N].

        Returns
        -------
        float
            The crossing [s]; ``tb`` when there is none.
        """
        ga, gb = sgn * fa - level, sgn * fb - level
        if ga <= 0.0 or gb > 0.0 or tb <= ta:
            return tb
        return ta + (tb - ta) * ga / (ga - gb)

    def integrals(self, fd: float, t_from: float | None = None) -> tuple[float | None, float | None]:
        """∫|F_c ẋ| dt over the run and ∫(F_e − F_d)² dt from ``t_from`` (trapezoid rule,
        |F_c ẋ| split at its interpolated sign changes).

        Parameters
        ----------
        fd : float
            F_d [N].
        t_from : float, optional
            Start of the second integral [s]; None skips it.

        Returns
        -------
        energy, sq : float or None
            [J] (None without a command column) and [N²·s] (None without ``t_from``).
        """
        log = self.log
        energy = None if log.command is None else _trapezoid(log.t, log.command * log.xdot, True)
        if t_from is None:
            return energy, None
        t, g = log.t, (log.force - fd) ** 2
        i = max(int(np.searchsorted(t, t_from, side="right")) - 1, 0)
        if i >= len(t) - 1:
            return energy, 0.0
        t, g = t[i:].copy(), g[i:].copy()
        if t_from > t[0]:                        # start at t_from, interpolated
            g[0] += (t_from - t[0]) / (t[1] - t[0]) * (g[1] - g[0])
            t[0] = t_from
        return energy, _trapezoid(t, g, False)


def _trapezoid(t: np.ndarray, g: np.ndarray, absolute: bool) -> float:
    """∫ g dt by the trapezoid rule; of |g|, split at the sign changes, if ``absolute``."""
    if len(t) < 2:
        return 0.0
    dt, ga, gb = np.diff(t), g[:-1], g[1:]
    if not absolute:
        return float(np.sum(0.5 * dt * (ga + gb)))
    cross = ga * gb < 0
    theta = np.where(cross, ga / np.where(cross, ga - gb, 1.0), 0.0)
    area = np.where(cross, np.abs(ga) * theta + np.abs(gb) * (1 - theta), np.abs(ga) + np.abs(gb))
    return float(np.sum(0.5 * dt * area))
