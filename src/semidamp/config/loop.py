"""Schema of the loop sections: simulation, estimator, sensors, actuator.

Frozen dataclasses, each field validated once in ``__post_init__`` with the rules of
:mod:`semidamp.config.validation`. Units are SI: metres, seconds, newtons, kilograms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property

from .validation import (MIN_PERIOD, ParameterError, check, check_at_least, check_bool, check_choice, check_integer,
                         check_nyquist, check_period)

__all__ = ["SimParams", "EstimatorParams", "SensorParams", "ActuatorParams", "LEARNING_METHODS",
           "ESTIMATOR_METHODS", "SENSOR_CHANNELS", "ACTUATOR_MODES"]


@dataclass(frozen=True)
class SimParams:
    """Simulation settings.

    Parameters
    ----------
    duration : float
        End time [s], > 0.
    output_step : float
        Largest spacing of the output grid [s], > 0. The grid is refined further
        where the dynamics are fast; metrics never depend on it (they are refined
        on the dense solution).
    rtol, atol : float
        Relative and absolute tolerance of the numerical integrator, used only in
        the modes that have no closed form (continuous control with λ > 0). Linear
        modes are solved exactly by matrix exponentials.
    max_events : int
        A run that needs more switching events fails (guards against Zeno chatter).
    divergence_limit : float
        A run whose |x| exceeds this [m] stops and fails as diverged.
    """

    duration: float = 1.5
    output_step: float = 1.0e-3
    rtol: float = 1.0e-11
    atol: float = 1.0e-14
    max_events: int = 20000
    divergence_limit: float = 100.0

    def __post_init__(self) -> None:
        for name in ("duration", "output_step", "rtol", "atol", "divergence_limit"):
            check("sim", self, name, gt=0.0)
        for name, low, unit in (("duration", 1e-6, "s"), ("output_step", 1e-9, "s"), ("atol", 1e-20, ""),
                                ("rtol", 1e-13, "(scipy raises anything below 100·eps to it)")):
            check_at_least(f"sim.{name}", getattr(self, name), low, unit)
        check_integer("sim", self, "max_events", low=1, high=10_000_000)


#: The learners of :mod:`semidamp.estimation`, in the order tables list them.
LEARNING_METHODS = ("bfgs", "bfgs-fresh", "bfgs-cumulative", "lbfgs", "rls", "ls")
#: Values of ``estimator.method``: a learner, or ``none`` (the known environment).
ESTIMATOR_METHODS = LEARNING_METHODS + ("none",)


@dataclass(frozen=True)
class EstimatorParams:
    """Online impedance learning (section 4).

    Parameters
    ----------
    method : str
        ``bfgs`` (the paper's Algorithm 1), ``bfgs-fresh``, ``bfgs-cumulative``,
        ``lbfgs``, ``rls``, ``ls``, or ``none`` (the known environment: x_fd uses the
        true k_e).
    period : float
        Estimator sample period [s], > 0. The clock starts at first contact, so the
        first sample is the touch itself; samples are taken while in contact.
    k_min : float
        Floor [N/m] > 0 of the stiffness used for x_fd = F_d / max(k̂, k_min), so x_fd
        stays positive and finite whatever the estimate.
    k0, b0 : float
        Initial estimate z₀ [N/m, N·s/m] (paper, section 5.1: [1000, 0]); x_fd uses k0
        until the first estimate.
    delta1, delta2 : float
        Wolfe constants of eqs. (30)–(31), 0 < δ₁ < δ₂ < 1.
    eps : float
        Gradient tolerance ε of Algorithm 1 [N²·m⁻¹-ish, the units of ∇J], > 0.
    n_max : int
        Iteration cap per sample (bfgs, lbfgs).
    memory, window : int
        L-BFGS memory m and window length N [samples].
    forgetting : float
        RLS forgetting factor μ in (0, 1] (λ in the RLS literature; here λ is only
        the semi-active gain ``controller.lam``).
    p0_k, p0_b : float
        Prior variances of k̃ [(N/m)²] and b̃ [(N·s/m)²] (rls, ls).
    """

    # every method: which one, its clock, the floor of x_fd = F_d / k̂, the start
    method: str = "none"
    period: float = 1e-3
    k_min: float = 100.0
    k0: float = 1000.0
    b0: float = 0.0
    # Algorithm 1 (bfgs, lbfgs)
    delta1: float = 0.1
    delta2: float = 0.5
    eps: float = 1e-3
    n_max: int = 20
    memory: int = 5
    window: int = 20
    # rls, ls
    forgetting: float = 0.99
    p0_k: float = 1e10
    p0_b: float = 1e4

    def __post_init__(self) -> None:
        check_choice("estimator.method", self.method, ESTIMATOR_METHODS)
        check("estimator", self, "period", gt=0.0)
        check_at_least("estimator.period", self.period, MIN_PERIOD, "s")
        check("estimator", self, "k_min", gt=0.0)
        check_at_least("estimator.k_min", self.k_min, 1e-9, "N/m")
        check("estimator", self, "k0")
        check("estimator", self, "b0")
        check("estimator", self, "delta1", gt=0.0)
        check("estimator", self, "delta2", gt=0.0)
        if not self.delta1 < self.delta2 < 1.0:
            raise ParameterError("estimator.delta2", self.delta2,
                                 f"need delta1 < delta2 < 1 (delta1={self.delta1:g})")
        check("estimator", self, "eps", gt=0.0)
        check("estimator", self, "forgetting", gt=0.0, le=1.0)
        check("estimator", self, "p0_k", gt=0.0)
        check("estimator", self, "p0_b", gt=0.0)
        for name, low in (("n_max", 1), ("memory", 1), ("window", 2)):
            check_integer("estimator", self, name, low=low, high=100_000)


#: The measured channels of :class:`SensorParams`, each with its own settings.
SENSOR_CHANNELS = ("force", "position", "velocity")


@dataclass(frozen=True)
class SensorParams:
    """Sensing (see :mod:`semidamp.sensors`). Every default is an ideal sensor.

    For each channel ``force``, ``position`` and ``velocity`` (units N, m, m/s):
    ``<ch>_period`` [s] (0: every control sample), ``<ch>_noise`` (σ of seeded
    Gaussian noise), ``<ch>_bias`` (the offset at t = 0), ``<ch>_drift`` (its linear
    drift per second: bias + drift·t), ``<ch>_quantization`` (step, 0: none),
    ``<ch>_delay`` [samples], ``<ch>_cutoff`` [Hz] (first-order low-pass, 0: none) and
    ``<ch>_dropout`` (probability a sample is lost; the output holds its last value).

    Parameters
    ----------
    velocity_source : str
        ``"measured"`` or ``"differentiated"`` (backward difference of the measured
        position, then the velocity channel's filter).
    seed : int
        Seed of every random draw (runs are deterministic).

    Notes
    -----
    Sampled loops read all three channels at every control sample. A continuous-time
    controller reads the true state; there ``force_noise`` is added to the samples the
    estimator reads ("1 % noise" means σ = 0.01·F_d), and the other settings are unused.
    """

    force_period: float = 0.0
    force_noise: float = 0.0
    force_bias: float = 0.0
    force_quantization: float = 0.0
    force_delay: int = 0
    force_cutoff: float = 0.0
    force_dropout: float = 0.0
    force_drift: float = 0.0
    position_period: float = 0.0
    position_noise: float = 0.0
    position_bias: float = 0.0
    position_quantization: float = 0.0
    position_delay: int = 0
    position_cutoff: float = 0.0
    position_dropout: float = 0.0
    position_drift: float = 0.0
    velocity_period: float = 0.0
    velocity_noise: float = 0.0
    velocity_bias: float = 0.0
    velocity_quantization: float = 0.0
    velocity_delay: int = 0
    velocity_cutoff: float = 0.0
    velocity_dropout: float = 0.0
    velocity_drift: float = 0.0
    velocity_source: str = "measured"
    seed: int = 0

    def __post_init__(self) -> None:
        for ch in SENSOR_CHANNELS:
            for name in ("period", "noise", "quantization", "cutoff"):
                check("sensor", self, f"{ch}_{name}", ge=0.0)
            check("sensor", self, f"{ch}_bias")
            check("sensor", self, f"{ch}_drift")
            check("sensor", self, f"{ch}_dropout", ge=0.0, lt=1.0)
            check_period(f"sensor.{ch}_period", getattr(self, f"{ch}_period"), zero="a sample at every read")
            check_integer("sensor", self, f"{ch}_delay", unit="samples", high=200)
        self.check_cutoffs()
        check_choice("sensor.velocity_source", self.velocity_source, ("measured", "differentiated"))
        check_integer("sensor", self, "seed", high=2**63 - 1)

    def check_cutoffs(self, control_period: float = 0.0) -> None:
        """Check every channel's cut-off against the Nyquist rule at its sample rate.

        Parameters
        ----------
        control_period : float
            Control period T [s]: a channel with ``<ch>_period`` 0 samples at every
            control sample. 0 (the default, or a continuous loop) checks only the
            channels with a period of their own.

        Raises
        ------
        ParameterError
            Naming ``sensor.<ch>_cutoff``, its value and the Nyquist frequency.
        """
        for ch in SENSOR_CHANNELS:
            check_nyquist(f"sensor.{ch}_cutoff", getattr(self, f"{ch}_cutoff"),
                          getattr(self, f"{ch}_period") or control_period)

    @cached_property
    def ideal(self) -> bool:
        """True when every channel returns the truth (computed once per instance: it walks
        every field, and sweeps ask it per scenario)."""
        return all(getattr(self, f.name) == 0 for f in fields(self)
                   if f.name not in ("velocity_source", "seed")) and self.velocity_source == "measured"


#: Values of ``actuator.mode``.
ACTUATOR_MODES = ("force", "velocity")


@dataclass(frozen=True)
class ActuatorParams:
    """How the robot executes commands.

    Parameters
    ----------
    mode : str
        ``"force"``: the command F_c drives eq. (1) (the paper's simulations).
        ``"velocity"``: speed mode of the UR10 (section 5.2): every period
        v_cmd,k = v_cmd,k−1 + T (F_c,k − F_k) / M with M = ``controller.mass``, and the
        robot's velocity follows v_cmd (contact forces do not move a position-
        controlled robot). Needs ``controller.period`` > 0.
    lag : float
        First-order lag τ [s] of the velocity response, >= 0 (0: follows exactly).
    accel_limit : float
        Largest |v̇| [m/s²], > 0; ``inf`` (default) is off. ur_rtde's ``speedL`` always
        applies one (0.25 m/s² by default), so a real UR never follows exactly.
    delay : int
        Command delay [periods], >= 0.
    max_speed : float
        Saturation of |v_cmd| [m/s], > 0; ``inf`` is off.
    anti_windup : bool
        Back-calculation anti-windup of the speed-mode integrator (see
        :class:`~semidamp.control.speed.SpeedMode`): the command also changes by at most
        ``accel_limit``·T per period, and the integrator state is the command after every
        clip. True by default for new scenarios; the paper's scenarios set it false
        (the plain law of section 5.2).
    """

    mode: str = "force"
    lag: float = 0.0
    accel_limit: float = math.inf
    delay: int = 0
    max_speed: float = math.inf
    anti_windup: bool = True

    def __post_init__(self) -> None:
        check_choice("actuator.mode", self.mode, ACTUATOR_MODES)
        check("actuator", self, "lag", ge=0.0)
        check("actuator", self, "accel_limit", gt=0.0, allow_inf=True)
        check("actuator", self, "max_speed", gt=0.0, allow_inf=True)
        check_integer("actuator", self, "delay", unit="periods", high=200)
        check_bool("actuator.anti_windup", self.anti_windup)
