"""The twin's environment body: its parameters, the paper's two, and the time scales it sets.

An :class:`Environment` is a spring k_e, a damper b_e and a moving mass m_p; from it
follow the tool–face contact's time constant (:func:`contact_time`) and the physics
step (:func:`physics_step`). Why these choices: the module docstring of
:mod:`semidamp.twin.model`, which builds the body into the MJCF and re-exports these names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Environment", "ENVIRONMENTS", "environment_for", "CONTACT_TIME", "contact_time", "physics_step"]

#: The tool–face contact's time constant, as a multiple of the environment's 1/ω_e.
CONTACT_TIME = 1.0


@dataclass(frozen=True)
class Environment:
    """An environment body: spring k_e, damper b_e and moving mass m_p on a slide joint.

    Parameters
    ----------
    stiffness : float
        k_e [N/m], the joint spring.
    damping : float
        b_e [N·s/m], the joint damper.
    mass : float
        m_p [kg], the moving face.
    name : str
        Label.
    friction : float
        Coulomb friction of the tool-face contact [-].
    """

    stiffness: float
    damping: float
    mass: float
    name: str = "environment"
    friction: float = 0.5

    def __post_init__(self) -> None:
        for key in ("stiffness", "mass"):
            v = getattr(self, key)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"environment {key}={v!r}: must be > 0 and finite")
        if not (self.damping >= 0 and math.isfinite(self.damping)):
            raise ValueError(f"environment damping={self.damping!r}: must be >= 0 and finite")


#: The moving masses of the paper's two environments [kg] (why: :mod:`semidamp.twin.model`).
ENVIRONMENTS = {"balloon": 0.001, "plate": 0.034}


def environment_for(scenario, mass: float | None = None) -> Environment:
    """The environment body of a scenario: its k_e and b_e, and m_p from
    :data:`ENVIRONMENTS` by the scenario's name (``balloon`` / ``plate``), else the
    balloon's, unless ``mass`` [kg] is given."""
    env = scenario.environment
    kind = next((k for k in ENVIRONMENTS if k in scenario.name), "balloon")
    m = ENVIRONMENTS[kind] if mass is None else float(mass)
    return Environment(env.stiffness, env.damping, m, name=kind)


def contact_time(env: Environment) -> float:
    """The tool–face contact's solref time constant τ_c = :data:`CONTACT_TIME`/ω_e [s],
    ω_e = √(k_e/m_p) (why: :mod:`semidamp.twin.model`)."""
    return CONTACT_TIME / math.sqrt(env.stiffness / env.mass)


def physics_step(env: Environment, period: float = 0.01, tick: float = 0.002) -> float:
    """The physics step h [s] for an environment and a control period (why:
    :mod:`semidamp.twin.model`): the period is cut into servo ticks of at most
    ``tick`` [s] and each tick into equal steps of at most min(1 ms, 0.4 τ_c)."""
    bound = min(0.001, 0.4 * contact_time(env))
    ticks = math.ceil(period / tick - 1e-9)
    steps = math.ceil(period / ticks / bound - 1e-9)
    return period / (ticks * steps)
