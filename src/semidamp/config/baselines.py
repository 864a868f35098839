"""Schema of the baseline controllers' sections and of contact detection (issue 12).

One frozen dataclass per ``controller.kind`` that has parameters of its own, plus the
``detection`` section used when ``controller.surface = "unknown"``. Each field is
validated once in ``__post_init__`` with the rules of :mod:`semidamp.config.validation`;
a bad value raises :class:`~semidamp.config.validation.ParameterError` naming the dotted
key and the value. Units are SI. ``None`` where allowed means "the ``controller``
section's value" (stated per field).
"""

from __future__ import annotations

from dataclasses import dataclass

from .validation import ParameterError, check, check_integer

__all__ = ["CONTROLLER_KINDS", "FixedDampingParams", "AdmittanceParams", "ImpedanceTrackingParams",
           "SlowApproachParams", "DetectionParams"]

#: Values of ``controller.kind``: the paper's controller (eqs. 3, 9; the default) and the
#: baselines of :mod:`semidamp.control` (one file each, registered in ``make_controller``).
CONTROLLER_KINDS = ("paper", "fixed-damping", "admittance", "impedance-tracking", "slow-approach")


@dataclass(frozen=True)
class FixedDampingParams:
    """``controller.kind = "fixed-damping"``: eq. (3) in contact with a large fixed b_f.

    Parameters
    ----------
    bf : float
        Fixed contact damping b_f [N·s/m], >= 0 (900: the paper's fig. 5).
    kp2 : float or None
        Force gain k_p2 [-], >= 0; None: ``controller.kp2``.
    """

    bf: float = 900.0
    kp2: float | None = None

    def __post_init__(self) -> None:
        check("fixed_damping", self, "bf", ge=0.0)
        check("fixed_damping", self, "kp2", ge=0.0, optional=True)


@dataclass(frozen=True)
class AdmittanceParams:
    """``controller.kind = "admittance"``: ros2_controllers' ``admittance_controller`` on
    the contact axis (parameters as in its ``admittance_controller_parameters.yaml``;
    defaults of mass, damping ratio and stiffness are the z axis of its
    ``test/test_params.yaml``, filter coefficient and joint damping its own defaults).

    Parameters
    ----------
    mass : float
        Admittance mass M_a [kg], in [1e-4, 1e6] (the yaml's element bounds).
    damping_ratio : float
        ζ [-], >= 0; the damping is D = ζ·2·√(M_a·K), so D = 0 when K = 0 (the
        controller's rule, ``admittance_rule_impl.hpp``).
    stiffness : float
        K [N/m], in [0, 1e8] (the yaml's bounds).
    ft_filter : float
        The F/T exponential smoothing coefficient α in (0, 1]
        (``ft_sensor.filter_coefficient``; 1: no filtering).
    joint_damping : float
        Damping [1/s] >= 0 subtracted from the admittance acceleration as
        joint_damping·velocity (``admittance.joint_damping``).
    """

    mass: float = 7.7
    damping_ratio: float = 2.828427
    stiffness: float = 214.3
    ft_filter: float = 0.05
    joint_damping: float = 5.0

    def __post_init__(self) -> None:
        check("admittance", self, "mass", ge=1e-4, le=1e6)
        check("admittance", self, "damping_ratio", ge=0.0)
        check("admittance", self, "stiffness", ge=0.0, le=1e8)
        check("admittance", self, "ft_filter", gt=0.0, le=1.0)
        check("admittance", self, "joint_damping", ge=0.0)


@dataclass(frozen=True)
class ImpedanceTrackingParams:
    """``controller.kind = "impedance-tracking"``: force-tracking impedance control with
    an adaptive reference (Jung, Hsia & Bonitz, IEEE TCST 12(3), 2004), see
    :mod:`semidamp.control.impedance`.

    Parameters
    ----------
    mass : float or None
        Target mass m [kg] > 0; None: ``controller.mass``.
    damping : float
        Target damping b [N·s/m], > 0 (the target stiffness is zero).
    rate : float
        Adaptation rate σ = η/λ [1/s], >= 0: Jung's update rate η per sample of period
        λ (η = σ·T in a sampled loop); 0 switches the adaptation off.
    """

    mass: float | None = None
    damping: float = 200.0
    rate: float = 10.0

    def __post_init__(self) -> None:
        check("impedance_tracking", self, "mass", gt=0.0, optional=True)
        check("impedance_tracking", self, "damping", gt=0.0)
        check("impedance_tracking", self, "rate", ge=0.0)


@dataclass(frozen=True)
class SlowApproachParams:
    """``controller.kind = "slow-approach"``: the approach slows to ``speed`` within
    ``distance`` of the expected surface, then the paper's force controller runs.

    Parameters
    ----------
    distance : float
        d [m] > 0: the slow reference starts where the trajectory reaches x_e − d.
    speed : float
        v_touch [m/s] > 0.
    expected : float or None
        Expected surface x_e [m] in the world frame of ``controller.surface``; None:
        ``controller.surface``, or 0 (the nominal surface) when that is ``unknown``.
    """

    distance: float = 0.005
    speed: float = 0.005
    expected: float | None = None

    def __post_init__(self) -> None:
        check("slow_approach", self, "distance", gt=0.0)
        check("slow_approach", self, "speed", gt=0.0)
        check("slow_approach", self, "expected", optional=True)


@dataclass(frozen=True)
class DetectionParams:
    """Contact detection by force when ``controller.surface = "unknown"``.

    Sampled loops: contact is declared after ``debounce`` consecutive samples with
    F >= ``threshold``; release after ``debounce`` consecutive samples with
    F <= ``release`` (hysteresis). Continuous loops: at the located instant F reaches
    ``threshold`` (or at the touch, when the jump b_e·ẋ reaches it) and falls to
    ``release`` (or contact ends), with no debounce: the force they read is exact, so
    there is no sampled noise to reject (:mod:`semidamp.control.detection`).

    Parameters
    ----------
    threshold : float
        F_on [N] > 0.
    release : float
        F_off [N], 0 <= F_off < F_on.
    debounce : int
        Samples [>= 1] a condition must hold before it counts (sampled loops; continuous
        loops need none, see above).
    blend : int
        Samples [>= 1] over which the command moves from the contact law's value at the
        release to the free-motion law's (no jump in the command; sampled loops).
    blend_time : float
        τ_b [s] > 0: the same return in continuous loops, a linear ramp of the difference
        over τ_b (the default is 10 samples of 1 ms, the default ``blend``).
    p0_offset : float
        Prior variance [N²] > 0 of the fitted force offset c of F = k x + b ẋ + c (the
        learner with an unknown surface; its prior mean is 0: the latched surface).
    """

    threshold: float = 1.0
    release: float = 0.5
    debounce: int = 2
    blend: int = 10
    p0_offset: float = 100.0
    blend_time: float = 0.01

    def __post_init__(self) -> None:
        check("detection", self, "threshold", gt=0.0)
        check("detection", self, "release", ge=0.0)
        if not self.release < self.threshold:
            raise ParameterError("detection.release", self.release,
                                 f"must be below detection.threshold={self.threshold:g} (hysteresis)")
        check_integer("detection", self, "debounce", low=1, unit="samples")
        check_integer("detection", self, "blend", low=1, unit="samples")
        check("detection", self, "p0_offset", gt=0.0)
        check("detection", self, "blend_time", gt=0.0)
