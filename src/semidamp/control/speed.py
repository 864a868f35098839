"""Speed mode (section 5.2): any force controller turned into a velocity command.

The UR10 of the paper's experiments is commanded in speed mode at T = 0.01 s. Every
period k the force law gives F_c,k, and the admittance

    v_cmd,k = v_cmd,k−1 + T (F_c,k − F_k) / M          (section 5.2: ẍ = (F_c − F_e)/M)

integrates it into a velocity, saturated at ``max_speed``. This object is the one home
of that law, and it is what runs on the robot's PC: the simulator's speed-mode loop,
the stability analysis (:meth:`SpeedMode.linear`) and a robot loop all use it. The
robot's own command delay, lag and acceleration limit are the plant's (see
:mod:`semidamp.sim.velocity` and :func:`semidamp.closedloop.speed_matrix`).

Anti-windup (``anti_windup=True``, back-calculation): the command is also limited to the
acceleration the robot will apply, |v_cmd,k − v_cmd,k−1| ≤ a·T, and the integrator state
v_cmd,k is what was actually commanded, so it cannot wind up against a limit. A robot
runtime that clips the command further (a safety limit) reports the velocity it sent
through :meth:`SpeedMode.sent`. Without it (the paper's plain law, as the paper's
scenarios run it) only ``max_speed`` clips, and the robot's acceleration limit acts on
the robot alone.
"""

from __future__ import annotations

import math

import numpy as np

from .base import Command, Measurement, NonFiniteError, check_command, check_finite, law_function

__all__ = ["SpeedMode"]


