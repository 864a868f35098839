"""Pieces shared by every loop: guard sets, event records, the divergence message and
the sample buffer (the event engine itself is :mod:`semidamp.sim.engine`)."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np

from ..guards import SURFACE, Guard
from .result import Event

__all__ = ["GuardSet", "snap", "event_record", "diverged", "RowBuffer", "sampler"]


@dataclass
class GuardSet:
    """The union of contact and controller guards, with index maps back to each owner.

    The surface guard is shared: it is both the contact boundary (eq. 2) and the
    controller's mode switch (eq. 3).
    """

    guards: list[Guard]
    contact_index: tuple[int, ...]
    controller_index: tuple[int, ...]

    @classmethod
    def build(cls, contact_guards, controller_guards) -> "GuardSet":
        guards = list(contact_guards)
        cidx = tuple(range(len(guards)))
        kidx = []
        for g in controller_guards:
            if g in guards:
                kidx.append(guards.index(g))
            else:
                guards.append(g)
                kidx.append(len(guards) - 1)
        return cls(guards, cidx, tuple(kidx))

    def carry_signs(self, old: "GuardSet", signs, x: float, xdot: float) -> list[int]:
        """Signs for this (rebuilt) set: a guard also in ``old`` keeps its sign, a new
        one takes the sign of its value at the state."""
        out = []
        for g in self.guards:
            out.append(signs[old.guards.index(g)] if g in old.guards else g.sign(x, xdot))
        return out

    def initial_signs(self, x: float, xdot: float) -> list[int]:
        """Sign of every guard at a state (+1 where g > 0). A state exactly on a guard
        takes the side it moves into (the sign of ġ for a position guard), so a run that
        starts on the surface moving away is not in contact; at rest it is (+1)."""
        out = []
        for g in self.guards:
            val = g.value(x, xdot)
            if val == 0.0 and g.cv == 0.0 and g.cx * xdot < 0.0:
                out.append(-1)
            else:
                out.append(1 if val >= 0.0 else -1)
        return out

    def split(self, signs) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """The contact model's and the controller's signs, each in its own guard order."""
        return tuple(signs[i] for i in self.contact_index), tuple(signs[i] for i in self.controller_index)


def snap(guard: Guard, x: float, xdot: float) -> tuple[float, float]:
    """Project a located event state onto the guard (changes it by the location error only).

    Guards with a dead band are left as located (just past the band edge).
    """
    if guard.band > 0.0:
        return x, xdot
    if guard.cv == 0.0:
        return 0.0 - guard.c0 / guard.cx, xdot
    return x, -(guard.cx * x + guard.c0) / guard.cv


def event_record(guard: Guard, new_sign: int, t: float, x: float, xdot: float, residual: float) -> Event:
    """The :class:`Event` of crossing ``guard`` into the side ``new_sign``."""
    if guard == SURFACE:
        kind = "contact" if new_sign > 0 else "release"
    else:
        kind = f"{guard.name}{'+' if new_sign > 0 else '-'}"
    return Event(t=t, kind=kind, x=x, xdot=xdot, residual=residual)


def too_many_rows(rows: float, step: float) -> str | None:
    """The failure message when a run's output grid would exceed the stated limit
    (:data:`~semidamp.config.validation.MAX_PERIODS` rows), else None: ``rows`` is the
    estimate, ``step`` [s] the grid step its fastest time scale asks for."""
    from ..config.validation import MAX_PERIODS
    if rows <= MAX_PERIODS:
        return None
    return (f"needs about {rows:.3g} output samples (its fastest time scale asks for a step of {step:.3g} s); "
            f"at most {MAX_PERIODS:g} (a stated limit on the work of one run)")


#: DOP853 steps one continuous run may take (a stated limit on the work of one run): a
#: step costs ~0.2 ms in Python with its dense output, so 5e4 steps bound the solver's
#: work at about 10 s; ``make demo``'s continuous runs need at most 803.
MAX_SOLVER_STEPS = 5e4


def too_many_steps(steps: float, max_step: float) -> str | None:
    """The failure message when a run's DOP853 regions would need more than
    :data:`MAX_SOLVER_STEPS` steps, else None: ``steps`` is the estimate (the steps
    taken so far plus the rest of the run at ``max_step``, the step cap [s] that the
    current region's fastest time scale sets)."""
    if steps <= MAX_SOLVER_STEPS:
        return None
    return (f"needs about {steps:.3g} DOP853 steps (its fastest time scale caps a step at {max_step:.3g} s); "
            f"at most {MAX_SOLVER_STEPS:g} (a stated limit on the work of one run)")


def diverged(t: float, limit: float) -> str:
    """The failure message of a run whose |x| left ``sim.divergence_limit``."""
    return f"diverged at t={t:.6g} s (|x| > {limit:g} m)"


class RowBuffer:
    """The samples of an open segment: Python tuples in the hot loop (``append`` is the
    list's own), packed into a float array every :attr:`CHUNK` rows by :meth:`pack`, so
    a long run holds 8 bytes per value rather than a Python float object each.

    Parameters
    ----------
    width : int
        Values per row.
    """

    #: Rows kept as Python tuples before they are packed.
    CHUNK = 1 << 16

    def __init__(self, width: int) -> None:
        self.width = width
        self.rows: list[tuple] = []
        self.append = self.rows.append
        self._chunks: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self.rows) + sum(len(c) for c in self._chunks)

    def pack(self) -> None:
        """Move the Python rows into a float array."""
        rows = self.rows
        if rows:
            w = self.width
            self._chunks.append(np.fromiter(chain.from_iterable(rows), float, count=w * len(rows)).reshape(-1, w))
            rows.clear()

    def last(self) -> tuple:
        """The last row."""
        return self.rows[-1] if self.rows else tuple(self._chunks[-1][-1])

    def replace_last(self, row: tuple) -> None:
        """Overwrite the last row."""
        if self.rows:
            self.rows[-1] = row
        else:
            self._chunks[-1][-1] = row

    def array(self) -> np.ndarray:
        """Every row as one float array of shape (n, width)."""
        self.pack()
        if not self._chunks:
            return np.zeros((0, self.width))
        if len(self._chunks) > 1:
            self._chunks = [np.concatenate(self._chunks)]
        return self._chunks[0]


def sampler(sensors, learning, law, period: float):
    """``f(t, x, ẋ, k, b) -> command``: what every sampled loop does at a sample —
    measure F = k x + b ẋ and the state through the sensors, feed the learner when the
    *measured* x >= 0 (the controller's own contact decision, eq. 3: a robot's PC knows
    nothing else), then evaluate the law (a function of (t, x, ẋ, F), e.g.
    :func:`~semidamp.control.base.law_function`) on the measurement. The robot runner
    does the same (:mod:`semidamp.robot.runner`)."""
    ideal, learns, read = sensors.ideal, learning.active, sensors.read
    observe = learning.observe

    def sample(t, x, v, ke, be):
        F = ke * x + be * v
        xm, vm, Fm = (x, v, F) if ideal else read(t, x, v, F, period)
        if learns:
            observe(t, xm, vm, Fm, xm >= 0.0)
        return law(t, xm, vm, Fm)
    return sample
