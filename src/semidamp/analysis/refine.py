"""How the metrics read a log between its samples: refined on a dense solution, or not.

:func:`semidamp.contact_metrics` asks three questions of a log — where is the extremum
near a grid peak, where does the force cross the settling band between two samples,
and what is an integral over the run — and a refiner answers them:

- :class:`DenseRefiner` answers on the dense solution of a simulation. On a linear
  segment every output is a polynomial in the local time of a grid interval (its
  Taylor series, :meth:`~semidamp.sim.result.Segment.series`), so extrema and
  crossings are roots found by safeguarded Newton iterations on exact derivatives,
  all intervals at once; a nonlinear (ODE) segment uses Brent's methods on its dense
  output. Integrals use 5-point Gauss–Legendre quadrature on every grid interval,
  split at the sign changes of the integrand (located among 9 probes per interval).
- :class:`SampleRefiner` answers on the samples alone: extrema are the sampled
  peaks, crossings are interpolated linearly, integrals use the trapezoid rule.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from ..sim.result import gauss_legendre
from .series import illinois, poly_eval, poly_root, shifted_offset

__all__ = ["DenseRefiner", "SampleRefiner", "make_refiner"]

_NODES, _WEIGHTS = gauss_legendre(5)
_PROBES = np.linspace(0.0, 1.0, 9)


def make_refiner(log):
    """The refiner of a log: dense when it carries a simulation's segments."""
    dense = getattr(log, "dense", None)
    if dense is not None and getattr(dense, "segments", None):
        return DenseRefiner(log, dense.segments)
    return SampleRefiner(log)


