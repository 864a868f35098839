"""The simulator's result: output arrays, events, and the dense solution behind them.

The dense solution is a list of :class:`~semidamp.sim.segment.Segment` (its own module,
re-exported here); :func:`assemble` concatenates their grids into a :class:`SimResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..results import Event, Log
from .segment import Segment

__all__ = ["Event", "Segment", "SimResult", "gauss_legendre", "assemble"]


def gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes in [0, 1] and weights (summing to 1) of Gauss–Legendre quadrature."""
    n, w = np.polynomial.legendre.leggauss(order)
    return (n + 1.0) / 2.0, w / 2.0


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
        Other counters of the run, e.g. ``sensor_dropouts`` (dropped samples per channel)
        and ``estimator_constraints`` (the learner's bounds and their activity,
        :attr:`~semidamp.estimation.base.EstimatorBase.constraints`; None without one).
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

    def to_log(self) -> Log:
        """This run as a :class:`~semidamp.results.Log`, with the dense solution attached
        (the estimator's columns only when an estimator ran)."""
        lens = [len(s.t) for s in self.segments]
        est = {} if self.known_environment else {"k_hat": self.k_hat, "b_hat": self.b_hat, "x_fd": self.x_fd}
        return Log(t=self.t, x=self.x, xdot=self.xdot, force=self.force, command=self.command, mode=self.mode,
                   in_contact=self.in_contact, damping=self.damping, force_desired=self.force_desired,
                   events=self.contact_events, piece=np.repeat(np.arange(len(lens)), lens), dense=self, **est)

    def to_columns(self) -> dict[str, np.ndarray]:
        """The log columns ``t,x,xdot,force,command,mode,in_contact`` (SI units)."""
        return {"t": self.t, "x": self.x, "xdot": self.xdot, "force": self.force,
                "command": self.command, "mode": self.mode, "in_contact": self.in_contact.astype(int)}


def assemble(segments: list[Segment], events: list[Event], success: bool, message: str,
             force_desired: float, scenario=None) -> SimResult:
    """Concatenate segment grids into the output arrays of a :class:`SimResult`.

    Parameters
    ----------
    segments : list of Segment
        The dense solution, in time order.
    events : list of Event
        Located events in time order.
    success : bool
        False when the run stopped early.
    message : str
        Why it stopped (``"completed"`` otherwise).
    force_desired : float
        F_d [N].
    scenario : Scenario, optional
    """
    keys = ("t", "x", "xdot", "force", "command", "mode", "in_contact", "damping")
    grids = [seg.grid_outputs() for seg in segments]
    arr = {k: (np.concatenate([g[k] for g in grids]) if grids else np.zeros(0)) for k in keys}
    return SimResult(t=arr["t"], x=arr["x"], xdot=arr["xdot"], force=arr["force"],
                     command=arr["command"], mode=arr["mode"].astype(int),
                     in_contact=arr["in_contact"].astype(bool), damping=arr["damping"].astype(float),
                     events=events, segments=segments, success=success, message=message,
                     force_desired=force_desired, scenario=scenario)
