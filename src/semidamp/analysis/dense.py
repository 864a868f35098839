"""Metrics refined on the dense solution of a simulation (see :mod:`semidamp.analysis.refine`).

On a linear segment every output is a polynomial in the local time u of a grid
interval (the Taylor series of :meth:`~semidamp.sim.result.Segment.series`): extrema
and crossings are roots found by safeguarded Halley or Newton iterations on exact
derivatives, all intervals at once. A nonlinear (ODE) segment uses Brent's methods on
its dense output; so does a speed-mode segment whose velocity jumps at the samples,
where the extremum is a one-sided limit.
"""

from __future__ import annotations

import math
import numpy as np

from .series import bounded_min, illinois, poly_eval, poly_root, scalar_root, shifted_offset

__all__ = ["DenseRefiner"]

_GL = np.polynomial.legendre.leggauss(5)
#: 5-point Gauss–Legendre nodes in [0, 1] and weights summing to 1.
_NODES, _WEIGHTS = (_GL[0] + 1.0) / 2.0, _GL[1] / 2.0
#: Probes per interval where the integrand may change sign.
_PROBES = np.linspace(0.0, 1.0, 9)


class DenseRefiner:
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
    """

    refined = True

    def __init__(self, log, segments) -> None:
        self.log = log
        self.segs = segments
        lens = np.array([len(s.t) for s in segments])
        self.start = np.concatenate(([0], np.cumsum(lens)[:-1]))
        self._full: dict[int, dict | None] = {}
        self._nodes: dict[int, dict] = {}
        self._scale: tuple[float, float] | None = None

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
        if len(seg.t) < 2 or seg.A is None or (seg.law is not None and not _static_linear(seg.law)):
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
            gx, gv = _gains(seg)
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
        if i not in self._nodes:
            seg = self.segs[i]
            n = len(seg.t)
            xv = None
            if seg.A is not None and (seg.law is None or _static_linear(seg.law)):
                xv = seg.at_fractions(_NODES)
            if xv is None:
                d = self._values(seg, np.arange(n - 1), np.broadcast_to(_NODES, (n - 1, 5)))
                self._nodes[i] = {k: np.ascontiguousarray(val.T) for k, val in d.items()}
            else:
                x, v = xv
                law = seg.law
                if law is None:                  # the held command of each interval
                    held = seg.command[:-1] if seg.command is not None else seg.z[:-1, 2]
                    c = np.broadcast_to(held, x.shape)
                else:                            # F_c = p(t) + g_x x + g_v ẋ (linear law)
                    gx, gv = _gains(seg)
                    c = gx * x + gv * v
                    c += law.offset[0]
                    if len(law.offset) > 1:              # p(t) − p₀ by Horner's rule
                        tn = seg.t[:-1] + _NODES[:, None] * (seg.t[1:] - seg.t[:-1])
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
            t, v = self._segment_extrema(o, lo, hi, key[ids], sign[ids])
            better = v > best_v[ids]
            best_t[ids[better]], best_v[ids[better]] = t[better], v[better]
        return best_t, sign * best_v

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
        jumps = self._jumps(seg, j, ser)
        if jumps.any():
            # the state jumps inside the range (speed mode follows v_r exactly): the
            # supremum there is a one-sided limit; keep the bounded-Brent answer
            rough = np.zeros(len(lo), dtype=bool)
            rough[task[jumps]] = True
            out_t, out_v = np.empty(len(lo)), np.empty(len(lo))
            out_t[rough], out_v[rough] = self._brent_extrema(i, lo[rough], hi[rough], key[rough], sign[rough])
            smooth = ~rough
            if smooth.any():
                out_t[smooth], out_v[smooth] = self._segment_extrema(i, lo[smooth], hi[smooth], key[smooth],
                                                                     sign[smooth])
            return out_t, out_v
        dt = seg.t[j + 1] - seg.t[j]
        dt = np.where(dt > 0, dt, 1.0)
        ua = np.clip((np.maximum(lo[task], seg.t[j]) - seg.t[j]) / dt, 0.0, 1.0)
        ub = np.clip((np.minimum(hi[task], seg.t[j + 1]) - seg.t[j]) / dt, ua, 1.0)
        c = np.where(key[task][:, None], ser["x"], ser["force"]) * sign[task][:, None]
        d = c[:, 1:] * np.arange(1, c.shape[1])
        ends = poly_eval(np.concatenate([d, d]), np.concatenate([ua, ub]))
        inner = (ends[:len(j)] > 0.0) & (ends[len(j):] < 0.0)
        cand_u = [ua, ub]
        if inner.any():
            ui = ua.copy()
            ui[inner] = poly_root(d[inner], ua[inner], ub[inner])
            cand_u.append(ui)
        U = np.stack(cand_u, axis=1)
        V = poly_eval(c, U)
        k = np.argmax(V, axis=1)
        rows = np.arange(len(j))
        tv, vv = seg.t[j] + U[rows, k] * dt, V[rows, k]
        order = np.lexsort((-vv, task))                    # best interval of each range first
        first = order[np.concatenate(([True], task[order][1:] != task[order][:-1]))]
        return tv[first], vv[first]

    def _jumps(self, seg, j, ser) -> np.ndarray:
        """True for the intervals j whose end state (x, ẋ) differs from the next grid row
        (by more than 1e-9 of the largest |x|, |ẋ| of the run)."""
        if self._scale is None:
            self._scale = (float(np.max(np.abs(self.log.x))) + 1e-300, float(np.max(np.abs(self.log.xdot))) + 1e-300)
        z1 = seg.z[j + 1]
        dx = np.abs(ser["x"].sum(axis=1) - z1[:, 0])
        dv = np.abs(ser["xdot"].sum(axis=1) - z1[:, 1])
        return (dx > 1e-9 * self._scale[0]) | (dv > 1e-9 * self._scale[1])

    def _brent_extrema(self, i, lo, hi, key, sign):
        """Bounded Brent search (scipy's ``fminbound``, :func:`bounded_min`) of sign·key on
        [lo, hi] of one segment, plus both ends: the best (t, sign·key) of the three."""
        ser = self._series(i)
        if ser is None:
            return self._brent_scalar(i, lo, hi, key, sign)
        seg = self.segs[i]
        grid, last = seg.t, len(seg.t) - 2
        # −sign·key, descending coefficients for Horner (one row per interval and search kind)
        coef = np.stack([ser["force"][:, ::-1], ser["x"][:, ::-1]])
        neg = -sign

        def f(t, idx):
            j = np.clip(np.searchsorted(grid, t, side="right") - 1, 0, last)
            u = (t - grid[j]) / (grid[j + 1] - grid[j])
            c = coef[key[idx].astype(int), j]
            s = neg[idx]
            acc = np.zeros(len(t))
            for k in range(c.shape[1]):
                acc = acc * u + s * c[:, k]
            return acc
        every = np.arange(len(lo))
        va, vb = -f(lo, every), -f(hi, every)
        out_t, out_v = np.where(vb > va, hi, lo), np.where(vb > va, vb, va)
        inner = np.flatnonzero(hi > lo)
        if len(inner):
            xatol = 1e-12 * np.maximum(1.0, np.abs(hi[inner]))
            xb, fb = bounded_min(lambda t, idx: f(t, inner[idx]), lo[inner], hi[inner], xatol)
            win = -fb > out_v[inner]
            out_t[inner[win]], out_v[inner[win]] = xb[win], -fb[win]
        return out_t, out_v

    def _brent_scalar(self, i, lo, hi, key, sign):
        """:meth:`_brent_extrema` on a segment without series, one search at a time."""
        from scipy.optimize import minimize_scalar
        funcs: dict = {}
        out_t, out_v = np.empty(len(lo)), np.empty(len(lo))
        for r, (ta, tb, is_x, sg) in enumerate(zip(lo.tolist(), hi.tolist(), key.tolist(), sign.tolist())):
            f = funcs.get((is_x, sg))
            if f is None:
                seg, name = self.segs[i], "x" if is_x else "force"
                f = funcs[(is_x, sg)] = (lambda t, seg=seg, name=name, sg=sg: -sg * float(seg.sample(t)[name][0]))
            cands = [(ta, -f(ta)), (tb, -f(tb))]
            if tb > ta:
                res = minimize_scalar(f, bounds=(ta, tb), method="bounded",
                                      options={"xatol": 1e-12 * max(1.0, abs(tb)), "maxiter": 200})
                cands.append((float(res.x), -float(res.fun)))
            out_t[r], out_v[r] = max(cands, key=lambda c: c[1])
        return out_t, out_v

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
        root = scalar_root(c, (ta - t0) / dt, min((tb - t0) / dt, 1.0))
        if root is None:
            return tb
        return ta if root == (ta - t0) / dt else t0 + root * dt

    # ---- integrals --------------------------------------------------------------
    def integrals(self, fd: float, t_from: float | None = None) -> tuple[float, float | None]:
        """∫|F_c ẋ| dt over the run [J] and ∫(F_e − F_d)² dt from ``t_from`` [N²·s]
        (None when ``t_from`` is None)."""
        energy, sq = 0.0, None if t_from is None else 0.0
        log = self.log
        gx = log.command * log.xdot
        for i, seg in enumerate(self.segs):
            n = len(seg.t)
            if n < 2:
                continue
            dt = seg.t[1:] - seg.t[:-1]
            nv = self._node_values(i)
            p = nv["command"] * nv["xdot"]
            r = self.start[i]                    # a sign change among the ends and nodes
            left, right = gx[r:r + n - 1], gx[r + 1:r + n]
            hi = np.maximum(np.maximum(left, right), p.max(axis=0))
            lo = np.minimum(np.minimum(left, right), p.min(axis=0))
            plain = ~((hi > 0) & (lo < 0))
            energy += float(np.dot(_WEIGHTS @ np.abs(p) * dt, plain))
            split = np.flatnonzero(~plain)
            if len(split):
                energy += self._split(i, split, "energy", fd, -math.inf)
            if sq is None or seg.t1 <= t_from:
                continue
            e = nv["force"] - fd
            w = _WEIGHTS @ (e * e) * dt
            if seg.t0 + _NODES[0] * dt[0] >= t_from:
                sq += float(w.sum())
                continue
            ok = (seg.t[:-1] + _NODES[:, None] * dt >= t_from).all(axis=0)
            sq += float(np.dot(w, ok))
            if not ok.all():
                sq += self._split(i, np.flatnonzero(~ok), "sqerr", fd, t_from)
        return energy, sq

    def _split(self, i, j, kind, fd, t_from) -> float:
        """Integral over intervals j of segment i, cut at the sign changes of the integrand."""
        seg = self.segs[i]
        keys = ("command", "xdot") if kind == "energy" else ("force",)
        dt = seg.t[j + 1] - seg.t[j]
        ua = np.clip((t_from - seg.t[j]) / dt, 0.0, None) if math.isfinite(t_from) else np.zeros(len(j))
        live = ua < 1.0
        j, dt, ua = j[live], dt[live], ua[live]
        if len(j) == 0:
            return 0.0
        U = ua[:, None] + (1.0 - ua[:, None]) * _PROBES
        ser = self._series(i, j, command=kind == "energy")
        d = self._values(seg, j, U) if ser is None else {k: poly_eval(ser[k], U) for k in keys}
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
                first = d["command"][r, g] * d["command"][r, g + 1] < 0
                root = poly_root(np.where(first[:, None], ser["command"][r], ser["xdot"][r]), lo, hi)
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
        un = a[:, None] + width[:, None] * _NODES
        d = self._values(seg, j[rr], un) if ser is None else {k: poly_eval(ser[k][rr], un) for k in keys}
        vals = _integrand(kind, d, fd)[0]
        return float(((vals * _WEIGHTS).sum(axis=1) * width * dt[rr]).sum())


def _gains(seg) -> tuple[float, float]:
    """g_x, g_v of a linear law on a segment: F_c = p(t) + g_x x + g_v ẋ with the force
    F = k_e x + b_e ẋ fed back (eqs. 3, 9)."""
    law = seg.law
    return law.kx + law.kF * seg.ke, law.kv + law.kF * seg.be - law.bv0


def _integrand(kind: str, d: dict, fd: float):
    if kind == "energy":
        p = d["command"] * d["xdot"]
        return np.abs(p), p
    e = d["force"] - fd
    return e * e, np.ones_like(e)


def _static_linear(law) -> bool:
    """A law affine in the state with no internal state: its command has closed-form
    series and node values; other laws go through the segment's own evaluator."""
    return law.bv1 == 0.0 and law.state is None
