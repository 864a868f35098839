"""Metrics refined on the dense solution of a simulation (see :mod:`semidamp.analysis.refine`).

On a linear segment every output is a polynomial in the local time u of a grid
interval (the Taylor series of :meth:`~semidamp.sim.segment.Segment.series`): extrema
and crossings are roots found by safeguarded Halley or Newton iterations on exact
derivatives, all intervals at once. A nonlinear (ODE) segment uses Brent's methods on
its dense output (all DOP853 segments of a run side by side,
:class:`~semidamp.analysis.odebatch.OdeBatch`). Where the state jumps at a grid row (the
ideal follower of speed mode: its velocity jumps to the reference at every sample), each
interval's series is the solution up to the jump, so its end is the one-sided limit
there, exactly (:meth:`DenseRefiner.left_limits`; the refinement of a peak takes it too,
where a bounded search near a discontinuity, used here before, stopped 1e-9 to 4.5e-3
relative short of it). The integrals are in :mod:`semidamp.analysis.integrals`.
"""

from __future__ import annotations

import math
import numpy as np

from .intervals import NODES, IntervalTable, best_on_intervals, brent_extrema, law_gains, static_linear
from .integrals import Integrals
from .odebatch import OdeBatch
from .series import scalar_root, shifted_offset

__all__ = ["DenseRefiner"]



