"""Pieces shared by the continuous and the sampled loop: guard sets and event records."""

from __future__ import annotations

from dataclasses import dataclass

from ..control.base import SURFACE, Guard
from .result import Event

__all__ = ["GuardSet", "snap", "event_record"]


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

    def initial_signs(self, x: float, xdot: float) -> list[int]:
        """Sign of every guard at a state (+1 where g >= 0)."""
        return [g.sign(x, xdot) for g in self.guards]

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
