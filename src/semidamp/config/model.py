"""Schema of the model sections: plant, environment, controller, trajectory, initial state.

Frozen dataclasses, each field validated once in ``__post_init__`` with the rules of
:mod:`semidamp.config.validation`. Units are SI: metres, seconds, newtons, kilograms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .baselines import CONTROLLER_KINDS
from .validation import (MIN_MASS, ParameterError, check, check_at_least, check_bool, check_choice, check_period,
                         number)

__all__ = ["PlantParams", "EnvironmentParams", "ControllerParams", "TrajectoryParams", "InitialParams",
           "TRAJECTORY_KINDS"]


@dataclass(frozen=True)
class PlantParams:
    """The 1-DOF manipulator of eq. (1): ``M ẍ + b ẋ + F_e = F_c``.

    Parameters
    ----------
    mass : float
        Manipulator mass M [kg], >= 1e-6 (:data:`~semidamp.config.validation.MIN_MASS`).
    friction : float
        Viscous joint friction b [N·s/m], >= 0. The paper's scenarios use b = 0
        (its "b = 20 Ns/m" is the environment damping b_e).
    """

    mass: float = 1.0
    friction: float = 0.0

    def __post_init__(self) -> None:
        check("plant", self, "mass", gt=0.0)
        check_at_least("plant.mass", self.mass, MIN_MASS, "kg")
        check("plant", self, "friction", ge=0.0)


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
    surface : float
        Where the surface really is [m], in the world frame in which
        ``controller.surface`` states the controller's belief (default 0). The plant,
        the initial state and the trajectory stay measured from the true surface (x = 0
        here); a controller that believes the surface at c acts as if it were at
        c − surface in those coordinates (issue 12).
    """

    stiffness: float = 1.0e4
    damping: float = 20.0
    unilateral: bool = False
    surface: float = 0.0

    def __post_init__(self) -> None:
        check("environment", self, "stiffness", gt=0.0)
        check_at_least("environment.stiffness", self.stiffness, 1e-9, "N/m")
        check("environment", self, "damping", ge=0.0)
        check_bool("environment.unilateral", self.unilateral)
        check("environment", self, "surface")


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
    kind : str
        The controller (:data:`~semidamp.config.baselines.CONTROLLER_KINDS`):
        ``paper`` (eqs. 3 and 9, the default), ``fixed-damping``, ``admittance``,
        ``impedance-tracking``, ``slow-approach``; each baseline reads its own section.
    surface : float or str
        Where the controller believes the surface is [m] (world frame, see
        ``environment.surface``; default 0: known, today's behaviour), or
        ``"unknown"``: contact is detected by force (the ``detection`` section; in
        every loop).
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
    kind: str = "paper"
    surface: float | str = 0.0

    def __post_init__(self) -> None:
        check("controller", self, "mass", gt=0.0, optional=True)
        check_at_least("controller.mass", self.mass, MIN_MASS, "kg")
        for name in ("kp1", "kd", "kp2", "bf", "lam"):
            check("controller", self, name, ge=0.0)
        check("controller", self, "bv_max", ge=0.0, allow_inf=True)
        check("controller", self, "force_desired", gt=0.0)
        check("controller", self, "period", ge=0.0)
        check_period("controller.period", self.period)
        check_choice("controller.kind", self.kind, CONTROLLER_KINDS)
        if self.surface != "unknown":
            if isinstance(self.surface, str):
                raise ParameterError("controller.surface", self.surface, 'must be a number or "unknown"')
            check("controller", self, "surface")


#: Values of ``trajectory.kind``.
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
        check_choice("trajectory.kind", self.kind, TRAJECTORY_KINDS)
        check("trajectory", self, "start")
        check("trajectory", self, "velocity")
        key, coeffs = "trajectory.coefficients", self.coefficients
        if isinstance(coeffs, (str, bytes)) or not hasattr(coeffs, "__iter__"):
            raise ParameterError(key, coeffs, "must be a list of numbers")
        coeffs = tuple(number(key, c) for c in coeffs)
        if not coeffs:
            raise ParameterError(key, list(coeffs), "must not be empty")
        if len(coeffs) > 8:
            raise ParameterError(key, list(coeffs), "degree must be <= 7")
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
        check("initial", self, "position")
        check("initial", self, "velocity")