class DenseRefiner(Integrals):
    """Figures refined on the dense solution of a simulation (see the module docstring).

    Its methods take and return what those of
    :class:`~semidamp.analysis.refine.SampleRefiner` do.

    Parameters
    ----------
    log : Log
        The run's log; ``log.piece`` holds the segment index of each row.
    segments : list of Segment
        The dense solution, one segment per piece.

    Attributes
    ----------
    refined : bool
        True: extrema, crossings and integrals are exact to rounding (or to the ODE
        solver's tolerance on a nonlinear segment).
    batch : bool
        True: the DOP853 segments are refined together (:class:`OdeBatch`, bit for bit
        the same figures); False keeps the segment-by-segment path (the reference of
        ``benchmarks/bench_metrics_dense.py``).
    """

    refined = True
    batch = True

    def __init__(self, log, segments) -> None:
        self.log = log
        self.segs = segments
        lens = np.array([len(s.t) for s in segments])
        self.start = np.concatenate(([0], np.cumsum(lens)[:-1]))
        self._full: dict[int, dict | None] = {}
        self._nodes: dict[int, dict] = {}
        self._tab: IntervalTable | None = None
        self._short = np.zeros(len(segments), dtype=bool)
        self._tab_pos = None
        self._len = lens
        self._t0 = np.array([s.t0 for s in segments])
        self._t1 = np.array([s.t1 for s in segments])
        self._ode: OdeBatch | None | bool = None if self.batch else False

    def _odes(self) -> OdeBatch | None:
        """The DOP853 segments as one :class:`OdeBatch` (built once), or None."""
        if self._ode is None:
            self._ode = OdeBatch.build(self.segs) or False
        return self._ode or None

    def _batched(self, i: int) -> bool:
        """True when segment i is refined with the others in :meth:`_odes`."""
        ode = self._odes()
        return ode is not None and ode.pos[i] >= 0

    def _table(self) -> IntervalTable:
        """The short linear segments as one :class:`IntervalTable` (built once)."""
        if self._tab is None:
            self._tab = IntervalTable(self.segs, self.start)
            self._short[self._tab.segs] = True
            self._tab_pos = np.full(len(self.log.t), -1)
            self._tab_pos[self._tab.row] = np.arange(len(self._tab))
        return self._tab

    # ---- evaluation on one segment ------------------------------------------------
    def _series(self, i: int, j=None, command: bool = False):
        """Coefficient arrays (x, ẋ, F_e and, if asked, F_c) in u on intervals j (all when
        None: cached) of segment i, or None where the segment has no series."""
        if j is None:
            if i not in self._full:
                seg = self.segs[i]
                self._full[i] = self._build_series(seg, np.arange(len(seg.t) - 1), command)
            return self._full[i]
        return self._build_series(self.segs[i], np.asarray(j, dtype=int), command)

    @staticmethod
    def _build_series(seg, j, command):
        if len(seg.t) < 2 or seg.A is None or (seg.law is not None and not static_linear(seg.law)):
            return None
        s = seg.series(j)
        if s is None:
            return None
        cx, cv = s
        out = {"x": cx, "xdot": cv, "force": seg.ke * cx + seg.be * cv}
        if not command:
            return out
        law = seg.law
        if law is not None:
            gx, gv = law_gains(seg)
            cc = gx * cx + gv * cv
            off = shifted_offset(law.offset, seg.t[j], seg.t[j + 1] - seg.t[j])
            cc[:, :off.shape[1]] += off
        else:
            cc = np.zeros_like(cx)
            cc[:, 0] = seg.command[j] if seg.command is not None else seg.z[j, 2]
        out["command"] = cc
        return out

    def _values(self, seg, j, u):
        """Outputs at local times u (shape (len(j), q)) of intervals j, by the segment's
        own dense evaluator."""
        dt = seg.t[j + 1] - seg.t[j]
        t = (seg.t[j][:, None] + u * dt[:, None]).ravel()
        jj = np.repeat(j, u.shape[1])
        x, v, third = seg.state(t)
        held = seg.z[jj, 2] if seg.law is None else third
        f, c, _ = seg.outputs(t, x, v, held, jj)
        shape = u.shape
        return {"x": x.reshape(shape), "xdot": v.reshape(shape), "force": f.reshape(shape),
                "command": np.broadcast_to(c, t.shape).reshape(shape)}

    def _node_values(self, i):
        """Outputs at the Gauss–Legendre nodes of every interval of segment i, shape
        (5, n − 1): one row per node, so that reductions over nodes are contiguous."""
        if i not in self._nodes and self._batched(i):
            self._nodes.update(self._odes().node_values())
        if i not in self._nodes:
            seg = self.segs[i]
            n = len(seg.t)
            xv = None
            if seg.A is not None and (seg.law is None or static_linear(seg.law)):
                xv = seg.at_fractions(NODES)
            if xv is None:
                d = self._values(seg, np.arange(n - 1), np.broadcast_to(NODES, (n - 1, 5)))
                self._nodes[i] = {k: np.ascontiguousarray(val.T) for k, val in d.items()}
            else:
                x, v = xv
                law = seg.law
                if law is None:                  # the held command of each interval
                    held = seg.command[:-1] if seg.command is not None else seg.z[:-1, 2]
                    c = np.broadcast_to(held, x.shape)
                else:                            # F_c = p(t) + g_x x + g_v ẋ (linear law)
                    gx, gv = law_gains(seg)
                    c = gx * x + gv * v
                    c += law.offset[0]
                    if len(law.offset) > 1:              # p(t) − p₀ by Horner's rule
                        tn = seg.t[:-1] + NODES[:, None] * (seg.t[1:] - seg.t[:-1])
                        acc = np.full_like(tn, law.offset[-1])
                        for ck in law.offset[-2:0:-1]:
                            acc *= tn
                            acc += ck
                        acc *= tn
                        c += acc
                self._nodes[i] = {"x": x, "xdot": v, "force": seg.ke * x + seg.be * v, "command": c}
        return self._nodes[i]

    # ---- extrema ----------------------------------------------------------------
    def extrema(self, prev, peak, nxt, key, sign) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], value) of the extremum of ``key`` (``"x"`` or ``"force"``) around each
        grid peak: a maximum where ``sign`` is +1, a minimum where it is −1 (one key and
        sign per peak, or one for all).

        For each peak row p (neighbours ``prev``, ``nxt`` on the de-duplicated grid),
        every segment owning one of the three rows contributes the extremum of its own
        dense solution over [t_prev, t_next] ∩ its span; the best one wins.
        """
        log = self.log
        npk = len(peak)
        key = np.broadcast_to(np.asarray(key) == "x", (npk,))          # True: x, False: F_e
        sign = np.broadcast_to(np.asarray(sign, dtype=float), (npk,))
        owners = log.piece[np.stack([prev, peak, nxt])]
        tlo, thi = log.t[prev], log.t[nxt]
        self._table()
        found = []                               # (peak ids, owner of each, t, sign·value)
        ode = []                                 # the same, before the batched Brent searches
        uniq = np.unique(owners)
        for o in uniq[~self._short[uniq]]:
            seg = self.segs[o]
            ids = np.flatnonzero((owners == o).any(axis=0))
            lo, hi = np.maximum(tlo[ids], seg.t0), np.minimum(thi[ids], seg.t1)
            keep = hi >= lo
            ids, lo, hi = ids[keep], lo[keep], hi[keep]
            if len(ids) and self._batched(o):
                ode.append((ids, np.full(len(ids), o), lo, hi))
            elif len(ids):
                found.append((ids, np.full(len(ids), o)) + self._segment_extrema(o, lo, hi, key[ids], sign[ids]))
        if ode:
            ids, own, lo, hi = (np.concatenate(parts) for parts in zip(*ode))
            found.append((ids, own) + self._odes().brent_extrema(own, lo, hi, key[ids], sign[ids]))
        if self._short[uniq].any():
            found.append(self._table_extrema(owners, tlo, thi, key, sign))
        best_t, best_v = log.t[peak].astype(float), np.full(npk, -math.inf)
        if found:                                # the best per peak; a tie goes to the first segment
            ids, own, t, v = (np.concatenate(parts) for parts in zip(*found))
            order = np.lexsort((own, -v, ids))
            first = order[np.concatenate(([True], ids[order][1:] != ids[order][:-1]))]
            won = v[first] > -math.inf
            best_t[ids[first][won]], best_v[ids[first][won]] = t[first][won], v[first][won]
        return best_t, sign * best_v

    def _table_extrema(self, owners, tlo, thi, key, sign):
        """:meth:`_segment_extrema` for the peaks owned by short segments, all at once:
        (peak ids, owner, t, sign·value) of every (peak, owning short segment) pair."""
        log, tab, npk = self.log, self._tab, owners.shape[1]
        code = np.unique((owners * npk + np.arange(npk))[self._short[owners]])
        ids, o = code % npk, code // npk
        lo, hi = np.maximum(tlo[ids], self._t0[o]), np.minimum(thi[ids], self._t1[o])
        keep = hi >= lo
        ids, o, lo, hi = ids[keep], o[keep], lo[keep], hi[keep]
        first, last = self.start[o], self.start[o] + self._len[o] - 2
        ja = np.clip(np.searchsorted(log.t, lo, side="right") - 1, first, last)
        jb = np.clip(np.searchsorted(log.t, hi, side="left") - 1, ja, last)
        count = jb - ja + 1
        task = np.repeat(np.arange(len(lo)), count)
        rows = ja[task] + np.arange(len(task)) - np.repeat(np.cumsum(count) - count, count)
        k = self._tab_pos[rows]
        t, v, which = best_on_intervals(log.t[rows], log.t[rows + 1], tab.take(k), lo, hi, key[ids], sign[ids], task)
        out_t, out_v = np.empty(len(lo)), np.empty(len(lo))
        out_t[which], out_v[which] = t, v
        return ids, o, out_t, out_v

    def _segment_extrema(self, i, lo, hi, key, sign):
        """Best (t, sign·key) over [lo, hi] on one segment: the ends of every grid interval
        in the range and its interior stationary points (Halley on the series)."""
        seg = self.segs[i]
        n = len(seg.t)
        if n < 2:
            g = seg.grid_outputs()
            return lo.copy(), sign * np.where(key, g["x"][0], g["force"][0])
        ja = np.clip(np.searchsorted(seg.t, lo, side="right") - 1, 0, n - 2)
        jb = np.clip(np.searchsorted(seg.t, hi, side="left") - 1, ja, n - 2)
        count = jb - ja + 1
        task = np.repeat(np.arange(len(lo)), count)
        j = ja[task] + np.arange(len(task)) - np.repeat(np.cumsum(count) - count, count)
        ser = self._series(i, j)
        if ser is None:
            return self._brent_extrema(i, lo, hi, key, sign)
        return best_on_intervals(seg.t[j], seg.t[j + 1], ser, lo, hi, key, sign, task)[:2]

    def left_limits(self, rows: np.ndarray) -> np.ndarray:
        """F_e [N] at the end of the grid intervals that end at ``rows`` (each preceded by a
        row of its segment), with ẋ from each interval's series: the row's own F_e unless
        ẋ jumps there (the ideal speed-mode follower), where it is the left limit.
        Rows of a segment with no series (an ODE segment: no jumps) give the row's F_e."""
        out = self.log.force[rows].astype(float)
        seg_of = np.searchsorted(self.start, rows, side="right") - 1
        for i in np.unique(seg_of):
            ser = self._series(int(i))
            if ser is None:
                continue
            r = np.flatnonzero(seg_of == i)
            seg = self.segs[int(i)]
            # x is continuous at a jump (only ẋ jumps): the row's x, and ẋ at the interval's end,
            # in the operations of F = k_e x + b_e ẋ (the batched kernel's, to the bit)
            out[r] = seg.ke * self.log.x[rows[r]] + seg.be * ser["xdot"][rows[r] - 1 - self.start[i]].sum(axis=1)
        return out

    def _brent_extrema(self, i, lo, hi, key, sign):
        """Bounded Brent search of sign·key on [lo, hi] of segment i, plus both ends
        (see :func:`~semidamp.analysis.intervals.brent_extrema`)."""
        return brent_extrema(self.segs[i], self._series(i), lo, hi, key, sign)

    # ---- band crossing ----------------------------------------------------------
    def crossing(self, piece: int, ta: float, tb: float, fa: float, fb: float, sgn: float, level: float) -> float:
        """Time [s] in [ta, tb] (one grid interval) where sgn·F_e − level changes sign on
        the dense solution; ``tb`` when it does not."""
        seg = self.segs[piece]
        n = len(seg.t)
        if n < 2 or tb <= ta:
            return tb
        j = np.array([min(max(int(np.searchsorted(seg.t, ta, side="right")) - 1, 0), n - 2)])
        ser = self._series(piece, j)
        if ser is None:
            from scipy.optimize import brentq

            def excess(t):
                return sgn * float(seg.sample(t)["force"][0]) - level
            try:
                return brentq(excess, ta, tb, xtol=1e-14)
            except ValueError:
                return tb
        t0, dt = float(seg.t[j[0]]), float(seg.t[j[0] + 1] - seg.t[j[0]])
        c = (sgn * ser["force"][0]).tolist()
        c[0] -= level
        ua = (ta - t0) / dt
        if sum(ci * ua ** i for i, ci in enumerate(c)) <= 0.0:
            return ta                            # F jumped into the band at ta (a left limit was out)
        root = scalar_root(c, ua, min((tb - t0) / dt, 1.0))
        if root is None:
            return tb
        return ta if root == (ta - t0) / dt else t0 + root * dt
