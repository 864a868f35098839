"""Contact with an unknown surface: detection by force, the latched surface, and the switch back.

:class:`ContactDetector` declares contact after ``debounce`` consecutive samples with
F >= F_on and release after ``debounce`` consecutive samples with F <= F_off < F_on
(hysteresis); its trigger delay after the first sample over F_on is ``debounce − 1``
samples. At contact it latches the surface x_l: the last x at which the force was still
at or below F_off before the run that triggered (so x_l is at most one sample's travel,
or F_off/k, past the true surface), or the run's first x when there was none.

:class:`DetectedController` runs a free-motion law and a contact law (any kind's) on
that decision instead of on x >= 0 (eq. 3's switch): at contact it places the contact
law at the surface (x_fd = x_s + F_d/k̂ for eq. 9, the reference of the admittance),
with x_s = x_l, or the learner's x_s once it has one
(:class:`~semidamp.control.surface_fit.OffsetLS`). At a release it goes back to free
motion without a jump in the command: at the release sample it sends the contact law's
value, then F_c = F_c,free + Δ (1 − j/N) over N = ``blend`` samples, Δ the difference of
the two laws at the release. At contact it switches at once, as eq. (3) does at x = 0.

In continuous time (``controller.period = 0``) the same decisions are events located by
the one event engine (:mod:`semidamp.sim.detect`), and the controller takes them through
:meth:`DetectedController.declare`: contact where F reaches F_on (or at the touch, when the
jump b_e·v there reaches it), release where F falls to F_off (or where the contact ends),
the latch x_l at the last upward crossing of F_off (or the touch). Debounce 0: the
continuous loop's controller reads the force exactly (noise reaches only the estimator),
so a crossing of F_on is a contact, never a spike of sampled noise, which is all a debounce
rejects; a debounce time would only delay the decision. Hysteresis stays: it keeps a
force resting near one threshold from switching back and forth. The blend over N samples
becomes a linear ramp over ``blend_time`` τ_b: F_c = F_c,free + Δ (1 − (t − t_r)/τ_b) for
t_r <= t < t_r + τ_b (``mode_law``; the loop ends the ramp by a timed stop at t_r + τ_b).

The modes themselves are described (``guards()``, ``law()``: the same laws switched at
x = 0, the true surface, where the detector latches it up to one sample's travel, or F_off/k_e
in continuous time) for the stability analysis.
"""

from __future__ import annotations

import math

from .base import Command, Law, Measurement
from .stateful import compile_law, region_advance, region_output, region_signs
from .switched import switched

__all__ = ["ContactDetector", "DetectedController"]


class ContactDetector:
    """Force threshold with hysteresis and debounce (see the module).

    Parameters
    ----------
    threshold, release, debounce : float, float, int
        F_on [N], F_off [N] and the samples a condition must hold, as the ``detection``
        section states them (:class:`~semidamp.config.baselines.DetectionParams`).
    """

    def __init__(self, threshold: float, release: float, debounce: int) -> None:
        if not (threshold > 0 and 0 <= release < threshold):
            raise ValueError(f"need 0 <= release < threshold (got threshold={threshold!r}, release={release!r})")
        if not (isinstance(debounce, int) and debounce >= 1):
            raise ValueError(f"debounce={debounce!r}: must be an integer >= 1")
        self.threshold, self.release, self.debounce = float(threshold), float(release), debounce
        self.reset()

    def reset(self) -> None:
        """Free, nothing latched."""
        self.in_contact = False
        self.count = 0
        self.quiet_x: float | None = None
        self.run_x: float | None = None
        self.latched: float | None = None
        #: (t [s], "contact" | "release", x [m]) per detection.
        self.events: list[tuple[float, str, float]] = []

    def update(self, t: float, x: float, force: float) -> str | None:
        """Take one sample; returns ``"contact"`` or ``"release"`` when one is declared."""
        if not self.in_contact:
            if force >= self.threshold:
                if self.count == 0:
                    self.run_x = x
                self.count += 1
                if self.count >= self.debounce:
                    self.in_contact, self.count = True, 0
                    if self.latched is None:
                        self.latched = self.quiet_x if self.quiet_x is not None else self.run_x
                    self.events.append((t, "contact", x))
                    return "contact"
            else:
                self.count = 0
                if force <= self.release:
                    self.quiet_x = x
            return None
        if force <= self.release:
            self.count += 1
            if self.count >= self.debounce:
                self.in_contact, self.count = False, 0
                self.quiet_x = x
                self.events.append((t, "release", x))
                return "release"
        else:
            self.count = 0
        return None

    def declare(self, t: float, kind: str, x: float) -> None:
        """A decision located in continuous time (no debounce, see the module): ``kind`` is
        ``"contact"`` (latching :attr:`quiet_x`, or x without one) or ``"release"``."""
        self.count = 0
        self.in_contact = kind == "contact"
        if self.in_contact:
            if self.latched is None:
                self.latched = self.quiet_x if self.quiet_x is not None else x
        else:
            self.quiet_x = x
        self.events.append((t, kind, x))


