"""The simulator's result: output arrays, events, and the dense solution behind them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import polynomial as P

from ..control.base import Law
from .linear import expm

__all__ = ["Event", "Segment", "SimResult", "gauss_legendre", "assemble"]


@dataclass(frozen=True)
class Event:
    """A located switching event.

    Parameters
    ----------
    t : float
        Time [s].
    kind : str
        ``"contact"`` / ``"release"`` for the surface; otherwise the guard's name with
        ``"+"``/``"-"`` for the direction of crossing.
    x, xdot : float
        State at the event [m], [m/s] (after snapping onto the guard).
    residual : float
        Guard value at the located time before snapping (|x(t_e)| for the surface) [m].
    """

    t: float
    kind: str
    x: float
    xdot: float
    residual: float = 0.0


def gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes in [0, 1] and weights (summing to 1) of Gauss–Legendre quadrature."""
    n, w = np.polynomial.legendre.leggauss(order)
    return (n + 1.0) / 2.0, w / 2.0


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

    def state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, ẋ and the held input (or NaN) at arbitrary times inside the segment."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.A is None:
            y = np.asarray(self.sol(t)).reshape(2, -1)
            return y[0], y[1], np.full(t.shape, np.nan)
        j = self._interval(t)
        if self.propagator is not None:
            zs = self.propagator(self.z[j], t - self.t[j])
            return zs[:, 0], zs[:, 1], (zs[:, 2] if self.law is None else np.full(t.shape, np.nan))
        zs = np.empty((len(t), self.z.shape[1]))
        for i, (ti, ji) in enumerate(zip(t, j)):
            zs[i] = expm(self.A * (ti - self.t[ji])) @ self.z[ji]
        return zs[:, 0], zs[:, 1], (zs[:, 2] if self.law is None else np.full(t.shape, np.nan))

    def outputs(self, t, x, v, held=None, j=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Contact force F_e [N], command F_c [N] and b_v [N·s/m] at given states."""
        t, x, v = (np.asarray(a, dtype=float) for a in (t, x, v))
        force = self.ke * x + self.be * v
        if self.law is not None:
            law = self.law
            bv = law.damping(x)
            cmd = (P.polyval(t, law.offset) + law.kx * x + law.kv * v + law.kF * force - bv * v)
            return force, cmd, bv
        if j is None:
            j = self._interval(t)
        if self.command is not None:
            return force, self.command[j], self.damping[j]
        return force, np.asarray(held, dtype=float), self.damping[j]

    def sample(self, t) -> dict[str, np.ndarray]:
        """Every output at arbitrary times inside the segment."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        x, v, held = self.state(t)
        f, c, b = self.outputs(t, x, v, held)
        return {"t": t, "x": x, "xdot": v, "force": f, "command": c, "damping": b}

    def gauss_nodes(self, order: int = 5) -> dict[str, np.ndarray]:
        """All outputs at Gauss–Legendre nodes of every grid interval, with weights [s].

        Linear segments reuse one matrix exponential per (interval length, node), so
        this costs a handful of ``expm`` calls however long the segment is.
        """
        nodes, weights = gauss_legendre(order)
        if len(self.t) < 2:
            empty = np.zeros(0)
            return {"t": empty, "w": empty, "x": empty, "xdot": empty, "force": empty,
                    "command": empty, "damping": empty, "interval": empty.astype(int)}
        dt = np.diff(self.t)
        j = np.repeat(np.arange(len(dt)), order)
        frac = np.tile(nodes, len(dt))
        tn = self.t[j] + frac * dt[j]
        wn = np.tile(weights, len(dt)) * dt[j]
        if self.A is None or self.propagator is not None:
            x, v, held = self.state(tn)
        else:
            zs = np.empty((len(tn), self.z.shape[1]))
            keys = np.round(dt / max(dt.max(), 1e-300), 12)
            for key in np.unique(keys):
                sel_int = np.flatnonzero(keys == key)
                length = dt[sel_int[0]]
                for k, nd in enumerate(nodes):
                    E = expm(self.A * (nd * length))
                    rows = sel_int * order + k
                    zs[rows] = self.z[sel_int] @ E.T
            x, v = zs[:, 0], zs[:, 1]
            held = zs[:, 2] if self.law is None else None
        f, c, b = self.outputs(tn, x, v, held, j)
        return {"t": tn, "w": wn, "x": x, "xdot": v, "force": f, "command": c, "damping": b,
                "interval": j}


@dataclass
class SimResult:
    """Outcome of :func:`semidamp.simulate`.

    Attributes
    ----------
    t, x, xdot, force, command, mode, in_contact, damping : ndarray
        Output grid [s], position [m], velocity [m/s], contact force F_e [N], command
        F_c [N], controller mode (0 free, 1 contact), physical contact (x > 0) and
        virtual damping b_v [N·s/m]. At an event the time appears twice (left and
        right limits), so jumps are drawn as jumps.
    events : list of Event
        Located events in time order (surface events are ``"contact"``/``"release"``).
    segments : list of Segment
        The dense solution behind the arrays, for exact metrics.
    success : bool
        False when the run stopped early (divergence, too many events).
    message : str
    force_desired : float
        F_d [N] of the run.
    scenario : Scenario
    extras : dict
        Other counters of the run, e.g. ``sensor_dropouts`` (dropped samples per channel).
    """

    t: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    force: np.ndarray
    command: np.ndarray
    mode: np.ndarray
    in_contact: np.ndarray
    damping: np.ndarray
    events: list[Event]
    segments: list[Segment]
    success: bool
    message: str
    force_desired: float
    scenario: object = None
    extras: dict = field(default_factory=dict)

    #: Estimator samples: times [s], k̂ [N/m], b̂ [N·s/m], its own converged flag, and
    #: the x_fd [m] used from then on. Empty for the known environment.
    est_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    est_k: np.ndarray = field(default_factory=lambda: np.zeros(0))
    est_b: np.ndarray = field(default_factory=lambda: np.zeros(0))
    est_converged: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    est_x_fd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: k̂, b̂ [N/m, N·s/m] and x_fd [m] in force at each output time (the true values
    #: for a known environment; k₀, b₀ before the first sample).
    k_hat: np.ndarray = field(default_factory=lambda: np.zeros(0))
    b_hat: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_fd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: True when no estimator ran (``estimator.method = none``).
    known_environment: bool = True

    def set_estimates(self, log, known=None) -> None:
        """Store the estimator log and derive the held k_hat, b_hat and x_fd arrays."""
        scn = self.scenario
        if known is not None:
            self.known_environment = True
            n = len(self.t)
            self.k_hat, self.b_hat = np.full(n, known[0]), np.full(n, known[1])
            self.x_fd = np.full(n, self.force_desired / known[0])
            return
        self.known_environment = False
        arr = np.array([r for r in log], dtype=float).reshape(-1, 5)
        self.est_t, self.est_k, self.est_b = arr[:, 0], arr[:, 1], arr[:, 2]
        self.est_converged, self.est_x_fd = arr[:, 3].astype(bool), arr[:, 4]
        p = scn.estimator
        k0 = max(p.k0, p.k_min)
        j = np.searchsorted(self.est_t, self.t, side="right") - 1
        have = j >= 0
        jj = np.clip(j, 0, None)
        self.k_hat = np.where(have, self.est_k[jj] if len(arr) else 0.0, p.k0)
        self.b_hat = np.where(have, self.est_b[jj] if len(arr) else 0.0, p.b0)
        self.x_fd = np.where(have, self.est_x_fd[jj] if len(arr) else 0.0, self.force_desired / k0)

    def sample(self, t) -> dict[str, np.ndarray]:
        """Every output at arbitrary times on the dense solution (right limits at jumps)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        starts = np.array([s.t0 for s in self.segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        out = {k: np.empty(len(t)) for k in ("x", "xdot", "force", "command", "damping")}
        for i in np.unique(idx):
            sel = idx == i
            d = self.segments[i].sample(t[sel])
            for k in out:
                out[k][sel] = d[k]
        out["t"] = t
        return out

    @property
    def contact_events(self) -> list[Event]:
        """Only the surface events (``contact`` and ``release``)."""
        return [e for e in self.events if e.kind in ("contact", "release")]

    def to_columns(self) -> dict[str, np.ndarray]:
        """The log columns ``t,x,xdot,force,command,mode,in_contact`` (SI units)."""
        return {"t": self.t, "x": self.x, "xdot": self.xdot, "force": self.force,
                "command": self.command, "mode": self.mode, "in_contact": self.in_contact.astype(int)}


def assemble(segments: list[Segment], events: list[Event], success: bool, message: str,
             force_desired: float, scenario=None) -> SimResult:
    """Concatenate segment grids into the output arrays of a :class:`SimResult`."""
    cols: dict[str, list[np.ndarray]] = {k: [] for k in
                                         ("t", "x", "xdot", "force", "command", "mode", "in_contact", "damping")}
    for seg in segments:
        x, v = seg.z[:, 0], seg.z[:, 1]
        held = seg.z[:, 2] if seg.law is None else None
        f, c, b = seg.outputs(seg.t, x, v, held, np.arange(len(seg.t)).clip(0, max(len(seg.t) - 2, 0)))
        mode = (np.full(len(seg.t), seg.law.mode) if seg.law is not None
                else seg.mode[np.arange(len(seg.t)).clip(0, max(len(seg.t) - 2, 0))])
        for key, val in (("t", seg.t), ("x", x), ("xdot", v), ("force", f), ("command", c),
                         ("mode", mode), ("in_contact", np.full(len(seg.t), seg.contact)),
                         ("damping", np.broadcast_to(b, seg.t.shape))):
            cols[key].append(np.asarray(val))
    arr = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in cols.items()}
    return SimResult(t=arr["t"], x=arr["x"], xdot=arr["xdot"], force=arr["force"],
                     command=arr["command"], mode=arr["mode"].astype(int),
                     in_contact=arr["in_contact"].astype(bool), damping=arr["damping"].astype(float),
                     events=events, segments=segments, success=success, message=message,
                     force_desired=force_desired, scenario=scenario)
