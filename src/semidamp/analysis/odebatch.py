"""The nonlinear (DOP853) segments of a run as one table, refined in one pass.

A run whose control law has state-dependent damping (b_v1 ≠ 0) has one ODE segment
per contact region, thousands of them in a run that chatters at the surface. Each
one's extremum searches (bounded Brent), sign-change roots (Illinois) and quadrature
nodes evaluate its dense output a point at a time; one call per point and per
segment is where the time goes. :class:`OdeBatch` evaluates the outputs of any
points of any of these segments at once (a
:class:`~semidamp.sim.dop853.Dop853Table` of all of them and the laws' coefficients
as arrays), and its methods run every segment's search side by side. Each search
takes the same iterates and stops at the same step as it would alone, and every
output is computed by the same floating-point operations as
:meth:`~semidamp.sim.segment.Segment.sample`, so the figures are bit for bit those of
the segment-by-segment path (:mod:`semidamp.analysis.dense` keeps it for other
segments).
"""

from __future__ import annotations

import numpy as np

from ..sim.dop853 import Dop853Table
from .intervals import NODES, PROBES, best_brent, integrand, quadrature
from .series import illinois

__all__ = ["OdeBatch"]


class OdeBatch:
    """Outputs of the DOP853 segments of a run, any points of any segments per call.

    Build it with :meth:`build`.

    Parameters
    ----------
    segments : list of Segment
        The run's dense solution.
    ids : ndarray of int
        The segments in the table (nonlinear, a static law, a DOP853 solution, at
        least two grid points; in time order).
    table : Dop853Table
        Their dense outputs.

    Attributes
    ----------
    ids : ndarray of int
        As given.
    pos : ndarray of int, shape (len(segments),)
        Position of each segment in ``ids`` (−1 where it is not in the table).
    """

    def __init__(self, segments, ids, table) -> None:
        self.segs, self.ids, self.table = segments, ids, table
        self.pos = np.full(len(segments), -1)
        self.pos[ids] = np.arange(len(ids))
        laws = [segments[i].law for i in ids]
        self.ke = np.array([segments[i].ke for i in ids], dtype=float)
        self.be = np.array([segments[i].be for i in ids], dtype=float)
        self.kx, self.kv, self.kF, self.bv0, self.bv1, self.xc = (
            np.array([getattr(law, name) for law in laws], dtype=float)
            for name in ("kx", "kv", "kF", "bv0", "bv1", "xc"))
        width = max(len(law.offset) for law in laws)
        # p(t), descending and zero-padded at the top: Horner's leading zeros add 0.0
        self.offset = np.zeros((len(ids), width))
        for r, law in enumerate(laws):
            self.offset[r, width - len(law.offset):] = law.offset[::-1]

    @classmethod
    def build(cls, segments) -> "OdeBatch | None":
        """The table of a run's DOP853 segments, or None where there are none (or their
        solutions cannot be tabled)."""
        ids = [i for i, s in enumerate(segments)
               if s.A is None and len(s.t) >= 2 and s.sol is not None and s.law is not None and s.law.state is None]
        if not ids:
            return None
        table = Dop853Table.from_solutions([segments[i].sol for i in ids])
        return None if table is None else cls(segments, np.array(ids, dtype=int), table)

    def values(self, t: np.ndarray, w: np.ndarray) -> dict:
        """x [m], ẋ [m/s], F_e [N] and F_c [N] at times t [s] of the segments ``ids[w]``
        (one per point, 1-D arrays), as :meth:`~semidamp.sim.segment.Segment.sample`
        computes them."""
        y = self.table(t, w)
        x, v = y[:, 0], y[:, 1]
        force = self.ke[w] * x + self.be[w] * v
        acc = np.zeros(len(t))                    # Law.offset_at, then Law.evaluate (eq. 3/9)
        for k in range(self.offset.shape[1]):
            acc = acc * t + self.offset[w, k]
        bv = self.bv0[w] + self.bv1[w] * (x - self.xc[w])
        cmd = acc + self.kx[w] * x + self.kv[w] * v + self.kF[w] * force - bv * v
        return {"x": x, "xdot": v, "force": force, "command": cmd}

    def _grid_values(self, tj, dt, w, u) -> dict:
        """:meth:`values` at fractions u (shape (N, q)) of intervals [tj, tj + dt]."""
        t = (tj[:, None] + u * dt[:, None]).ravel()
        d = self.values(t, np.repeat(w, u.shape[1]))
        return {k: v.reshape(u.shape) for k, v in d.items()}

    def node_values(self) -> dict:
        """Outputs at the Gauss–Legendre nodes of every interval of every segment in the
        table: {segment: {name: array (5, n − 1)}}."""
        segs = [self.segs[i] for i in self.ids]
        tj = np.concatenate([s.t[:-1] for s in segs])
        dt = np.concatenate([s.t[1:] - s.t[:-1] for s in segs])
        lens = [len(s.t) - 1 for s in segs]
        w = np.repeat(np.arange(len(segs)), lens)
        d = self._grid_values(tj, dt, w, np.broadcast_to(NODES, (len(tj), 5)))
        cut = np.cumsum(lens)[:-1]
        out = {int(i): {} for i in self.ids}
        for name, val in d.items():
            for i, part in zip(self.ids, np.split(val, cut)):
                out[int(i)][name] = np.ascontiguousarray(part.T)
        return out

    def split_energy(self, split: dict) -> dict:
        """∫|F_c ẋ| dt [J] over the intervals ``split[i]`` of each segment i, cut at the
        sign changes of F_c ẋ (among 9 probes per interval, then Illinois).

        Returns
        -------
        dict
            {segment: float}, each the sum the segment alone would give.
        """
        order = [i for i in self.ids if i in split and len(split[i])]
        if not order:
            return {}
        j = [np.asarray(split[i], dtype=int) for i in order]
        tj = np.concatenate([self.segs[i].t[jj] for i, jj in zip(order, j)])
        dt = np.concatenate([self.segs[i].t[jj + 1] - self.segs[i].t[jj] for i, jj in zip(order, j)])
        lens = np.array([len(jj) for jj in j])
        seg_of = np.repeat(np.arange(len(order)), lens)          # a group per segment
        w = self.pos[np.array(order)][seg_of]
        ua = np.zeros(len(tj))
        U = ua[:, None] + (1.0 - ua[:, None]) * PROBES
        signed = integrand("energy", self._grid_values(tj, dt, w, U), 0.0)[1]
        r, g = np.nonzero(signed[:, :-1] * signed[:, 1:] < 0)
        every = np.arange(len(tj))
        cuts = [(every, ua), (every, np.ones(len(tj)))]
        if len(r):
            def f(u, idx):
                rr = r[idx]
                return integrand("energy", self._grid_values(tj[rr], dt[rr], w[rr], u[:, None]), 0.0)[1][:, 0]
            cuts.append((r, illinois(f, U[r, g], U[r, g + 1], signed[r, g], signed[r, g + 1], group=seg_of[r])))
        sums = quadrature(cuts, dt, lambda rr, un: self._grid_values(tj[rr], dt[rr], w[rr], un), "energy", 0.0,
                          group=seg_of)
        return dict(zip(order, sums))

    def brent_extrema(self, i, lo, hi, key, sign) -> tuple[np.ndarray, np.ndarray]:
        """Bounded Brent search of sign·key on [lo, hi] of segments i (one per range),
        plus both ends: the best (t, sign·key) of each, as
        :func:`~semidamp.analysis.intervals.brent_extrema` finds it on one segment."""
        w = self.pos[i]
        neg = -sign

        def f(t, idx):                           # −sign·key(t)
            d = self.values(t, w[idx])
            return neg[idx] * np.where(key[idx], d["x"], d["force"])
        return best_brent(f, lo, hi)