class DetectedController:
    """A free and a contact law switched by :class:`ContactDetector` (see the module).

    Parameters
    ----------
    free : PiecewiseController
        The free-motion law (it may have guards of its own).
    contact : PiecewiseController
        The contact law; ``set_surface(x_s)`` and ``set_stiffness(k)`` are used where it
        has them; it may carry a per-sample state (``state_size``, ``idle_state()``).
    detector : ContactDetector
    blend : int
        N, samples over which the command returns to the free law after a release.
    blend_time : float
        τ_b [s], the same return in continuous time (a linear ramp, see the module).
    nominal : float
        The surface [m] the description (``guards``/``law``) is switched at (0: the true
        surface, as ``make_controller`` builds it).
    stiffness : float
        k [N/m] for x_fd before any estimate (the known k_e, or the learner's prior).
    """

    def __init__(self, free, contact, detector: ContactDetector, *, blend: int = 10, nominal: float = 0.0,
                 stiffness: float = 1e4, blend_time: float = 0.01) -> None:
        self.position, self.force, self.detector = free, contact, detector
        self.blend, self.blend_time = int(blend), float(blend_time)
        self.description = switched(free, contact, nominal)
        self.state_size = getattr(contact, "state_size", 0)
        self.fit = None
        self._k0 = float(stiffness)
        self.reset()

    # ---- the description, for the stability analysis ----
    def guards(self):
        """The modes' switching surfaces, switched at ``nominal`` (detection is not described)."""
        return self.description.guards()

    def law(self, signs):
        """The law of a mode (see :meth:`guards`)."""
        return self.description.law(signs)

    def internal_state(self) -> tuple[float, ...]:
        """ξ now."""
        return tuple(self._xi)

    # ---- the controller ----
    def reset(self) -> None:
        """Free, nothing latched, ξ = 0, the learner (if any) forgotten."""
        self.position.reset()
        self.force.reset()
        self.detector.reset()
        if self.fit is not None:
            self.fit.reset()
        self._xi = [0.0] * self.state_size
        self._k = self._k0
        self._blend_left, self._delta = 0, 0.0
        self._ramp: tuple[float, float] | None = None     # continuous time: (t_r [s], Δ [N])
        self._cache: dict = {}

    @property
    def in_contact(self) -> bool:
        """The detector's decision."""
        return self.detector.in_contact

    @property
    def surface(self) -> float | None:
        """x_s [m]: the learner's once it has an estimate, else the latch (None before contact)."""
        lat = self.detector.latched
        if lat is None:
            return None
        if self.fit is not None and self.fit.estimate.n_updates >= 3:
            return self.fit.surface
        return lat

    @property
    def x_fd(self) -> float:
        """The contact law's x_fd [m]."""
        return self.force.x_fd

    def set_stiffness(self, stiffness: float) -> None:
        """A learned k [N/m]: the contact law is placed again (x_fd = x_s + F_d/k)."""
        self._k = float(stiffness)
        self._place()

    def set_gains(self, **gains: float) -> None:
        """Change the contact law's gains during a run (``semidamp run --change``)."""
        self.force.set_gains(**gains)
        self.description.set_gains()
        self._cache = {}

    def attach(self, fit) -> None:
        """Use ``fit`` (an :class:`~semidamp.control.surface_fit.OffsetLS`) for x_s; it is
        gated on :attr:`in_contact`."""
        self.fit = fit
        fit.gate = lambda: self.detector.in_contact

    def _place(self) -> None:
        xs = self.surface
        c = self.force
        if xs is not None and hasattr(c, "set_surface"):
            c.set_surface(xs)
        if hasattr(c, "set_stiffness"):
            c.set_stiffness(self._k)
        self._cache = {}

    def _contacted(self) -> None:
        """At a declared contact: the learner measures from the latch, the contact law is
        placed at x_s, and no blend runs (the switch to contact is immediate, as eq. 3's)."""
        if self.fit is not None:
            self.fit.start(self.detector.latched)
        self._place()
        self._blend_left, self._ramp = 0, None

    # ---- continuous time: decisions located as events (semidamp.sim.detect) ----
    def mode_guards(self):
        """The switching surfaces of the detected mode's law (the contact law's in
        contact, else the free law's): what the continuous loop switches on."""
        return self.force.guards() if self.detector.in_contact else self.position.guards()

    def mode_law(self, signs) -> Law:
        """The detected mode's law in the region ``signs`` of :meth:`mode_guards` (extra
        trailing signs are ignored), read from the description; in free motion during a
        blend, with the ramp Δ (1 − (t − t_r)/τ_b) added to p(t)."""
        nf, nc = len(self.position.guards()), len(self.force.guards())
        if self.detector.in_contact:
            return self.description.law((1,) * (1 + nf) + tuple(signs[:nc]))
        law = self.description.law((-1,) + tuple(signs[:nf]) + (1,) * nc)
        if self._ramp is None:
            return law
        t_r, delta = self._ramp
        ramp = (delta * (1.0 + t_r / self.blend_time), -delta / self.blend_time)      # Δ (1 − (t − t_r)/τ_b)
        p = list(law.offset) + [0.0] * max(0, 2 - len(law.offset))
        return law._replace(offset=(p[0] + ramp[0], p[1] + ramp[1]) + tuple(p[2:]))

    @property
    def blend_end(self) -> float:
        """t_r + τ_b [s] of the running ramp (inf when none runs)."""
        return math.inf if self._ramp is None else self._ramp[0] + self.blend_time

    def end_blend(self) -> None:
        """The ramp is over (the continuous loop's timed stop at :attr:`blend_end`)."""
        self._ramp = None

    def declare(self, t: float, kind: str, x: float, xdot: float = 0.0, force: float = 0.0, xi=()) -> None:
        """A contact or release located in continuous time at (t [s], x [m], ẋ [m/s],
        F [N]) with the internal state ξ: the detector's decision, then, at a contact,
        the contact law placed at x_s; at a release, the ramp from the contact law's
        value (Δ = its F_c − the free law's F_c at that instant)."""
        self.detector.declare(t, kind, x)
        if kind == "contact":
            self._contacted()
            return
        fg, cg = self.position.guards(), self.force.guards()
        xi = tuple(float(v) for v in xi)

        def value(law):
            u = law.evaluate(t, x, xdot, force)
            if law.state is not None:
                u += sum(c * s for c, s in zip(law.state.C, xi))          # + C ξ
            return u
        u_contact = value(self.description.law((1,) * (1 + len(fg)) + region_signs(cg, x, xdot)))
        u_free = value(self.description.law((-1,) + region_signs(fg, x, xdot) + (1,) * len(cg)))
        self._ramp = (float(t), u_contact - u_free)

    def _compiled(self, which, law_of, guards, x, xdot, idle):
        signs = region_signs(guards, x, xdot)
        key = (which, signs)
        r = self._cache.get(key)
        if r is None:
            law = law_of(signs)
            if idle is not None:
                law = law._replace(state=idle)
            r = self._cache[key] = compile_law(law)
        return r

    def _free(self, x, xdot):
        idle = self.force.idle_state() if self.state_size else None
        return self._compiled("free", self.position.law, self.position.guards(), x, xdot, idle)

    def _contact(self, x, xdot):
        return self._compiled("contact", self.force.law, self.force.guards(), x, xdot, None)

    def step(self, t: float, measurement: Measurement) -> Command:
        """Detect, switch, evaluate (see the module)."""
        x, xdot, force = measurement[0], measurement[1], measurement[2]
        event = self.detector.update(t, x, force)
        xi = self._xi
        if event == "contact":
            self._contacted()
        if self.detector.in_contact:
            region = self._contact(x, xdot)
            u, mode, bv = region_output(region, xi, t, x, xdot, force)
        else:
            region = self._free(x, xdot)
            u, mode, bv = region_output(region, xi, t, x, xdot, force)
            if event == "release":
                uc = region_output(self._contact(x, xdot), xi, t, x, xdot, force)[0]
                self._delta, self._blend_left = uc - u, self.blend
            if self._blend_left:
                u += self._delta * self._blend_left / self.blend      # j = N − left: Δ (1 − j/N)
                self._blend_left -= 1
        self._xi = region_advance(region, xi, x, xdot, force)
        return Command(u, mode, bv)
