"""Frozen, validated parameter dataclasses.

Every scenario is a tree of these dataclasses. Each field is validated once, in
``__post_init__``; a bad value raises :class:`ParameterError`, which names the dotted
configuration key and the offending value (``controller.kp1=nan: must be finite``).

Units are SI throughout: metres, seconds, newtons, kilograms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

__all__ = [
    "ParameterError",
    "PlantParams",
    "EnvironmentParams",
    "ControllerParams",
    "TrajectoryParams",
    "InitialParams",
    "SimParams",
    "TRAJECTORY_KINDS",
    "EstimatorParams",
    "SensorParams",
    "ActuatorParams",
    "ESTIMATOR_METHODS",
    "Scenario",
    "SECTIONS",
]


class ParameterError(ValueError):
    """A configuration value is unknown or invalid.

    Parameters
    ----------
    key : str
        Dotted configuration key, e.g. ``"controller.kp1"``.
    value : object
        The offending value.
    reason : str
        What is wrong, e.g. ``"must be finite"``.
    """

    def __init__(self, key: str, value: Any, reason: str) -> None:
        self.key = key
        self.value = value
        self.reason = reason
        super().__init__(f"{key}={value!r}: {reason}")


def _number(section: str, name: str, value: Any, *, allow_inf: bool = False) -> float:
    key = f"{section}.{name}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(key, value, "must be a number")
    value = float(value)
    if math.isnan(value):
        raise ParameterError(key, value, "must not be NaN")
    if math.isinf(value) and not allow_inf:
        raise ParameterError(key, value, "must be finite")
    return value


def _check(section: str, obj: Any, name: str, *, low: float | None = None,
           strict: bool = False, allow_inf: bool = False, optional: bool = False) -> None:
    value = getattr(obj, name)
    if optional and value is None:
        return
    value = _number(section, name, value, allow_inf=allow_inf)
    if low is not None:
        if strict and not value > low:
            raise ParameterError(f"{section}.{name}", value, f"must be > {low:g}")
        if not strict and not value >= low:
            raise ParameterError(f"{section}.{name}", value, f"must be >= {low:g}")
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class PlantParams:
    """The 1-DOF manipulator of eq. (1): ``M ẍ + b ẋ + F_e = F_c``.

    Parameters
    ----------
    mass : float
        Manipulator mass M [kg], > 0.
    friction : float
        Viscous joint friction b [N·s/m], >= 0. The paper's scenarios use b = 0
        (its "b = 20 Ns/m" is the environment damping b_e).
    """

    mass: float = 1.0
    friction: float = 0.0

    def __post_init__(self) -> None:
        _check("plant", self, "mass", low=0.0, strict=True)
        _check("plant", self, "friction", low=0.0)


@dataclass(frozen=True)
class EnvironmentParams:
    """The Kelvin–Voigt environment of eq. (2), surface at x = 0.

    Parameters
    ----------
    stiffness : float
        Environment stiffness k_e [N/m], > 0.
    damping : float
        Environment damping b_e [N·s/m], >= 0.
    unilateral : bool
        If False (the paper, eq. 2 as written) the reaction force is
        ``F_e = k_e x + b_e ẋ`` for x > 0, and may be negative (the surface pulls)
        while the manipulator withdraws. If True, ``F_e = max(0, k_e x + b_e ẋ)``.
    """

    stiffness: float = 1.0e4
    damping: float = 20.0
    unilateral: bool = False

    def __post_init__(self) -> None:
        _check("environment", self, "stiffness", low=0.0, strict=True)
        _check("environment", self, "damping", low=0.0)
        if not isinstance(self.unilateral, bool):
            raise ParameterError("environment.unilateral", self.unilateral, "must be true or false")


@dataclass(frozen=True)
class ControllerParams:
    """Gains of the hybrid controller, eqs. (3) and (9).

    Parameters
    ----------
    mass : float or None
        The controller's model mass M [kg] used in ``M ẍ_d`` (eq. 3). ``None`` means
        ``plant.mass``; the paper chooses it separately for the UR10 (section 5.2).
    kp1 : float
        Position gain k_p1 [N/m], >= 0.
    kd : float
        Velocity gain k_d [N·s/m], >= 0.
    kp2 : float
        Force gain k_p2 [-], >= 0.
    bf : float
        Fixed contact damping b_f [N·s/m], >= 0.
    lam : float
        Semi-active damping gain λ [N·s/m²], >= 0; 0 gives the plain controller (3).
    bv_max : float
        Saturation b_v,max of the virtual damping [N·s/m], >= 0; ``inf`` (the default)
        means no saturation. NaN is rejected.
    force_desired : float
        Desired contact force F_d [N], > 0.
    period : float
        Control period T [s], >= 0. 0 means continuous-time control (the paper's
        simulations); T > 0 samples at the start of each period and holds the command
        (zero-order hold).
    """

    mass: float | None = None
    kp1: float = 5000.0
    kd: float = 100.0
    kp2: float = 100.0
    bf: float = 1.0
    lam: float = 0.0
    bv_max: float = math.inf
    force_desired: float = 10.0
    period: float = 0.0

    def __post_init__(self) -> None:
        _check("controller", self, "mass", low=0.0, strict=True, optional=True)
        for name in ("kp1", "kd", "kp2", "bf", "lam"):
            _check("controller", self, name, low=0.0)
        _check("controller", self, "bv_max", low=0.0, allow_inf=True)
        _check("controller", self, "force_desired", low=0.0, strict=True)
        _check("controller", self, "period", low=0.0)


TRAJECTORY_KINDS = ("paper", "constant_velocity", "polynomial")


@dataclass(frozen=True)
class TrajectoryParams:
    """The desired free-motion trajectory x_d(t), applied as written for all t.

    Parameters
    ----------
    kind : str
        ``"paper"``: x_d = t² − 1 (section 5.1). ``"constant_velocity"``:
        x_d = start + velocity·t. ``"polynomial"``: x_d = Σ c_i tⁱ with
        ``coefficients`` in ascending powers.
    start : float
        Start position [m] for ``constant_velocity``.
    velocity : float
        Approach speed [m/s] for ``constant_velocity``.
    coefficients : tuple of float
        Ascending polynomial coefficients [m, m/s, m/s², ...] for ``polynomial``.
    """

    kind: str = "paper"
    start: float = -1.0
    velocity: float = 0.0
    coefficients: tuple[float, ...] = (-1.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        if self.kind not in TRAJECTORY_KINDS:
            raise ParameterError("trajectory.kind", self.kind,
                                 f"must be one of {', '.join(TRAJECTORY_KINDS)}")
        _check("trajectory", self, "start")
        _check("trajectory", self, "velocity")
        coeffs = self.coefficients
        if isinstance(coeffs, (str, bytes)) or not hasattr(coeffs, "__iter__"):
            raise ParameterError("trajectory.coefficients", coeffs, "must be a list of numbers")
        coeffs = tuple(_number("trajectory", "coefficients", c) for c in coeffs)
        if not coeffs:
            raise ParameterError("trajectory.coefficients", list(coeffs), "must not be empty")
        if len(coeffs) > 8:
            raise ParameterError("trajectory.coefficients", list(coeffs), "degree must be <= 7")
        object.__setattr__(self, "coefficients", coeffs)

    def polynomial(self) -> tuple[float, ...]:
        """Ascending coefficients of x_d(t) for this trajectory [m, m/s, ...]."""
        if self.kind == "paper":
            return (-1.0, 0.0, 1.0)  # section 5.1: x_d = t² − 1
        if self.kind == "constant_velocity":
            return (self.start, self.velocity)
        return self.coefficients


@dataclass(frozen=True)
class InitialParams:
    """Initial state of the manipulator.

    Parameters
    ----------
    position : float
        x(0) [m]; the surface is at x = 0.
    velocity : float
        ẋ(0) [m/s].
    """

    position: float = -1.0
    velocity: float = 0.0

    def __post_init__(self) -> None:
        _check("initial", self, "position")
        _check("initial", self, "velocity")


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
        _check("sim", self, "duration", low=0.0, strict=True)
        _check("sim", self, "output_step", low=0.0, strict=True)
        _check("sim", self, "rtol", low=0.0, strict=True)
        _check("sim", self, "atol", low=0.0, strict=True)
        _check("sim", self, "divergence_limit", low=0.0, strict=True)
        if isinstance(self.max_events, bool) or not isinstance(self.max_events, int) or self.max_events < 1:
            raise ParameterError("sim.max_events", self.max_events, "must be a positive integer")


ESTIMATOR_METHODS = ("bfgs", "bfgs-fresh", "bfgs-cumulative", "lbfgs", "rls", "ls", "none")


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
        RLS forgetting factor λ in (0, 1].
    p0_k, p0_b : float
        Prior variances of k̃ [(N/m)²] and b̃ [(N·s/m)²] (rls, ls).
    """

    method: str = "none"
    period: float = 1e-3
    k_min: float = 100.0
    k0: float = 1000.0
    b0: float = 0.0
    delta1: float = 0.1
    delta2: float = 0.5
    eps: float = 1e-3
    n_max: int = 20
    memory: int = 5
    window: int = 20
    forgetting: float = 0.99
    p0_k: float = 1e10
    p0_b: float = 1e4

    def __post_init__(self) -> None:
        if self.method not in ESTIMATOR_METHODS:
            raise ParameterError("estimator.method", self.method, f"must be one of {', '.join(ESTIMATOR_METHODS)}")
        _check("estimator", self, "period", low=0.0, strict=True)
        _check("estimator", self, "k_min", low=0.0, strict=True)
        _check("estimator", self, "k0")
        _check("estimator", self, "b0")
        _check("estimator", self, "delta1", low=0.0, strict=True)
        _check("estimator", self, "delta2", low=0.0, strict=True)
        if not self.delta1 < self.delta2 < 1.0:
            raise ParameterError("estimator.delta2", self.delta2,
                                 f"need delta1 < delta2 < 1 (delta1={self.delta1:g})")
        _check("estimator", self, "eps", low=0.0, strict=True)
        _check("estimator", self, "forgetting", low=0.0, strict=True)
        if self.forgetting > 1.0:
            raise ParameterError("estimator.forgetting", self.forgetting, "must be <= 1")
        _check("estimator", self, "p0_k", low=0.0, strict=True)
        _check("estimator", self, "p0_b", low=0.0, strict=True)
        for name, low in (("n_max", 1), ("memory", 1), ("window", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ParameterError(f"estimator.{name}", v, f"must be an integer >= {low}")


_CHANNELS = ("force", "position", "velocity")


@dataclass(frozen=True)
class SensorParams:
    """Sensing (see :mod:`semidamp.sensors`). Every default is an ideal sensor.

    For each channel ``force``, ``position`` and ``velocity`` (units N, m, m/s):
    ``<ch>_period`` [s] (0: every control sample), ``<ch>_noise`` (σ of seeded
    Gaussian noise), ``<ch>_bias``, ``<ch>_quantization`` (step, 0: none),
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
    position_period: float = 0.0
    position_noise: float = 0.0
    position_bias: float = 0.0
    position_quantization: float = 0.0
    position_delay: int = 0
    position_cutoff: float = 0.0
    position_dropout: float = 0.0
    velocity_period: float = 0.0
    velocity_noise: float = 0.0
    velocity_bias: float = 0.0
    velocity_quantization: float = 0.0
    velocity_delay: int = 0
    velocity_cutoff: float = 0.0
    velocity_dropout: float = 0.0
    velocity_source: str = "measured"
    seed: int = 0

    def __post_init__(self) -> None:
        for ch in _CHANNELS:
            for name in ("period", "noise", "quantization", "cutoff"):
                _check("sensor", self, f"{ch}_{name}", low=0.0)
            _check("sensor", self, f"{ch}_bias")
            _check("sensor", self, f"{ch}_dropout", low=0.0)
            if getattr(self, f"{ch}_dropout") >= 1.0:
                raise ParameterError(f"sensor.{ch}_dropout", getattr(self, f"{ch}_dropout"), "must be < 1")
            d = getattr(self, f"{ch}_delay")
            if isinstance(d, bool) or not isinstance(d, int) or d < 0:
                raise ParameterError(f"sensor.{ch}_delay", d, "must be a non-negative integer (samples)")
            per, cut = getattr(self, f"{ch}_period"), getattr(self, f"{ch}_cutoff")
            if per > 0 and cut > 0 and not cut < 0.5 / per:
                raise ParameterError(f"sensor.{ch}_cutoff", cut, f"must be below the Nyquist frequency {0.5 / per:g} Hz")
        if self.velocity_source not in ("measured", "differentiated"):
            raise ParameterError("sensor.velocity_source", self.velocity_source, "must be measured or differentiated")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("sensor.seed", self.seed, "must be a non-negative integer")

    @property
    def ideal(self) -> bool:
        """True when every channel returns the truth."""
        return all(getattr(self, f.name) == 0 for f in fields(self)
                   if f.name not in ("velocity_source", "seed")) and self.velocity_source == "measured"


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
    """

    mode: str = "force"
    lag: float = 0.0
    accel_limit: float = math.inf
    delay: int = 0
    max_speed: float = math.inf

    def __post_init__(self) -> None:
        if self.mode not in ACTUATOR_MODES:
            raise ParameterError("actuator.mode", self.mode, f"must be one of {', '.join(ACTUATOR_MODES)}")
        _check("actuator", self, "lag", low=0.0)
        _check("actuator", self, "accel_limit", low=0.0, strict=True, allow_inf=True)
        _check("actuator", self, "max_speed", low=0.0, strict=True, allow_inf=True)
        if isinstance(self.delay, bool) or not isinstance(self.delay, int) or self.delay < 0:
            raise ParameterError("actuator.delay", self.delay, "must be a non-negative integer (periods)")


@dataclass(frozen=True)
class Scenario:
    """A complete, validated simulation case.

    Parameters
    ----------
    name : str
        Short identifier, e.g. ``"paper-fig5"``.
    description : str
        One line for ``semidamp scenarios``.
    plant, environment, controller, trajectory, initial, sim, estimator, sensor, actuator
        The parameter sections. ``controller.mass`` of ``None`` is resolved to
        ``plant.mass`` on construction.
    notes : str
        Free text carried from the scenario file (reasoning behind values).
    """

    name: str
    description: str = ""
    plant: PlantParams = PlantParams()
    environment: EnvironmentParams = EnvironmentParams()
    controller: ControllerParams = ControllerParams()
    trajectory: TrajectoryParams = TrajectoryParams()
    initial: InitialParams = InitialParams()
    sim: SimParams = SimParams()
    estimator: EstimatorParams = EstimatorParams()
    sensor: SensorParams = SensorParams()
    actuator: ActuatorParams = ActuatorParams()
    notes: str = ""

    def __post_init__(self) -> None:
        if self.controller.mass is None:
            from dataclasses import replace
            object.__setattr__(self, "controller", replace(self.controller, mass=self.plant.mass))
        if self.actuator.mode == "velocity" and self.controller.period == 0:
            raise ParameterError("actuator.mode", self.actuator.mode, "needs controller.period > 0 (a sampled loop)")
        T = self.controller.period
        if T > 0:
            for ch in _CHANNELS:
                per = getattr(self.sensor, f"{ch}_period") or T
                cut = getattr(self.sensor, f"{ch}_cutoff")
                if cut > 0 and not cut < 0.5 / per:
                    raise ParameterError(f"sensor.{ch}_cutoff", cut,
                                         f"must be below the Nyquist frequency {0.5 / per:g} Hz of its samples")

    @property
    def x_fd(self) -> float:
        """Virtual desired position x_fd = F_d / k_e [m] with the true k_e (eq. 5)."""
        return self.controller.force_desired / self.environment.stiffness

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a nested dict of plain values (TOML/JSON friendly)."""
        out: dict[str, Any] = {"name": self.name, "description": self.description}
        for section, _cls in SECTIONS.items():
            obj = getattr(self, section)
            out[section] = {f.name: (list(v) if isinstance(v := getattr(obj, f.name), tuple) else v)
                            for f in fields(obj)}
        return out


#: Configuration sections and their dataclasses, in file order.
SECTIONS: dict[str, type] = {
    "plant": PlantParams,
    "environment": EnvironmentParams,
    "controller": ControllerParams,
    "trajectory": TrajectoryParams,
    "initial": InitialParams,
    "sim": SimParams,
    "estimator": EstimatorParams,
    "sensor": SensorParams,
    "actuator": ActuatorParams,
}
