"""DOP853 dense output as flat arrays: many points of many solutions in one pass.

scipy's :class:`~scipy.integrate.OdeSolution` evaluates an array of times by grouping
them per step and calling each step's interpolant, so points spread over thousands
of steps cost one Python call each. :class:`Dop853Table` holds the interpolants'
coefficients (``F``, ``y_old``, ``t_old``, ``h`` of scipy's ``Dop853DenseOutput``)
of one or several solutions as arrays, and evaluates any number of points with the
same floating-point operations in the same order as scipy: the results are bit for
bit those of ``sol(t)``.

The interpolant on step [t_old, t_old + h] is, with x = (t − t_old)/h and
F = (F_0, …, F_6) (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6),

    y = y_old + x(F_0 + (1 − x)(F_1 + x(F_2 + (1 − x)(F_3 + …)))),

summed from F_6 outwards.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Dop853Table"]


class Dop853Table:
    """The dense output of one or several DOP853 solutions, evaluated vectorised.

    Build it with :meth:`from_solutions`, which returns None where a solution is not
    made only of DOP853 interpolants (then use the solution itself).

    Attributes
    ----------
    ts : ndarray, shape (T,)
        The solutions' step boundaries [s], concatenated (nondecreasing).
    first, count : ndarray of int, shape (S,)
        Per solution: position of its first boundary in ``ts`` and its number of steps.
    base : ndarray of int, shape (S,)
        Per solution: index of its first step among all steps.
    t_old, h : ndarray, shape (N,)
        Start [s] and length [s] of every step.
    F : ndarray, shape (N, 7, n)
        Interpolant coefficients of every step.
    y_old : ndarray, shape (N, n)
        State at the start of every step.
    side : str
        The solutions' ``OdeSolution.side``: at a step boundary, ``"left"`` takes the
        step that ends there (scipy's default), ``"right"`` the one that starts there.
    """

    def __init__(self, ts, first, count, t_old, h, F, y_old, side="left") -> None:
        self.ts, self.first, self.count, self.side = ts, first, count, side
        self.base = np.concatenate(([0], np.cumsum(count)[:-1])).astype(int)
        self.t_old, self.h, self.F, self.y_old = t_old, h, F, y_old

    @classmethod
    def from_solutions(cls, sols) -> "Dop853Table | None":
        """A table of the solutions ``sols`` (scipy ``OdeSolution``, in time order), or
        None where one has another kind of interpolant, runs backwards, or where their
        steps overlap."""
        ts, first, count, t_old, h, F, y_old = [], [], [], [], [], [], []
        pos, sides = 0, set()
        for sol in sols:
            inter = getattr(sol, "interpolants", None)
            sides.add(getattr(sol, "side", None))
            if (inter is None or not getattr(sol, "ascending", False) or len(sides) > 1
                    or sides - {"left", "right"} or not inter or any(type(ip).__name__ != "Dop853DenseOutput" for ip in inter)):
                return None
            ts.append(np.asarray(sol.ts_sorted, dtype=float))
            first.append(pos)
            count.append(len(inter))
            pos += len(ts[-1])
            t_old.extend(ip.t_old for ip in inter)
            h.extend(ip.h for ip in inter)
            F.extend(ip.F for ip in inter)
            y_old.extend(ip.y_old for ip in inter)
        if not ts:
            return None
        ts = np.concatenate(ts)
        F = np.array(F, dtype=float)
        if np.any(np.diff(ts) < 0) or F.ndim != 3 or F.shape[1] != 7:
            return None
        return cls(ts, np.array(first, dtype=int), np.array(count, dtype=int), np.array(t_old, dtype=float),
                   np.array(h, dtype=float), F, np.array(y_old, dtype=float), sides.pop())

    def step_of(self, t: np.ndarray, which) -> np.ndarray:
        """Index of the step that scipy's ``OdeSolution`` uses for each time t [s] of
        solution ``which`` (an int, or one per point): the last step starting before t
        (at or before, for ``side="right"``), clipped to the solution's steps."""
        local = np.searchsorted(self.ts, t, side=self.side) - 1 - self.first[which]
        return np.clip(local, 0, self.count[which] - 1) + self.base[which]

    def __call__(self, t, which=0) -> np.ndarray:
        """States at times t [s] (solution ``which``: an int, or one per point).

        Returns
        -------
        ndarray, shape (len(t), n)
            Bit for bit what ``sol(t).T`` returns.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = self.step_of(t, which)
        x = ((t - self.t_old[k]) / self.h[k])[:, None]
        y = np.zeros((len(t), self.F.shape[2]))
        F = self.F
        for i in range(7):                       # scipy's loop over reversed(F)
            y += F[k, 6 - i]
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += self.y_old[k]
        return y
