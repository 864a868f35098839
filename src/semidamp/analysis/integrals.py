"""Integrals on the dense solution of a simulation, for :class:`~semidamp.analysis.dense.DenseRefiner`.

∫|F_c ẋ| dt and ∫(F_e − F_d)² dt use 5-point Gauss–Legendre quadrature on every grid
interval, split at the sign changes of the integrand (located among 9 probes per
interval): by series roots on a linear segment, by the Illinois method on the dense
output of a nonlinear one (all DOP853 segments together where
:class:`~semidamp.analysis.odebatch.OdeBatch` tables them).
"""

from __future__ import annotations

import math

import numpy as np

from .intervals import NODES, PROBES, WEIGHTS, integrand, quadrature, split_integral
from .series import illinois

__all__ = ["Integrals"]


class Integrals:
    """The integrals of :class:`~semidamp.analysis.dense.DenseRefiner` (a mixin: it uses
    the refiner's segments, log, table and evaluators)."""

    def integrals(self, fd: float, t_from: float | None = None) -> tuple[float, float | None]:
        """∫|F_c ẋ| dt over the run [J] and ∫(F_e − F_d)² dt from ``t_from`` [N²·s]
        (None when ``t_from`` is None)."""
        energy, sq = 0.0, None if t_from is None else 0.0
        log = self.log
        gx = log.command * log.xdot
        tab = self._table()
        parts = {i: self._energy_parts(i, gx) for i, seg in enumerate(self.segs)
                 if len(seg.t) >= 2 and not self._short[i]}
        ode = self._odes()
        done = ode.split_energy({i: parts[i][1] for i in parts if ode.pos[i] >= 0}) if ode is not None else {}
        for i, seg in enumerate(self.segs):
            n = len(seg.t)
            if n < 2 or self._short[i]:
                continue
            dt = seg.t[1:] - seg.t[:-1]
            nv = self._node_values(i)
            plain, split = parts[i]
            energy += plain
            if len(split):
                energy += done[i] if i in done else self._split(i, split, "energy", fd, -math.inf)
            if sq is None or seg.t1 <= t_from:
                continue
            e = nv["force"] - fd
            w = WEIGHTS @ (e * e) * dt
            if seg.t0 + NODES[0] * dt[0] >= t_from:
                sq += float(w.sum())
                continue
            ok = (seg.t[:-1] + NODES[:, None] * dt >= t_from).all(axis=0)
            sq += float(np.dot(w, ok))
            if not ok.all():
                sq += self._split(i, np.flatnonzero(~ok), "sqerr", fd, t_from)
        if len(tab):
            e_tab, sq_tab = self._table_integrals(tab, gx, fd, t_from)
            energy += e_tab
            if sq is not None:
                sq += sq_tab
        return energy, sq

    def _energy_parts(self, i, gx) -> tuple[float, np.ndarray]:
        """∫|F_c ẋ| dt [J] over the intervals of segment i where F_c ẋ keeps its sign
        (among the ends and nodes), and the other intervals (to split)."""
        seg, n = self.segs[i], len(self.segs[i].t)
        dt = seg.t[1:] - seg.t[:-1]
        nv = self._node_values(i)
        p = nv["command"] * nv["xdot"]
        r = self.start[i]
        left, right = gx[r:r + n - 1], gx[r + 1:r + n]
        hi = np.maximum(np.maximum(left, right), p.max(axis=0))
        lo = np.minimum(np.minimum(left, right), p.min(axis=0))
        plain = ~((hi > 0) & (lo < 0))
        return float(np.dot(WEIGHTS @ np.abs(p) * dt, plain)), np.flatnonzero(~plain)

    def _table_integrals(self, tab, gx, fd, t_from) -> tuple[float, float]:
        """The two integrals over the intervals of the short segments, in one pass."""
        v = tab.node_values(NODES)
        p = v["command"] * v["xdot"]
        left, right = gx[tab.row], gx[tab.row + 1]
        hi = np.maximum(np.maximum(left, right), p.max(axis=1))
        lo = np.minimum(np.minimum(left, right), p.min(axis=1))
        plain = ~((hi > 0) & (lo < 0))
        energy = float(np.dot(np.abs(p) @ WEIGHTS * tab.dt, plain))
        k = np.flatnonzero(~plain)
        if len(k):
            energy += split_integral(tab.t0[k], tab.dt[k], tab.take(k), "energy", fd, -math.inf)
        if t_from is None:
            return energy, 0.0
        live = tab.t1 > t_from
        e = v["force"] - fd
        w = (e * e) @ WEIGHTS * tab.dt
        ok = live & (tab.t0[:, None] + NODES * tab.dt[:, None] >= t_from).all(axis=1)
        sq = float(np.dot(w, ok))
        k = np.flatnonzero(live & ~ok)
        if len(k):
            sq += split_integral(tab.t0[k], tab.dt[k], tab.take(k), "sqerr", fd, t_from)
        return energy, sq

    def _split(self, i, j, kind, fd, t_from) -> float:
        """Integral over intervals j of segment i, cut at the sign changes of the integrand."""
        seg = self.segs[i]
        dt = seg.t[j + 1] - seg.t[j]
        ua = np.clip((t_from - seg.t[j]) / dt, 0.0, None) if math.isfinite(t_from) else np.zeros(len(j))
        live = ua < 1.0
        j, dt, ua = j[live], dt[live], ua[live]
        if len(j) == 0:
            return 0.0
        ser = self._series(i, j, command=kind == "energy")
        if ser is not None:
            return split_integral(seg.t[j], dt, ser, kind, fd, t_from)
        U = ua[:, None] + (1.0 - ua[:, None]) * PROBES
        d = self._values(seg, j, U)
        signed = integrand(kind, d, fd)[1]
        r, g = np.nonzero(signed[:, :-1] * signed[:, 1:] < 0)
        cuts = [(np.arange(len(j)), ua), (np.arange(len(j)), np.ones(len(j)))]
        if len(r):
            def f(u):
                return integrand(kind, self._values(seg, j[r], u[:, None]), fd)[1][:, 0]
            cuts.append((r, illinois(f, U[r, g], U[r, g + 1], signed[r, g], signed[r, g + 1])))
        return quadrature(cuts, dt, lambda rr, un: self._values(seg, j[rr], un), kind, fd)