class SpeedMode:
    """Wrap a force controller into a velocity command (a :class:`Controller` itself).

    Parameters
    ----------
    inner : Controller
        The force law (its :class:`Command` ``force`` is F_c).
    mass : float
        The admittance mass M [kg] (``controller.mass``), > 0.
    period : float
        Control period T [s], > 0.
    max_speed : float
        Saturation of |v_cmd| [m/s], > 0; ``inf`` for none. The integrator state is
        clipped with the command in either mode (the law as shipped).
    accel_limit : float
        The acceleration a [m/s²] > 0 the robot applies to reach the command
        (``actuator.accel_limit``; ``inf`` for none). Used only with ``anti_windup``:
        the command then changes by at most a·T per period.
    anti_windup : bool
        Back-calculation anti-windup: the integrator state is the command after every
        clip (speed, acceleration, and what :meth:`sent` reports). False: the paper's
        plain law, bit for bit as before this option existed.
    """

    def __init__(self, inner, mass: float, period: float, *, max_speed: float = math.inf,
                 accel_limit: float = math.inf, anti_windup: bool = False) -> None:
        if not (mass > 0 and math.isfinite(mass)):
            raise ValueError(f"mass={mass!r}: must be positive and finite")
        if not (period > 0 and math.isfinite(period)):
            raise ValueError(f"period={period!r}: must be positive and finite")
        if not max_speed > 0:
            raise ValueError(f"max_speed={max_speed!r}: must be > 0")
        if not accel_limit > 0:
            raise ValueError(f"accel_limit={accel_limit!r}: must be > 0")
        if not isinstance(anti_windup, bool):
            raise ValueError(f"anti_windup={anti_windup!r}: must be True or False")
        self.inner, self.mass, self.period = inner, float(mass), float(period)
        self.max_speed, self.accel_limit = float(max_speed), float(accel_limit)
        self.anti_windup = anti_windup
        self._gain = self.period / self.mass      # T/M [s/kg]: the kernel, the linear model, the batched loop
        self.v_cmd = 0.0
        self.reset()
        self._kernel = None         # built by the first step(): the stability analysis never steps

    def reset(self, velocity: float = 0.0) -> None:
        """Start with v_cmd = ``velocity`` [m/s] (the robot's current speed); resets the
        inner controller too."""
        self.inner.reset()
        self.v_cmd = float(velocity)

    def set_stiffness(self, stiffness: float) -> None:
        """Pass a (learned) stiffness k [N/m] to the inner force law (x_fd = F_d/k)."""
        self.inner.set_stiffness(stiffness)

    def sent(self, v: float) -> None:
        """Report the velocity v [m/s] actually sent this period (after the runtime's own
        clip); call it after the kernel, before the next period.

        With ``anti_windup`` the integrator state becomes v (back-calculation), so the
        next command starts from what the robot was told; without, nothing happens.
        """
        if self.anti_windup:
            self.v_cmd = float(v)

    def kernel(self):
        """``f(t, x, ẋ, F) -> (F_c [N], mode, b_v [N·s/m], v_r [m/s])`` on floats: one step
        of the speed mode (what :meth:`step` runs); it follows changes of the inner law.

        With ``anti_windup`` the closure also limits the change of the command to a·T
        and stores the clipped command as the integrator state; without, it is the plain
        law (no extra work per call)."""
        law = law_function(self.inner)
        T, vmax = self.period, self.max_speed
        g = self._gain                                                # T/M [s/kg]
        if not self.anti_windup:
            def f(t, x, xdot, force):
                u, mode, bv = law(t, x, xdot, force)
                v = self.v_cmd + g * (u - force)                      # section 5.2
                if v > vmax:
                    v = vmax
                elif v < -vmax:
                    v = -vmax
                self.v_cmd = v
                return u, mode, bv, v
            return f
        dv = self.accel_limit * T                                     # largest change per period [m/s]

        def f_aw(t, x, xdot, force):
            u, mode, bv = law(t, x, xdot, force)
            prev = self.v_cmd
            v = prev + g * (u - force)                                # section 5.2
            if v > prev + dv:                                         # the robot's acceleration a
                v = prev + dv
            elif v < prev - dv:
                v = prev - dv
            if v > vmax:
                v = vmax
            elif v < -vmax:
                v = -vmax
            self.v_cmd = v                                            # back-calculation
            return u, mode, bv, v
        return f_aw

    def step(self, t: float, measurement: Measurement) -> Command:
        """F_c from the inner law, then v_cmd,k = v_cmd,k−1 + T (F_c − F)/M, clipped;
        returns the command with ``velocity`` = v_cmd,k, the reference sent now [m/s].

        A non-finite input or command raises :class:`~semidamp.control.base.NonFiniteError`
        (policy: stop), before the integrator state changes."""
        check_finite(t, measurement)
        v_before = self.v_cmd
        if self._kernel is None:
            self._kernel = self.kernel()
        try:
            return check_command(Command(*self._kernel(t, measurement[0], measurement[1], measurement[2])))
        except NonFiniteError:
            self.v_cmd = v_before
            raise

    def linear(self, D: np.ndarray, inner_state=None):
        """The speed-mode law as a discrete linear system around a force law.

        This is the unsaturated linear model: neither ``max_speed``, the acceleration
        clip nor anti-windup enter it (anti-windup acts only while a limit clips, and
        then the loop is not linear), so it is the same with and without
        ``anti_windup``.

        Parameters
        ----------
        D : ndarray, shape (1, 3) or (n, 1, 3)
            The force law's static rows over y = [x, ẋ, F] (F_c = D y + C_i ξ_i + …),
            or a stack of them: B and D_v are then stacks too (A and C are shared).
        inner_state : (A_i, B_i, C_i) or None
            The force law's own discrete state, if any.

        Returns
        -------
        A, B, C, D_v : ndarray
            ξ_{k+1} = A ξ_k + B y_k and v_cmd,k = C ξ_k + D_v y_k on ξ = [v_cmd,k−1, ξ_i]
            (saturation left out).
        """
        g = self._gain
        Dv = g * (np.asarray(D, dtype=float) - np.array([[0.0, 0.0, 1.0]]))   # (T/M)(F_c − F)
        n_i = 0 if inner_state is None else inner_state[0].shape[0]
        n = 1 + n_i
        C = np.zeros((1, n))                  # v_cmd,k = c + Dv y + g C_i ξ_i
        C[0, 0] = 1.0
        A = np.zeros((n, n))
        B = np.zeros(Dv.shape[:-2] + (n, 3))
        if n_i:
            Ai, Bi, Ci = inner_state
            C[0, 1:] = g * np.asarray(Ci).reshape(-1)
            A[1:, 1:] = Ai
            B[..., 1:, :] = Bi
        A[0], B[..., 0, :] = C[0], Dv[..., 0, :]   # c_{k+1} = v_cmd,k
        return A, B, C, Dv
