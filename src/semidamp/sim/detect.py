"""An unknown surface in continuous time: force detection as events of the one engine.

The continuous counterpart of :class:`~semidamp.control.detection.ContactDetector`. In a
contact region the force F = k_e x + b_e ẋ (0 out of contact) is linear in the closed-loop
state, so each threshold is an affine guard of :class:`~semidamp.sim.engine.Switching`
and its crossing is located exactly on the region's dense solution:

- detected free, in contact: the guards ``F_on`` (F = F_on) and ``F_off`` (F = F_off);
  ``F_on+`` declares contact, ``F_off+`` (F rising through F_off) records the latch
  candidate x_l (the last x with F <= F_off: the sampled rule in continuous time);
- detected contact: the guard ``F_off``; ``F_off-`` declares the release;
- at a touch (the region's piece changes from F = 0 to k_e x + b_e ẋ) F jumps to b_e ẋ:
  x_l is the touch (F was 0 just before), and contact is declared there when the jump
  reaches F_on; where the contact ends (F jumps to 0 <= F_off) a detected contact is
  released.

No debounce (see :mod:`semidamp.control.detection`). The controller's law between the
events is its detected mode's (``mode_guards()``, ``mode_law(signs)``), the return to free
motion a ramp that ends at a timed stop (``blend_end``).
"""

from __future__ import annotations

from ..guards import Guard

__all__ = ["EventDetection"]


class EventDetection:
    """Drives a :class:`~semidamp.control.detection.DetectedController` from located events.

    Parameters
    ----------
    controller : DetectedController
    """

    def __init__(self, controller) -> None:
        self.ctrl = controller
        self.on, self.off = controller.detector.threshold, controller.detector.release
        self.piece = (0.0, 0.0)

    def guards(self, piece=None) -> tuple[Guard, ...]:
        """The mode's guards and, in a contact region, the force thresholds in its (k, b)."""
        ke, be = self.piece if piece is None else piece
        g = tuple(self.ctrl.mode_guards())
        if ke == 0.0 and be == 0.0:
            return g                                             # F = 0: no threshold can be crossed
        off = Guard(ke, be, -self.off, "F_off")
        if self.ctrl.in_contact:
            return g + (off,)
        return g + (Guard(ke, be, -self.on, "F_on"), off)

    def law(self, signs):
        """The detected mode's law in the region ``signs`` (of :meth:`guards`, in order)."""
        return self.ctrl.mode_law(signs)

    @property
    def stop(self) -> float:
        """The next timed stop [s]: the end of a running ramp (inf when none)."""
        return self.ctrl.blend_end

    def start(self, sw, t: float, x: float, xdot: float, xi) -> None:
        """Take the initial region: in contact with F >= F_on, contact is declared at t."""
        self.piece = sw.piece()
        ke, be = self.piece
        if (ke or be) and ke * x + be * xdot >= self.on:
            self.ctrl.declare(t, "contact", x, xdot, ke * x + be * xdot, xi)
        sw.regroup(self.guards(), x, xdot)

    def event(self, sw, t: float, x: float, xdot: float, xi) -> None:
        """After the engine's latest event at (t [s], x [m], ẋ [m/s]) with ξ: decide, then
        give the engine the new mode's guards."""
        old, new = self.piece, sw.piece()
        self.piece = new
        ke, be = new
        force = ke * x + be * xdot
        was, now = old != (0.0, 0.0), new != (0.0, 0.0)
        ctrl = self.ctrl
        if now and not was:                                      # a touch: F jumps from 0 to b_e ẋ
            ctrl.detector.quiet_x = x
            if not ctrl.in_contact and force >= self.on:
                ctrl.declare(t, "contact", x, xdot, force, xi)
        elif was and not now:                                    # contact ends: F jumps to 0
            if ctrl.in_contact:
                ctrl.declare(t, "release", x, xdot, 0.0, xi)
        else:
            kind = sw.events[-1].kind
            if kind == "F_on+" and not ctrl.in_contact:
                ctrl.declare(t, "contact", x, xdot, force, xi)
            elif kind == "F_off+" and not ctrl.in_contact:
                ctrl.detector.quiet_x = x
            elif kind == "F_off-" and ctrl.in_contact:
                ctrl.declare(t, "release", x, xdot, force, xi)
        sw.regroup(self.guards(), x, xdot)
