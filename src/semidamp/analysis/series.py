"""Vectorised tools on many small problems at once: polynomials, bracketed roots, minima.

Each row of a coefficient array ``c`` (shape (N, K+1), ascending powers) is one
polynomial in a local variable u, usually u in [0, 1] on one grid interval. The peaks
of a sampled signal (:func:`prominent_peaks`) are in :mod:`semidamp.analysis.peaks`,
re-exported here.
"""

from __future__ import annotations

import math

import numpy as np

from .peaks import prominent_peaks

__all__ = ["poly_eval", "poly_root", "scalar_root", "illinois", "shifted_offset", "prominent_peaks", "bounded_min"]

#: Local-variable tolerance of the root finders (u is of order 1).
U_TOL = 1e-15
#: A Halley step this small is the last one: the error after it is of order step³.
HALLEY_ACCEPT = 1e-7


def poly_eval(c: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Row-wise values of polynomials at u.

    Parameters
    ----------
    c : ndarray, shape (N, K+1)
        Ascending coefficients, one polynomial per row.
    u : ndarray, shape (N,) or (N, q)
        Points, one (or q) per row; a row-broadcast (N, q) array (stride 0, as from
        ``np.broadcast_to``) is evaluated by one matrix product.

    Returns
    -------
    ndarray, shape of u

    Notes
    -----
    Sums c_k u^k with the powers formed by repeated products: for |u| <= 1 and
    coefficients that fall off like a Taylor series this is as accurate as Horner's
    rule, and a few whole-array operations instead of one per coefficient.
    """
    u = np.asarray(u, dtype=float)
    m = c.shape[1]
    if u.ndim == 2 and u.shape[0] > 1 and u.strides[0] == 0:
        return c @ np.vander(u[0], m, increasing=True).T
    pw = np.empty(u.shape + (m,))
    pw[..., 0] = 1.0
    if m > 1:
        pw[..., 1:] = u[..., None]
        np.cumprod(pw, axis=-1, out=pw)
    if u.ndim == 2:
        return np.einsum("nk,nqk->nq", c, pw)
    return np.einsum("nk,nk->n", c, pw)


def poly_root(c: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_iter: int = 100) -> np.ndarray:
    """A root of each row's polynomial in [lo, hi], where it changes sign.

    Safeguarded Halley iteration (cubic convergence near a simple root) from the
    regula-falsi point: a step that leaves the bracket is replaced by bisection and
    the bracket shrinks at every step, so it converges for any sign change.

    Parameters
    ----------
    c : ndarray, shape (N, K+1)
        Ascending coefficients.
    lo, hi : ndarray, shape (N,)
        Brackets with c(lo)·c(hi) <= 0.
    max_iter : int
        Iteration cap.

    Returns
    -------
    ndarray, shape (N,)
        Roots, to rounding.
    """
    n, m = c.shape
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    k = np.arange(m, dtype=float)
    d1 = np.zeros_like(c)
    d1[:, :-1] = c[:, 1:] * k[1:]
    d2 = np.zeros_like(c)
    d2[:, :-2] = c[:, 2:] * (k[2:] * k[1:-1])
    ends = poly_eval(np.concatenate([c, c]), np.concatenate([lo, hi]))
    glo, ghi = ends[:n], ends[n:]
    slo = np.sign(glo)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        u = lo - glo * (hi - lo) / (ghi - glo)
        u = np.where(np.isfinite(u) & (u >= lo) & (u <= hi), u, 0.5 * (lo + hi))
        done = (glo == 0.0) | (ghi == 0.0)
        u = np.where(glo == 0.0, lo, np.where(ghi == 0.0, hi, u))
        pw = np.empty((n, m))
        pw[:, 0] = 1.0
        for _ in range(max_iter):
            if done.all():
                break
            pw[:, 1:] = u[:, None]
            np.cumprod(pw, axis=1, out=pw)
            g, g1, g2 = (np.einsum("nk,nk->n", a, pw) for a in (c, d1, d2))
            same = np.sign(g) == slo
            lo, hi = np.where(same, u, lo), np.where(same, hi, u)
            step = 2.0 * g * g1 / (2.0 * g1 * g1 - g * g2)
            un = u - step
            ok = np.isfinite(un) & (un >= lo) & (un <= hi)
            new = np.where(g == 0.0, u, np.where(ok, un, 0.5 * (lo + hi)))
            u = np.where(done, u, new)
            done |= (g == 0.0) | (ok & (np.abs(step) <= HALLEY_ACCEPT))
    return u


def scalar_root(c: list, ua: float, ub: float) -> float | None:
    """Root in [ua, ub] of one polynomial that changes sign there, or None.

    Safeguarded Newton iteration in plain floats (one small problem: no array
    overhead); a step that leaves the bracket is replaced by bisection.

    Parameters
    ----------
    c : list of float
        Ascending coefficients.
    ua, ub : float
        Bracket.

    Returns
    -------
    float or None
        The root to |Δu| <= 1e-15 (``ua`` if c(ua) = 0); None when c(ua)·c(ub) >= 0
        otherwise.
    """
    def val(u):
        p = dp = 0.0
        for ck in reversed(c):
            dp = dp * u + p
            p = p * u + ck
        return p, dp
    ga, gb = val(ua)[0], val(ub)[0]
    if ga == 0.0:
        return ua
    if ga * gb >= 0.0:
        return None
    lo, hi = ua, ub
    u = ua + (ub - ua) * ga / (ga - gb)
    for _ in range(100):
        g, dg = val(u)
        if g == 0.0:
            return u
        if (g > 0.0) == (ga > 0.0):
            lo = u
        else:
            hi = u
        un = u - g / dg if dg != 0.0 else 0.5 * (lo + hi)
        if not lo <= un <= hi:
            un = 0.5 * (lo + hi)
        if abs(un - u) <= U_TOL:
            return un
        u = un
    return u


def illinois(f, a: np.ndarray, b: np.ndarray, fa: np.ndarray, fb: np.ndarray, max_iter: int = 200,
             group: np.ndarray | None = None) -> np.ndarray:
    """Roots of f in the brackets [a, b] (fa·fb < 0) by the Illinois method (modified
    regula falsi; Dowell & Jarratt, BIT 11, 1971), all brackets at once.

    Parameters
    ----------
    f : callable
        ``f(u) -> values`` for one point per bracket (arrays of shape (N,)); with
        ``group``, ``f(u, idx)`` for the brackets ``idx`` only.
    a, b : ndarray, shape (N,)
        Bracket ends.
    fa, fb : ndarray, shape (N,)
        f at the ends, of opposite signs.
    max_iter : int
        Iteration cap.
    group : ndarray of int, shape (N,), optional
        Independent problems: the brackets of a group stop together, when all of them
        have converged, so that each group gets exactly what a call on it alone
        would return. None: one group.

    Returns
    -------
    ndarray, shape (N,)
        Roots to |b − a| <= 1e-15.
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    fa, fb = np.array(fa, dtype=float), np.array(fb, dtype=float)
    if group is None:
        for _ in range(max_iter):
            a, b, fa, fb, fc = _illinois_step(f, a, b, fa, fb)
            if ((fc == 0.0) | (np.abs(b - a) <= U_TOL)).all():
                break
        return b
    live = np.arange(len(a))
    for _ in range(max_iter):
        if not len(live):
            break
        al, bl, fal, fbl, fc = _illinois_step(lambda u: f(u, live), a[live], b[live], fa[live], fb[live])
        a[live], b[live], fa[live], fb[live] = al, bl, fal, fbl
        open_ = ~((fc == 0.0) | (np.abs(bl - al) <= U_TOL))
        live = live[np.isin(group[live], group[live][open_])]
    return b


def _illinois_step(f, a, b, fa, fb):
    """One Illinois step on every bracket: (a, b, fa, fb, f(new point))."""
    with np.errstate(divide="ignore", invalid="ignore"):
        c = (a * fb - b * fa) / (fb - fa)
    c = np.where(np.isfinite(c), np.clip(c, np.minimum(a, b), np.maximum(a, b)), 0.5 * (a + b))
    fc = np.asarray(f(c), dtype=float)
    flip = fc * fb < 0
    a, fa = np.where(flip, b, a), np.where(flip, fb, 0.5 * fa)
    return a, c, fa, fc, fc


def shifted_offset(offset, t0: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Coefficients in u of p(t₀ + u Δt), given p's ascending coefficients in t.

    q_m = Δt^m Σ_{i>=m} C(i, m) c_i t₀^(i−m), one row per (t₀, Δt).

    Parameters
    ----------
    offset : sequence of float
        Ascending coefficients of p(t).
    t0, dt : ndarray, shape (N,)
        Interval starts and lengths [s].

    Returns
    -------
    ndarray, shape (N, len(offset))
    """
    c = [float(v) for v in offset]
    n = len(c)
    out = np.zeros((len(t0), n))
    for m in range(n):
        acc = np.zeros(len(t0))
        for i in range(n - 1, m - 1, -1):          # Horner in t₀
            acc = acc * t0 + math.comb(i, m) * c[i]
        out[:, m] = acc * dt ** m
    return out


#: Constants of scipy's bounded Brent search (``optimize.fminbound``).
_SQRT_EPS = math.sqrt(2.2e-16)
_GOLDEN_MEAN = 0.5 * (3.0 - math.sqrt(5.0))


def bounded_min(f, lo: np.ndarray, hi: np.ndarray, xatol: np.ndarray,
                maxiter: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Bounded Brent minimisation of many scalar problems at once.

    The steps of scipy's ``minimize_scalar(method="bounded")`` (``fminbound``),
    operation for operation, on arrays: each problem takes the same iterates and
    returns the same answer as the scalar search would.

    Parameters
    ----------
    f : callable
        ``f(t, idx) -> values``: the objectives of the problems ``idx`` at points t
        (arrays of the same shape).
    lo, hi : ndarray, shape (N,)
        Bounds (lo <= hi).
    xatol : ndarray, shape (N,)
        Absolute tolerance on the minimiser of each problem.
    maxiter : int
        Cap on the function evaluations of each problem.

    Returns
    -------
    x, fx : ndarray, shape (N,)
        Minimisers and the objective there.
    """
    a, b = np.array(lo, dtype=float), np.array(hi, dtype=float)
    xatol = np.broadcast_to(np.asarray(xatol, dtype=float), a.shape)
    n = len(a)
    everyone = np.arange(n)
    xf = a + _GOLDEN_MEAN * (b - a)
    nfc, fulc = xf.copy(), xf.copy()
    rat, e = np.zeros(n), np.zeros(n)
    fx = np.asarray(f(xf, everyone), dtype=float)
    fnfc, ffulc = fx.copy(), fx.copy()
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * np.abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    num = 1
    active = np.abs(xf - xm) > (tol2 - 0.5 * (b - a))
    with np.errstate(divide="ignore", invalid="ignore"):
        while active.any() and num < maxiter:
            par = (np.abs(e) > tol1) & active
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            p = np.where(q > 0.0, -p, p)
            q = np.abs(q)
            r = e
            e = np.where(par, rat, e)
            accept = par & (np.abs(p) < np.abs(0.5 * q * r)) & (p > q * (a - xf)) & (p < q * (b - xf))
            rp = (p + 0.0) / q
            xp = xf + rp
            near = ((xp - a) < tol2) | ((b - xp) < tol2)
            d = xm - xf
            rp = np.where(near, tol1 * (np.sign(d) + (d == 0)), rp)
            golden = active & ~accept
            eg = np.where(xf >= xm, a - xf, b - xf)
            e = np.where(golden, eg, e)
            rat = np.where(accept, rp, np.where(golden, _GOLDEN_MEAN * eg, rat))
            x = xf + (np.sign(rat) + (rat == 0)) * np.maximum(np.abs(rat), tol1)
            idx = np.flatnonzero(active)
            fu = np.full(n, np.inf)
            fu[idx] = f(x[idx], idx)
            num += 1
            better = active & (fu <= fx)
            worse = active & ~(fu <= fx)
            right = x >= xf
            # fu <= fx: the new point is the best so far and the old one a bound
            a_new = np.where(better & right, xf, np.where(worse & (x < xf), x, a))
            b_new = np.where(better & ~right, xf, np.where(worse & ~(x < xf), x, b))
            s1 = worse & ((fu <= fnfc) | (nfc == xf))
            s2 = worse & ~s1 & ((fu <= ffulc) | (fulc == xf) | (fulc == nfc))
            fulc_new = np.where(better | s1, nfc, np.where(s2, x, fulc))
            ffulc_new = np.where(better | s1, fnfc, np.where(s2, fu, ffulc))
            nfc_new = np.where(better, xf, np.where(s1, x, nfc))
            fnfc_new = np.where(better, fx, np.where(s1, fu, fnfc))
            xf, fx = np.where(better, x, xf), np.where(better, fu, fx)
            a, b, fulc, ffulc, nfc, fnfc = a_new, b_new, fulc_new, ffulc_new, nfc_new, fnfc_new
            xm = np.where(active, 0.5 * (a + b), xm)
            tol1 = np.where(active, _SQRT_EPS * np.abs(xf) + xatol / 3.0, tol1)
            tol2 = 2.0 * tol1
            active &= np.abs(xf - xm) > (tol2 - 0.5 * (b - a))
    return xf, fx
