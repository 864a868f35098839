"""The dense solution of a run, one :class:`Segment` per stretch with a single plant region.

The segments are what a :class:`~semidamp.sim.result.SimResult` is assembled from.

A linear segment is evaluated between its grid points by the Taylor series of the
matrix exponential, z(t_j + s) = Σ_k (A s)^k z_j / k!, summed to rounding: the grid
step is at most a quarter of the fastest time scale (ρ s <= 0.25, about 15 terms),
so this is exact to rounding and costs a few array products however many points are
asked for. Where ρ s > 2 it falls back to ``expm``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..control.base import Law
from .dop853 import Dop853Table
from .linear import expm, spectral_radius2

__all__ = ["Segment"]


@dataclass
class Segment:
    """One stretch of the solution with a single plant region and a dense evaluator.

    The grid ``t`` partitions the segment into intervals; on interval j the state is
    ``expm(A (t − t_j)) z_j`` for a linear segment (``A`` set), or the ODE solution
    ``sol`` for a nonlinear one.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Grid times [s].
    z : ndarray, shape (n, k)
        Grid states; columns 0 and 1 are x [m] and ẋ [m/s].
    A : ndarray or None
        Augmented system matrix of a linear segment.
    sol : callable or None
        Dense solution ``sol(t) -> array (2, m)`` of a nonlinear segment.
    ke, be : float
        Contact force F_e = ke x + be ẋ in this segment [N/m], [N·s/m].
    contact : bool
        Physical contact (x > 0) throughout.
    law : Law or None
        Continuous control law (command = law); ``None`` for a held command (sampled),
        whose value is ``z[:, 2]``.
    mode, damping : ndarray, shape (n,)
        Controller mode and virtual damping b_v [N·s/m] held on each interval
        (sampled control); for continuous control they follow from ``law``.
    command : ndarray or None
        F_c [N] held on each interval when the held input ``z[:, 2]`` is not F_c
        (velocity mode, where it is the velocity reference or the acceleration).
    propagator : callable or None
        Closed form ``propagator(z, dt) -> z`` (vectorised over rows) equal to
        ``expm(A dt) z``, used instead of the matrix exponential when given.
    """

    t: np.ndarray
    z: np.ndarray
    ke: float
    be: float
    contact: bool
    A: np.ndarray | None = None
    sol: object | None = None
    law: Law | None = None
    mode: np.ndarray | None = None
    damping: np.ndarray | None = None
    command: np.ndarray | None = None
    propagator: object | None = None
    _rho: float | None = field(default=None, init=False, repr=False, compare=False)
    _rows: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    _table: object = field(default=None, init=False, repr=False, compare=False)
    tabled = True   #: False: :meth:`state` calls ``sol`` itself (the reference path of the benchmarks)

    @property
    def t0(self) -> float:
        return float(self.t[0])

    @property
    def t1(self) -> float:
        return float(self.t[-1])

    # ---- dense evaluation -------------------------------------------------------
    def _interval(self, t: np.ndarray) -> np.ndarray:
        j = np.searchsorted(self.t, t, side="right") - 1
        return np.clip(j, 0, len(self.t) - 2 if len(self.t) > 1 else 0)

    def __getstate__(self) -> dict:
        """Pickled without the cached :meth:`dop853` table (rebuilt from ``sol``)."""
        return {**self.__dict__, "_table": None}

    def dop853(self) -> Dop853Table | None:
        """``sol`` as a :class:`~semidamp.sim.dop853.Dop853Table` (cached; bit for bit ``sol``), or None."""
        if not self.tabled or self.sol is None:
            return None
        if self._table is None:                  # False: sol is not made of DOP853 steps
            self._table = Dop853Table.from_solutions([self.sol]) or False
        return self._table or None

    def taylor_order(self, span: float) -> int | None:
        """Terms of the Taylor series of ``expm(A s)`` that reach rounding for |s| <= span [s].

        None for a nonlinear segment, or where ρ·span > 2 (ρ the spectral radius of the
        dynamic block [1/s]: x, ẋ and a law's internal state), where the series would
        need too many terms.
        """
        if self.A is None:
            return None
        if self._rho is None:
            n = 2 if self.law is None or self.law.state is None else 2 + self.law.state.size
            self._rho = (spectral_radius2(self.A) if n == 2 else
                         float(np.max(np.abs(np.linalg.eigvals(self.A[:n, :n])))))  # with the law's ξ
        rs = self._rho * float(span)
        if not rs <= 2.0:
            return None
        k, term = 0, 1.0
        while term > 1e-18:
            k += 1
            term *= rs / k
        return max(k, self.A.shape[0]) + 1

    def state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x [m], ẋ [m/s] and the held input (or NaN) at arbitrary times [s] in the segment."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.A is None:
            tab = self.dop853()
            y = tab(t).T if tab else np.asarray(self.sol(t)).reshape(2, -1)
            return y[0], y[1], np.full(t.shape, np.nan)
        j = self._interval(t)
        s = t - self.t[j]
        order = self.taylor_order(np.max(np.abs(s))) if len(s) else 1
        if self.propagator is not None:
            zs = self.propagator(self.z[j], s)
        elif order is not None:                  # Σ (A s)^k z_j / k!, term by term
            zs = self.z[j].astype(float)
            term, At = zs.copy(), self.A.T
            for k in range(1, order + 1):
                term = (term @ At) * (s / k)[:, None]
                zs += term
        else:
            zs = np.array([expm(self.A * si) @ self.z[ji] for si, ji in zip(s, j)]).reshape(len(t), -1)
        return zs[:, 0], zs[:, 1], self._third(zs)

    def _third(self, z: np.ndarray) -> np.ndarray:
        """The held input (sampled), C ξ (a law with internal state) or NaN, per row of z."""
        law = self.law
        if law is None:
            return z[:, 2]
        if law.state is not None:
            n = law.state.size
            return z[:, 2:2 + n] @ np.asarray(law.state.C, dtype=float)
        return np.full(len(z), np.nan)

    def series(self, j: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Taylor coefficients of x [m] and ẋ [m/s] on grid intervals ``j`` in u = (t − t_j)/Δt_j.

        Returns arrays ``(cx, cv)`` of shape (len(j), K+1) with x(t_j + u Δt_j) =
        Σ_k cx[:, k] u^k for u in [0, 1]; None for a nonlinear segment or where the
        series would be too long (see :meth:`taylor_order`).
        """
        j = np.asarray(j, dtype=int)
        dt = self.t[j + 1] - self.t[j]
        order = self.taylor_order(float(dt.max())) if len(j) else self.A.shape[0] + 1
        if order is None:
            return None
        rows = self._taylor_rows(order)
        powers = np.empty((len(j), order + 1))
        powers[:, 0] = 1.0
        powers[:, 1:] = dt[:, None]
        np.cumprod(powers, axis=1, out=powers)
        z = self.z[j]
        return (z @ rows[0]) * powers, (z @ rows[1]) * powers

    def at_fractions(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """x [m] and ẋ [m/s] at fractions u of every grid interval, shape (len(u), n − 1).

        A few matrix products for all intervals: the series is summed once for the
        common interval length h (that of the middle interval), and an interval of
        length h(1 + ε) is corrected to first order in ε (error ~ (ε h)², below
        rounding for |ε| <= 1e-6, which covers the rounding spread of a grid
        t₀ + k h); other lengths are summed exactly. None where :meth:`series` is.
        """
        u = np.asarray(u, dtype=float)
        dt = self.t[1:] - self.t[:-1]
        if len(dt) == 0:
            return np.zeros((len(u), 0)), np.zeros((len(u), 0))
        h = float(dt[len(dt) // 2])
        order = self.taylor_order(max(float(dt.max()), h))
        if order is None or h <= 0.0:
            return None
        rows = self._taylor_rows(order)
        s = u * h
        pw = np.vander(s, order + 1, increasing=True)                      # (q, K+1)
        acc_rows = rows[1][:, 1:] * np.arange(1, order + 1)                 # d ẋ/ds coefficients
        zt = self.z[:-1].T
        x, v, a = (pw @ rows[0].T) @ zt, (pw @ rows[1].T) @ zt, (pw[:, :-1] @ acc_rows.T) @ zt
        eps = dt / h - 1.0
        es = s[:, None] * eps
        x += es * v
        v += es * a
        far = np.flatnonzero(np.abs(eps) > 1e-6)
        if len(far):
            cx, cv = self.series(far)
            up = np.vander(u, cx.shape[1], increasing=True)
            x[:, far], v[:, far] = up @ cx.T, up @ cv.T
        return x, v

    def _taylor_rows(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Rows 0 and 1 of A^k / k!, k = 0..order, as (m, order + 1) arrays (cached)."""
        rows = self._rows.get(order)
        if rows is None:
            m = self.A.shape[0]
            r = np.zeros((order + 1, 2, m))
            r[0, 0, 0] = r[0, 1, 1] = 1.0
            for k in range(1, order + 1):
                r[k] = r[k - 1] @ self.A / k
            rows = self._rows[order] = (r[:, 0, :].T.copy(), r[:, 1, :].T.copy())
        return rows

    def outputs(self, t, x, v, held=None, j=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Contact force F_e [N], command F_c [N] and b_v [N·s/m] at given states; for a
        law with internal state, ``held`` is its part C ξ of the command."""
        t, x, v = (np.asarray(a, dtype=float) for a in (t, x, v))
        force = self.ke * x + self.be * v
        if self.law is not None:
            law = self.law
            bv = law.damping(x)
            cmd = law.evaluate(t, x, v, force)      # eq. (3)/(9), on arrays
            if law.state is not None:
                cmd = cmd + np.asarray(held, dtype=float)
            return force, cmd, bv
        if j is None:
            j = self._interval(t)
        if self.command is not None:
            return force, self.command[j], self.damping[j]
        return force, np.asarray(held, dtype=float), self.damping[j]

    def sample(self, t) -> dict[str, np.ndarray]:
        """Every output at arbitrary times [s] inside the segment (SI units)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        x, v, held = self.state(t)
        f, c, b = self.outputs(t, x, v, held)
        return {"t": t, "x": x, "xdot": v, "force": f, "command": c, "damping": b}

    def grid_outputs(self) -> dict[str, np.ndarray]:
        """Every output at the grid points (the rows of the result), SI units."""
        n = len(self.t)
        x, v = self.z[:, 0], self.z[:, 1]
        held = self._third(self.z) if self.law is None or self.law.state is not None else None
        j = np.minimum(np.arange(n), max(n - 2, 0))
        f, c, b = self.outputs(self.t, x, v, held, j)
        mode = np.full(n, self.law.mode) if self.law is not None else self.mode[j]
        return {"t": self.t, "x": x, "xdot": v, "force": f, "command": c, "mode": mode,
                "in_contact": np.full(n, self.contact),
                "damping": b if np.ndim(b) else np.full(n, float(b))}
