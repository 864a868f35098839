"""The short linear segments of a run as one table of polynomials, refined in one pass.

A run that chatters or bounces has hundreds of segments of a few grid points each;
refining them one segment at a time costs NumPy's per-call overhead on tiny arrays.
:class:`IntervalTable` holds the Taylor coefficients (in the local time u in [0, 1]
of each grid interval, see :meth:`~semidamp.sim.segment.Segment.series`) of x, ẋ, F_e
and F_c on every interval of every short linear segment, so that extrema, band
crossings and integrals of all of them are single array passes
(:mod:`semidamp.analysis.dense` uses it). Segments that differ only in their grid
share one coefficient computation when they share the closed-loop matrix, the
contact law and the control law. Long segments are refined one at a time (their
arrays are already large), so the table stays small.
"""

from __future__ import annotations

import math

import numpy as np

from .series import bounded_min, poly_eval, poly_root, shifted_offset

__all__ = ["IntervalTable", "SHORT", "best_on_intervals", "brent_extrema", "best_brent", "split_integral", "quadrature", "integrand", "static_linear", "law_gains"]

#: Segments with at most this many grid points go into the table.
SHORT = 64
_GL = np.polynomial.legendre.leggauss(5)
#: 5-point Gauss–Legendre nodes in [0, 1] and weights summing to 1.
NODES, WEIGHTS = (_GL[0] + 1.0) / 2.0, _GL[1] / 2.0
#: Probes per interval where the integrand may change sign.
PROBES = np.linspace(0.0, 1.0, 9)


def static_linear(law) -> bool:
    """True for a law affine in the state with no internal state (closed-form series)."""
    return law.bv1 == 0.0 and law.state is None


def law_gains(seg) -> tuple[float, float]:
    """g_x [N/m], g_v [N·s/m] of a linear law on a segment: F_c = p(t) + g_x x + g_v ẋ
    with the force F = k_e x + b_e ẋ fed back (eqs. 3, 9)."""
    return seg.law.feedback(seg.ke, seg.be)


