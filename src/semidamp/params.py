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


def section_fields(cls: type) -> tuple[str, ...]:
    """Names of the fields of a parameter dataclass (its configuration keys)."""
    return tuple(f.name for f in fields(cls))



@dataclass(frozen=True)
class Scenario:
    """A complete, validated simulation case.

    Parameters
    ----------
    name : str
        Short identifier, e.g. ``"paper-fig5"``.
    description : str
        One line for ``semidamp scenarios``.
    plant, environment, controller, trajectory, initial, sim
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
    notes: str = ""

    def __post_init__(self) -> None:
        if self.controller.mass is None:
            from dataclasses import replace
            object.__setattr__(self, "controller", replace(self.controller, mass=self.plant.mass))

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
}