class SampleRefiner:
    """Figures read off the samples (linear interpolation, trapezoid rule).

    Parameters
    ----------
    log : Log
    """

    refined = False

    def __init__(self, log) -> None:
        self.log = log

    def extrema(self, prev, peak, nxt, key: str, sign: float) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], value) of the extremum at each sampled peak: the sample itself."""
        return self.log.t[peak], getattr(self.log, key)[peak]

    def crossing(self, piece: int, ta: float, tb: float, fa: float, fb: float, sgn: float, level: float) -> float:
        """Time [s] in [ta, tb] where sgn·F − level changes sign (linear interpolation)."""
        ga, gb = sgn * fa - level, sgn * fb - level
        if ga <= 0.0 or gb > 0.0 or tb <= ta:
            return tb
        return ta + (tb - ta) * ga / (ga - gb)

    def integral(self, kind: str, fd: float, t_from: float = -math.inf) -> float:
        """Trapezoid rule for ∫|F_c ẋ| dt (``"energy"``, split at sign changes of F_c ẋ)
        or ∫(F − F_d)² dt (``"sqerr"``) from ``t_from`` [s]."""
        log = self.log
        t = log.t
        if kind == "energy":
            g = log.command * log.xdot
        else:
            g = (log.force - fd) ** 2
        if len(t) < 2:
            return 0.0
        dt = np.diff(t)
        ga, gb = g[:-1], g[1:]
        if t_from > t[0]:
            i = int(np.searchsorted(t, t_from, side="right")) - 1
            if i >= len(dt):
                return 0.0
            theta = (t_from - t[i]) / dt[i] if dt[i] > 0 else 1.0
            ga, gb, dt = ga[i:].copy(), gb[i:], dt[i:].copy()
            ga[0] = ga[0] + theta * (gb[0] - ga[0])
            dt[0] = t[i + 1] - t_from
        if kind != "energy":
            return float(np.sum(0.5 * dt * (ga + gb)))
        cross = ga * gb < 0
        theta = np.where(cross, ga / np.where(cross, ga - gb, 1.0), 0.0)
        area = np.where(cross, 0.5 * dt * (np.abs(ga) * theta + np.abs(gb) * (1 - theta)),
                        0.5 * dt * (np.abs(ga) + np.abs(gb)))
        return float(area.sum())


class DenseRefiner:
    """Figures refined on the dense solution of a simulation (see the module docstring).

    Parameters
    ----------
    log : Log
        The run's log; ``log.piece`` holds the segment index of each row.
    segments : list of Segment
        The dense solution, one segment per piece.
    """

    refined = True

    def __init__(self, log, segments) -> None:
        self.log = log
        self.segs = segments
        lens = np.array([len(s.t) for s in segments])
        self.start = np.concatenate(([0], np.cumsum(lens)[:-1]))

    # ---- evaluation on one segment ------------------------------------------------
    def _series(self, seg, j):
        """Coefficient arrays (x, ẋ, F, F_c) in u on intervals j, or None (no series)."""
        if seg.A is None or (seg.law is not None and seg.law.bv1 != 0.0):
            return None
        s = seg.series(j)
        if s is None:
            return None
        cx, cv = s
        cf = seg.ke * cx + seg.be * cv
        law = seg.law
        if law is not None:
            cc = (law.kx + law.kF * seg.ke) * cx + (law.kv + law.kF * seg.be - law.bv0) * cv
            off = shifted_offset(law.offset, seg.t[j], seg.t[j + 1] - seg.t[j])
            cc[:, :off.shape[1]] += off
        else:
            cc = np.zeros_like(cx)
            cc[:, 0] = seg.command[j] if seg.command is not None else seg.z[j, 2]
        return {"x": cx, "xdot": cv, "force": cf, "command": cc}

    def _values(self, seg, j, u):
        """Outputs at local times u (shape (len(j), q)) of intervals j, by the segment's
        own dense evaluator."""
        dt = seg.t[j + 1] - seg.t[j]
        t = (seg.t[j][:, None] + u * dt[:, None]).ravel()
        jj = np.repeat(j, u.shape[1])
        x, v, _ = seg.state(t)
        held = seg.z[jj, 2] if seg.law is None else None
        f, c, _ = seg.outputs(t, x, v, held, jj)
        shape = u.shape
        return {"x": x.reshape(shape), "xdot": v.reshape(shape), "force": f.reshape(shape),
                "command": np.broadcast_to(c, t.shape).reshape(shape)}

    # ---- extrema ----------------------------------------------------------------
    def extrema(self, prev, peak, nxt, key: str, sign: float) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], value) of the extremum of ``key`` around each grid peak.

        For each peak row p (neighbours ``prev``, ``nxt`` on the de-duplicated grid),
        every segment owning one of the three rows contributes the extremum of its own
        dense solution over [t_prev, t_next] ∩ its span; the best one wins.
        """
        log = self.log
        npk = len(peak)
        best_t, best_v = log.t[peak].astype(float), np.full(npk, -math.inf)
        owners = log.piece[np.stack([prev, peak, nxt])]
        tlo, thi = log.t[prev], log.t[nxt]
        for o in np.unique(owners):
            seg = self.segs[o]
            ids = np.flatnonzero((owners == o).any(axis=0))
            lo, hi = np.maximum(tlo[ids], seg.t0), np.minimum(thi[ids], seg.t1)
            keep = hi >= lo
            ids, lo, hi = ids[keep], lo[keep], hi[keep]
            if len(ids) == 0:
                continue
            t, v = self._segment_extrema(seg, lo, hi, key, sign)
            better = sign * v > best_v[ids]
            best_t[ids[better]], best_v[ids[better]] = t[better], sign * v[better]
        return best_t, sign * best_v

    def _segment_extrema(self, seg, lo, hi, key, sign):
        """Best (t, value) of sign·key over [lo, hi] on one segment: the ends of every grid
        interval in the range and its interior stationary points (Newton on the series)."""
        n = len(seg.t)
        if n < 2:
            return lo.copy(), np.full(len(lo), float(seg.grid_outputs()[key][0]))
        ja = np.clip(np.searchsorted(seg.t, lo, side="right") - 1, 0, n - 2)
        jb = np.clip(np.searchsorted(seg.t, hi, side="left") - 1, ja, n - 2)
        count = jb - ja + 1
        task = np.repeat(np.arange(len(lo)), count)
        j = ja[task] + np.arange(len(task)) - np.repeat(np.cumsum(count) - count, count)
        ser = self._series(seg, j)
        if ser is None:
            return self._brent_extrema(seg, lo, hi, key, sign)
        dt = seg.t[j + 1] - seg.t[j]
        dt = np.where(dt > 0, dt, 1.0)
        ua = np.clip((np.maximum(lo[task], seg.t[j]) - seg.t[j]) / dt, 0.0, 1.0)
        ub = np.clip((np.minimum(hi[task], seg.t[j + 1]) - seg.t[j]) / dt, ua, 1.0)
        jumps = self._jumps(seg, j, ser)
        if jumps.any():
            # the state jumps inside the range (speed mode follows v_r exactly): the
            # supremum there is a one-sided limit; keep the bounded-Brent answer
            rough = np.zeros(len(lo), dtype=bool)
            rough[task[jumps]] = True
            out_t, out_v = np.empty(len(lo)), np.empty(len(lo))
            out_t[rough], out_v[rough] = self._brent_extrema(seg, lo[rough], hi[rough], key, sign)
            if (~rough).any():
                out_t[~rough], out_v[~rough] = self._segment_extrema(seg, lo[~rough], hi[~rough], key, sign)
            return out_t, out_v
        c = ser[key]
        d = c[:, 1:] * np.arange(1, c.shape[1])
        cand_u = [ua, ub]
        inner = (sign * poly_eval(d, ua) > 0.0) & (sign * poly_eval(d, ub) < 0.0)
        if inner.any():
            ui = ua.copy()
            ui[inner] = poly_root(d[inner], ua[inner], ub[inner])
            cand_u.append(ui)
        U = np.stack(cand_u, axis=1)
        V = sign * poly_eval(c, U)
        k = np.argmax(V, axis=1)
        rows = np.arange(len(j))
        tv, vv = seg.t[j] + U[rows, k] * dt, V[rows, k]
        order = np.lexsort((-vv, task))                    # best interval of each range first
        first = order[np.concatenate(([True], task[order][1:] != task[order][:-1]))]
        return tv[first], sign * vv[first]

    @staticmethod
    def _jumps(seg, j, ser) -> np.ndarray:
        """True for the intervals j whose end state (x, ẋ) differs from the next grid row."""
        z1 = seg.z[j + 1]
        scale = np.max(np.abs(seg.z[:, :2]), axis=0) + 1e-300
        dx = np.abs(ser["x"].sum(axis=1) - z1[:, 0]) / scale[0]
        dv = np.abs(ser["xdot"].sum(axis=1) - z1[:, 1]) / scale[1]
        return (dx > 1e-9) | (dv > 1e-9)

    def _brent_extrema(self, seg, lo, hi, key, sign):
        """Bounded Brent search (scipy's ``fminbound``) of sign·key on [lo, hi] of one
        segment, plus both ends: the best of the three."""
        from scipy.optimize import minimize_scalar
        f = self._scalar(seg, key, sign)
        out_t, out_v = np.empty(len(lo)), np.empty(len(lo))
        for i, (ta, tb) in enumerate(zip(lo.tolist(), hi.tolist())):
            cands = [(ta, -f(ta)), (tb, -f(tb))]
            if tb > ta:
                res = minimize_scalar(f, bounds=(ta, tb), method="bounded",
                                      options={"xatol": 1e-12 * max(1.0, abs(tb)), "maxiter": 200})
                cands.append((float(res.x), -float(res.fun)))
            out_t[i], v = max(cands, key=lambda c: c[1])
            out_v[i] = sign * v
        return out_t, out_v

    def _scalar(self, seg, key, sign):
        """−sign·key(t) for one t on the segment's own dense evaluator (the interval is
        chosen as :meth:`~semidamp.sim.result.Segment.state` does: right limits)."""
        n = len(seg.t)
        ser = self._series(seg, np.arange(n - 1)) if n > 1 else None
        if ser is None:
            return lambda t: -sign * float(seg.sample(t)[key][0])
        coef = (-sign * ser[key][:, ::-1]).tolist()          # descending, for Horner
        grid = seg.t.tolist()
        last = n - 2

        def f(t):
            j = min(max(bisect_right(grid, t) - 1, 0), last)
            u = (t - grid[j]) / (grid[j + 1] - grid[j])
            acc = 0.0
            for c in coef[j]:
                acc = acc * u + c
            return acc
        return f

    # ---- band crossing ----------------------------------------------------------
    def crossing(self, piece: int, ta: float, tb: float, fa: float, fb: float, sgn: float, level: float) -> float:
        """Time [s] in [ta, tb] (one grid interval) where sgn·F_e − level changes sign on
        the dense solution; ``tb`` when it does not."""
        seg = self.segs[piece]
        n = len(seg.t)
        if n < 2 or tb <= ta:
            return tb
        j = np.array([min(max(int(np.searchsorted(seg.t, ta, side="right")) - 1, 0), n - 2)])
        ser = self._series(seg, j)
        if ser is None:
            from scipy.optimize import brentq

            def excess(t):
                return sgn * float(seg.sample(t)["force"][0]) - level
            try:
                return brentq(excess, ta, tb, xtol=1e-14)
            except ValueError:
                return tb
        dt = seg.t[j[0] + 1] - seg.t[j[0]]
        c = sgn * ser["force"]
        c[:, 0] -= level
        ua = np.array([(ta - seg.t[j[0]]) / dt])
        ub = np.array([min((tb - seg.t[j[0]]) / dt, 1.0)])
        ga, gb = poly_eval(c, ua)[0], poly_eval(c, ub)[0]
        if ga == 0.0:
            return ta
        if ga * gb >= 0.0:
            return tb
        return float(seg.t[j[0]] + poly_root(c, ua, ub)[0] * dt)

    # ---- integrals --------------------------------------------------------------
    def integral(self, kind: str, fd: float, t_from: float = -math.inf) -> float:
        """∫|F_c ẋ| dt (``"energy"``) or ∫(F_e − F_d)² dt (``"sqerr"``) from ``t_from`` [s]."""
        total = 0.0
        log = self.log
        for i, seg in enumerate(self.segs):
            n = len(seg.t)
            if n < 2 or seg.t1 <= t_from:
                continue
            j = np.arange(n - 1)
            dt = np.diff(seg.t)
            ser = self._series(seg, j)
            d = self._at(seg, j, ser, np.broadcast_to(_NODES, (n - 1, 5)))
            vals, signed = _integrand(kind, d, fd)
            ok = seg.t[j][:, None] + _NODES * dt[:, None] >= t_from
            ok = ok.all(axis=1)
            plain = ok
            if kind == "energy":
                r = self.start[i] + j
                gx = log.command * log.xdot
                s = np.sign(np.column_stack([gx[r], signed, gx[r + 1]]))
                plain = ok & ~((s.max(axis=1) > 0) & (s.min(axis=1) < 0))
            w = _WEIGHTS * dt[:, None]
            total += float((vals[plain] * w[plain]).sum())
            split = np.flatnonzero(~plain)
            if len(split):
                sub = None if ser is None else {k: c[split] for k, c in ser.items()}
                total += self._split(seg, split, sub, kind, fd, t_from)
        return total

    def _at(self, seg, j, ser, u):
        if ser is None:
            return self._values(seg, j, u)
        return {k: poly_eval(c, u) for k, c in ser.items()}

    def _split(self, seg, j, ser, kind, fd, t_from) -> float:
        """Integral over intervals j, cut at the sign changes of the integrand."""
        dt = seg.t[j + 1] - seg.t[j]
        ua = np.clip((t_from - seg.t[j]) / dt, 0.0, None) if math.isfinite(t_from) else np.zeros(len(j))
        live = ua < 1.0
        j, dt, ua = j[live], dt[live], ua[live]
        if ser is not None:
            ser = {k: c[live] for k, c in ser.items()}
        U = ua[:, None] + (1.0 - ua[:, None]) * _PROBES
        d = self._at(seg, j, ser, U)
        signed = _integrand(kind, d, fd)[1]
        r, g = np.nonzero(signed[:, :-1] * signed[:, 1:] < 0)
        cuts = [(np.arange(len(j)), ua), (np.arange(len(j)), np.ones(len(j)))]
        if len(r):
            lo, hi = U[r, g], U[r, g + 1]
            if ser is None:
                def f(u):
                    return _integrand(kind, self._values(seg, j[r], u[:, None]), fd)[1][:, 0]
                root = illinois(f, lo, hi, signed[r, g], signed[r, g + 1])
            else:                                   # the factor of F_c·ẋ that changes sign
                cc, cv = ser["command"][r], ser["xdot"][r]
                first = d["command"][r, g] * d["command"][r, g + 1] < 0
                root = poly_root(np.where(first[:, None], cc, cv), lo, hi)
            cuts.append((r, root))
        rows = np.concatenate([c[0] for c in cuts])
        us = np.concatenate([c[1] for c in cuts])
        order = np.lexsort((us, rows))
        rows, us = rows[order], us[order]
        same = rows[1:] == rows[:-1]
        a, b, rr = us[:-1][same], us[1:][same], rows[:-1][same]
        width = b - a
        keep = width > 0
        a, width, rr = a[keep], width[keep], rr[keep]
        d = self._at(seg, j[rr], None if ser is None else {k: c[rr] for k, c in ser.items()},
                     a[:, None] + width[:, None] * _NODES)
        vals = _integrand(kind, d, fd)[0]
        return float(((vals * _WEIGHTS).sum(axis=1) * width * dt[rr]).sum())


def _integrand(kind: str, d: dict, fd: float):
    if kind == "energy":
        p = d["command"] * d["xdot"]
        return np.abs(p), p
    e = d["force"] - fd
    return e * e, np.ones_like(e)