class IntervalTable:
    """Coefficients of x [m], ẋ [m/s], F_e [N] and F_c [N] on the intervals of short segments.

    Parameters
    ----------
    segments : list of Segment
        The run's dense solution.
    start : ndarray of int
        First row of each segment in the log.

    Attributes
    ----------
    segs : ndarray of int
        Which segments are in the table (sorted).
    row, seg, t0, dt, t1 : ndarray, shape (N,)
        Per interval: its first row in the log, its segment, its start [s], its length
        [s] and the end of its segment [s].
    ke, be, gx, gv : ndarray, shape (N,)
        Per interval: F_e = ke x + be ẋ [N/m, N·s/m] and F_c = p + gx x + gv ẋ
        [N/m, N·s/m] (gx = gv = 0 for a held command).
    coef : dict of ndarray, shape (N, K+1)
        ``"x"`` and ``"xdot"``: ascending coefficients in u (F_e and F_c follow from
        them, :meth:`take`, so the table holds two such arrays).
    offset : ndarray, shape (N, P)
        Coefficients in u of p(t) (a law's offset) or the held command [N].
    """

    def __init__(self, segments, start) -> None:
        groups: dict = {}
        for i, seg in enumerate(segments):
            n = len(seg.t)
            if 2 <= n <= SHORT and seg.A is not None and (seg.law is None or static_linear(seg.law)):
                key = (seg.A.shape, seg.A.tobytes(), seg.ke, seg.be, seg.law, seg.command is None)
                groups.setdefault(key, []).append(i)
        blocks = []
        for ids in groups.values():
            segs = [segments[i] for i in ids]
            first = segs[0]
            t0 = np.concatenate([s.t[:-1] for s in segs])
            dt = np.concatenate([s.t[1:] - s.t[:-1] for s in segs])
            order = first.taylor_order(float(dt.max()))
            if order is None:
                continue                          # left to the segment-by-segment path
            lens = [len(s.t) - 1 for s in segs]
            idx = np.repeat(ids, lens)
            rows = np.concatenate([start[i] + np.arange(m) for i, m in zip(ids, lens)])
            z = np.concatenate([s.z[:-1] for s in segs])
            r0, r1 = first._taylor_rows(order)
            powers = np.empty((len(dt), order + 1))
            powers[:, 0] = 1.0
            powers[:, 1:] = dt[:, None]
            np.cumprod(powers, axis=1, out=powers)
            cx, cv = (z @ r0) * powers, (z @ r1) * powers
            m = len(dt)
            law = first.law
            if law is None:                       # the held command
                gx = gv = 0.0
                off = np.concatenate([s.command[:-1] if s.command is not None else s.z[:-1, 2]
                                      for s in segs])[:, None]
            else:                                 # F_c = p(t) + g_x x + g_v ẋ
                gx, gv = law_gains(first)
                off = shifted_offset(law.offset, t0, dt)
            t1 = np.repeat([s.t1 for s in segs], lens)
            scalars = [np.full(m, v) for v in (first.ke, first.be, gx, gv)]
            blocks.append([rows, idx, t0, dt, t1, *scalars, cx, cv, off])
        self.segs = np.array(sorted({int(i) for b in blocks for i in np.unique(b[1])}), dtype=int)
        if not blocks:
            blocks = [[np.zeros(0, dtype=int)] * 2 + [np.zeros(0)] * 7 + [np.zeros((0, 1))] * 3]
        cat = [np.concatenate(parts) for parts in zip(*[b[:9] for b in blocks])]
        order = np.argsort(cat[0], kind="stable")
        (self.row, self.seg, self.t0, self.dt, self.t1, self.ke, self.be, self.gx,
         self.gv) = (a[order] for a in cat)
        self.coef = {name: _padded([b[k] for b in blocks], order) for k, name in ((9, "x"), (10, "xdot"))}
        self.offset = _padded([b[11] for b in blocks], order)

    def __len__(self) -> int:
        return len(self.row)

    def take(self, k) -> dict:
        """Coefficients (in u) of x, ẋ, F_e and F_c on the intervals k of the table."""
        cx, cv = self.coef["x"][k], self.coef["xdot"][k]
        cc = self.gx[k, None] * cx + self.gv[k, None] * cv
        cc[:, :self.offset.shape[1]] += self.offset[k]
        return {"x": cx, "xdot": cv, "force": self.ke[k, None] * cx + self.be[k, None] * cv, "command": cc}

    def node_values(self, nodes) -> dict:
        """x, ẋ, F_e and F_c at the fractions ``nodes`` of every interval, shape (N, len(nodes))."""
        u = np.broadcast_to(nodes, (len(self), len(nodes)))
        x, v = poly_eval(self.coef["x"], u), poly_eval(self.coef["xdot"], u)
        c = self.gx[:, None] * x + self.gv[:, None] * v + poly_eval(self.offset, u)
        return {"x": x, "xdot": v, "force": self.ke[:, None] * x + self.be[:, None] * v, "command": c}


def _padded(parts, order) -> np.ndarray:
    """Rows of the blocks' coefficient arrays, zero-padded to the widest, in ``order``."""
    width = max(p.shape[1] for p in parts)
    out = np.zeros((sum(len(p) for p in parts), width))
    pos = 0
    for p in parts:
        out[pos:pos + len(p), :p.shape[1]] = p
        pos += len(p)
    return out[order]


def best_on_intervals(tj, tj1, ser, lo, hi, key, sign, task):
    """Best (t, sign·key) of each range over its grid intervals: their ends in the range
    and their interior stationary points (Halley on the series).

    Parameters
    ----------
    tj, tj1 : ndarray, shape (N,)
        Start and end of each interval [s].
    ser : dict of ndarray, shape (N, K+1)
        Coefficients in u of ``"x"`` and ``"force"`` on each interval.
    lo, hi : ndarray, shape (M,)
        The ranges [s].
    key, sign : ndarray, shape (M,)
        True for x (else F_e); +1 for a maximum, −1 for a minimum.
    task : ndarray of int, shape (N,)
        The range of each interval.

    Returns
    -------
    t, value, which : ndarray
        The best instant [s] and sign·value [m or N] of the ranges ``which``.
    """
    dt = tj1 - tj
    dt = np.where(dt > 0, dt, 1.0)
    ua = np.clip((np.maximum(lo[task], tj) - tj) / dt, 0.0, 1.0)
    ub = np.clip((np.minimum(hi[task], tj1) - tj) / dt, ua, 1.0)
    c = np.where(key[task][:, None], ser["x"], ser["force"]) * sign[task][:, None]
    d = c[:, 1:] * np.arange(1, c.shape[1])
    ends = poly_eval(np.concatenate([d, d]), np.concatenate([ua, ub]))
    inner = (ends[:len(tj)] > 0.0) & (ends[len(tj):] < 0.0)
    cand_u = [ua, ub]
    if inner.any():
        ui = ua.copy()
        ui[inner] = poly_root(d[inner], ua[inner], ub[inner])
        cand_u.append(ui)
    U = np.stack(cand_u, axis=1)
    V = poly_eval(c, U)
    k = np.argmax(V, axis=1)
    rows = np.arange(len(tj))
    tv, vv = tj + U[rows, k] * dt, V[rows, k]
    order = np.lexsort((-vv, task))                    # best interval of each range first
    first = order[np.concatenate(([True], task[order][1:] != task[order][:-1]))]
    return tv[first], vv[first], task[first]


def split_integral(t0, dt, ser, kind: str, fd: float, t_from: float) -> float:
    """Integral over intervals with series ``ser``, cut at the sign changes of the integrand.

    Parameters
    ----------
    t0, dt : ndarray, shape (N,)
        Interval starts and lengths [s].
    ser : dict of ndarray, shape (N, K+1)
        Coefficients in u of ``"force"`` (kind ``"sqerr"``) or ``"command"`` and
        ``"xdot"`` (kind ``"energy"``).
    kind : str
        ``"energy"``: ∫|F_c ẋ| dt [J]; ``"sqerr"``: ∫(F_e − F_d)² dt [N²·s].
    fd : float
        F_d [N].
    t_from : float
        Start of the integral [s] (−inf: the whole intervals).

    Returns
    -------
    float
    """
    ua = np.clip((t_from - t0) / dt, 0.0, None) if math.isfinite(t_from) else np.zeros(len(t0))
    live = ua < 1.0
    dt, ua = dt[live], ua[live]
    ser = {k: v[live] for k, v in ser.items()}
    n = len(dt)
    if n == 0:
        return 0.0
    keys = ("command", "xdot") if kind == "energy" else ("force",)
    if ua.any():
        U = ua[:, None] + (1.0 - ua[:, None]) * PROBES
    else:                                        # whole intervals: one matrix product
        U = np.broadcast_to(PROBES, (n, len(PROBES)))
    d = {k: poly_eval(ser[k], U) for k in keys}
    signed = integrand(kind, d, fd)[1]
    r, g = np.nonzero(signed[:, :-1] * signed[:, 1:] < 0)
    cuts = [(np.arange(n), ua), (np.arange(n), np.ones(n))]
    if len(r):
        lo, hi = U[r, g], U[r, g + 1]
        first = d["command"][r, g] * d["command"][r, g + 1] < 0      # the factor that changes sign
        cuts.append((r, poly_root(np.where(first[:, None], ser["command"][r], ser["xdot"][r]), lo, hi)))
    rz, gz = np.nonzero(signed == 0.0)          # a probe on the zero itself: no sign change is seen
    if len(rz):                                  # on either side of it, so it is a cut of its own
        cuts.append((rz, U[rz, gz]))
    return quadrature(cuts, dt, lambda rr, un: {k: poly_eval(ser[k][rr], un) for k in keys}, kind, fd)


def quadrature(cuts, dt, values, kind: str, fd: float, group=None):
    """Gauss–Legendre sum over the pieces between consecutive cuts of each interval.

    Parameters
    ----------
    cuts : list of (ndarray of int, ndarray)
        (interval, u) pairs: the ends and the interior cuts.
    dt : ndarray
        Interval lengths [s].
    values : callable
        ``values(intervals, u) -> dict`` of the integrand's factors at local times u
        (shape (len(intervals), 5)).
    kind : str
        ``"energy"`` or ``"sqerr"``.
    fd : float
        F_d [N].
    group : ndarray of int, optional
        Nondecreasing group of each interval: then one sum per group, each over its
        pieces in the same order as alone.

    Returns
    -------
    float or list of float
        The integral [J] or [N²·s] (one per group that has intervals, in order, with
        ``group``).
    """
    rows = np.concatenate([c[0] for c in cuts])
    us = np.concatenate([c[1] for c in cuts])
    order = np.lexsort((us, rows))
    rows, us = rows[order], us[order]
    same = rows[1:] == rows[:-1]
    a, b, rr = us[:-1][same], us[1:][same], rows[:-1][same]
    width = b - a
    keep = width > 0
    a, width, rr = a[keep], width[keep], rr[keep]
    un = a[:, None] + width[:, None] * NODES
    vals = integrand(kind, values(rr, un), fd)[0]
    terms = (vals * WEIGHTS).sum(axis=1) * width * dt[rr]
    if group is None:
        return float(terms.sum())
    edges = np.searchsorted(group[rr], np.unique(group), side="left").tolist() + [len(rr)]
    return [float(terms[a:b].sum()) for a, b in zip(edges[:-1], edges[1:])]


def integrand(kind: str, d: dict, fd: float):
    """(|integrand|, the factor whose sign changes) of an integral, from output values."""
    if kind == "energy":
        p = d["command"] * d["xdot"]
        return np.abs(p), p
    e = d["force"] - fd
    return e * e, np.ones_like(e)


def brent_extrema(seg, ser, lo, hi, key, sign):
    """Bounded Brent search (scipy's ``fminbound``) of sign·key on [lo, hi] of one
    segment, plus both ends: the best (t, sign·key) of the three.

    Used where the state jumps at the samples (lag-0 speed mode), where the supremum is
    a one-sided limit. The objective is the series on the interval that
    :meth:`~semidamp.sim.segment.Segment.state` picks (right limits), by Horner's rule;
    :func:`~semidamp.analysis.series.bounded_min` runs all searches at once.

    Parameters
    ----------
    seg : Segment
    ser : dict of ndarray or None
        Coefficients of ``"x"`` and ``"force"`` on every interval of the segment; None
        (no series) evaluates the segment's own dense solution, one search at a time.
    lo, hi : ndarray, shape (M,)
        Ranges [s].
    key, sign : ndarray, shape (M,)
        True for x (else F_e); +1 for a maximum, −1 for a minimum.

    Returns
    -------
    t, value : ndarray
        The best instant [s] and sign·value [m or N] of each range.
    """
    if ser is None:
        return _brent_scalar(seg, lo, hi, key, sign)
    grid, last = seg.t, len(seg.t) - 2
    coef = np.stack([ser["force"][:, ::-1], ser["x"][:, ::-1]])     # descending, for Horner
    neg = -sign

    def f(t, idx):                               # −sign·key(t)
        j = np.clip(np.searchsorted(grid, t, side="right") - 1, 0, last)
        width = grid[j + 1] - grid[j]                # 0 on a repeated time: that interval is a point
        u = np.where(width > 0, (t - grid[j]) / np.where(width > 0, width, 1.0), 0.0)
        c = coef[key[idx].astype(int), j]
        s = neg[idx]
        acc = np.zeros(len(t))
        for k in range(c.shape[1]):
            acc = acc * u + s * c[:, k]
        return acc
    return best_brent(f, lo, hi)


def best_brent(f, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """The best of both ends and scipy's bounded Brent search (``xatol`` 1e-12·max(1, |hi|))
    of many problems: (t, −f) where −f is largest, a tie going to lo, then to hi.

    Parameters
    ----------
    f : callable
        ``f(t, idx) -> values``: the objectives (−sign·key) of problems ``idx`` at t.
    lo, hi : ndarray, shape (M,)
        Ranges [s].

    Returns
    -------
    t, value : ndarray
        The best instant [s] and −f there, per range.
    """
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


def _brent_scalar(seg, lo, hi, key, sign):
    """:func:`brent_extrema` on the segment's own dense evaluator, one search at a time."""
    from scipy.optimize import minimize_scalar
    out_t, out_v = np.empty(len(lo)), np.empty(len(lo))
    for r, (ta, tb, is_x, sg) in enumerate(zip(lo.tolist(), hi.tolist(), key.tolist(), sign.tolist())):
        name = "x" if is_x else "force"

        def f(t, name=name, sg=sg):
            return -sg * float(seg.sample(t)[name][0])
        cands = [(ta, -f(ta)), (tb, -f(tb))]
        if tb > ta:
            res = minimize_scalar(f, bounds=(ta, tb), method="bounded",
                                  options={"xatol": 1e-12 * max(1.0, abs(tb)), "maxiter": 200})
            cands.append((float(res.x), -float(res.fun)))
        out_t[r], out_v[r] = max(cands, key=lambda c: c[1])
    return out_t, out_v
