"""The cases of ``semidamp bench-control``: the grid, the four loop classes, the contestants.

A case crosses k_e, b_e, the approach speed v_c and the surface (known, or unknown at a
seeded offset) within one loop class. Every case starts 5 cm before the true surface,
already moving at v_c on the constant-velocity trajectory, and runs 1.5 s past the
nominal touch (0.05/v_c), so a slow approach pays in the time to settle. The loop
classes carry their own plant, gains, sensors and actuator:

=================== ==================================================================
``continuous``      section 5.1 (M = 1 kg, k_p1 = 5000, k_d = 100, k_p2 = 100), continuous time
``sampled-1kHz``    the same gains, force commands held over T = 1 ms
``speed-125Hz``     section 5.2's UR10 speed mode (M = 10, k_p1 = 1000, k_d = 10, k_p2 = 10), T = 8 ms, ideal
``speed-100Hz-real`` the same at T = 10 ms with the ``-real`` sensors (100 Hz force, σ = 0.1 N,
                    15 Hz low-pass; position and velocity noise), 8 ms lag, one period of
                    delay, a = 0.25 m/s², anti-windup on, and k_d = 100: section 5.2's
                    k_d = 10 is unstable in free motion with that lag and delay
                    (spectral radius 1.004; 0.952 with k_d = 100)
=================== ==================================================================

An unknown surface is ``controller.surface = "unknown"`` with the true surface at a
seeded offset, uniform in ±5 mm of the nominal one (it matters to the slow approach,
which slows before the nominal surface; detection is shift-invariant). Every loop class
has them: sampled loops detect by samples with a debounce, the continuous one at the
located force crossings (:mod:`semidamp.sim.detect`).
"""

from __future__ import annotations

import itertools
import zlib
from dataclasses import dataclass

import numpy as np

__all__ = ["Case", "LOOP_CLASSES", "CONTESTANTS", "GRID", "QUICK_GRID", "make_cases", "split_cases",
           "case_overrides", "contestant_overrides", "case_scenario", "START", "SETTLE_WINDOW", "UNKNOWN_OFFSET", "FORCE_DESIRED"]

#: Where every case starts [m] (before the true surface) and the window after the nominal touch [s].
START, SETTLE_WINDOW = -0.05, 1.5
#: Half-width [m] of the seeded offset of an unknown surface.
UNKNOWN_OFFSET = 0.005
#: F_d [N] of every case.
FORCE_DESIRED = 10.0

_SECTION_51 = {"plant.mass": 1.0, "controller.mass": 1.0, "controller.kp1": 5000.0, "controller.kd": 100.0,
               "controller.kp2": 100.0, "controller.bf": 1.0, "controller.lam": 0.0, "actuator.mode": "force"}
_UR10 = {"plant.mass": 1.0, "controller.mass": 10.0, "controller.kp1": 1000.0, "controller.kd": 10.0,
         "controller.kp2": 10.0, "controller.bf": 50.0, "controller.lam": 0.0, "actuator.mode": "velocity",
         "actuator.anti_windup": True}
_REAL = {"sensor.force_period": 0.01, "sensor.force_noise": 0.1, "sensor.force_cutoff": 15.0,
         "sensor.position_noise": 1e-5, "sensor.velocity_noise": 1e-4, "actuator.lag": 0.008, "actuator.delay": 1,
         "actuator.accel_limit": 0.25}

#: Loop class → the overrides that make it (on the dataclass defaults).
LOOP_CLASSES: dict[str, dict] = {
    "continuous": {**_SECTION_51, "controller.period": 0.0},
    "sampled-1kHz": {**_SECTION_51, "controller.period": 1e-3},
    "speed-125Hz": {**_UR10, "controller.period": 0.008},
    "speed-100Hz-real": {**_UR10, **_REAL, "controller.period": 0.01, "controller.kd": 100.0},
}

#: Contestant → (``controller.kind``, overrides): the paper's controller with the true k_e
#: and with the ``ls`` learner, and the baselines.
CONTESTANTS: dict[str, tuple[str, dict]] = {
    "paper": ("paper", {}),
    "paper-learning": ("paper", {"estimator.method": "ls"}),
    "fixed-damping": ("fixed-damping", {}),
    "admittance": ("admittance", {}),
    "impedance-tracking": ("impedance-tracking", {}),
    "slow-approach": ("slow-approach", {}),
}

#: The issue's grid: k_e [N/m], b_e [N·s/m], v_c [m/s], surface.
GRID = {"stiffness": (1e2, 1e3, 1e4, 1e5, 1e6), "damping": (0.0, 2.0, 20.0, 50.0), "speed": (0.03, 0.3, 2.0),
        "surface": ("known", "unknown")}
#: The reduced grid of ``--quick`` and of ``make test``.
QUICK_GRID = {"stiffness": (1e3, 1e5), "damping": (2.0, 20.0), "speed": (0.3,), "surface": ("known", "unknown")}


@dataclass(frozen=True)
class Case:
    """One case of the suite.

    Attributes
    ----------
    loop : str
        A key of :data:`LOOP_CLASSES`.
    stiffness, damping, speed : float
        k_e [N/m], b_e [N·s/m], v_c [m/s].
    surface : str
        ``known`` or ``unknown``.
    offset : float
        The true surface's position [m] in the world frame (0 when known).
    seed : int
        The sensor seed of the case.
    """

    loop: str
    stiffness: float
    damping: float
    speed: float
    surface: str
    offset: float = 0.0
    seed: int = 0

    @property
    def id(self) -> str:
        """``loop/k_e/b_e/v_c/surface``, e.g. ``sampled-1kHz/1e+04/20/0.3/unknown``."""
        return f"{self.loop}/{self.stiffness:.0e}/{self.damping:g}/{self.speed:g}/{self.surface}"

    @property
    def floor(self) -> float:
        """The physical floor of the peak, max(F_d, b_e·v_c) [N]."""
        return max(FORCE_DESIRED, self.damping * self.speed)

    @property
    def peak_bound(self) -> float:
        """The goal line's peak bound, max(1.1·F_d, 1.05·b_e·v_c) [N]."""
        return max(1.1 * FORCE_DESIRED, 1.05 * self.damping * self.speed)


def _seed(text: str) -> int:
    return zlib.crc32(text.encode())


def make_cases(grid: dict | None = None, loops=None, *, seed: int = 0) -> list[Case]:
    """Every case of a grid (default :data:`GRID`) in every loop class (default all).

    Parameters
    ----------
    grid : dict
        ``stiffness``, ``damping``, ``speed`` and ``surface`` tuples.
    loops : iterable of str, optional
    seed : int
        Seeds the unknown surfaces' offsets and the sensors.
    """
    grid = GRID if grid is None else grid
    out = []
    for loop in (LOOP_CLASSES if loops is None else loops):
        for k, b, v, s in itertools.product(grid["stiffness"], grid["damping"], grid["speed"], grid["surface"]):
            case = Case(loop, float(k), float(b), float(v), s)
            h = _seed(f"{seed}:{case.id}")
            offset = float(np.random.default_rng(h).uniform(-UNKNOWN_OFFSET, UNKNOWN_OFFSET)) if s == "unknown" else 0.0
            out.append(Case(loop, float(k), float(b), float(v), s, offset, h % 100000))
    return out


def split_cases(cases, fraction: float = 0.25, *, seed: int = 0) -> tuple[list[Case], list[Case]]:
    """(tuning, evaluation): a seeded ``fraction`` of each loop class's cases for tuning
    (at least one), the rest for evaluation."""
    tune, rest = [], []
    for loop in dict.fromkeys(c.loop for c in cases):
        mine = [c for c in cases if c.loop == loop]
        rng = np.random.default_rng(_seed(f"split:{seed}:{loop}"))
        n = max(1, int(round(fraction * len(mine))))
        pick = set(rng.choice(len(mine), size=min(n, len(mine)), replace=False).tolist())
        tune += [c for i, c in enumerate(mine) if i in pick]
        rest += [c for i, c in enumerate(mine) if i not in pick]
    return tune, rest


def case_overrides(case: Case) -> dict:
    """The scenario overrides of a case (on the dataclass defaults)."""
    T = LOOP_CLASSES[case.loop]["controller.period"]
    o = {**LOOP_CLASSES[case.loop], "controller.force_desired": FORCE_DESIRED,
         "environment.stiffness": case.stiffness, "environment.damping": case.damping,
         "trajectory.kind": "constant_velocity", "trajectory.start": START, "trajectory.velocity": case.speed,
         "initial.position": START, "initial.velocity": case.speed,
         "sim.duration": -START / case.speed + SETTLE_WINDOW, "sensor.seed": case.seed,
         "estimator.period": T if T > 0 else 1e-3}
    if case.surface == "unknown":
        o.update({"controller.surface": "unknown", "environment.surface": case.offset})
    return o


def contestant_overrides(name: str, params: dict) -> dict:
    """The overrides of a contestant with its (tuned) parameters."""
    kind, extra = CONTESTANTS[name]
    return {"controller.kind": kind, "estimator.method": "none", **extra, **params}


def case_scenario(case: Case, name: str, params: dict):
    """The validated :class:`~semidamp.params.Scenario` of a contestant with ``params`` on a case."""
    from ..scenarios import scenario_from_dict
    tables: dict = {}
    for key, value in {**case_overrides(case), **contestant_overrides(name, params)}.items():
        section, _, k = key.partition(".")
        tables.setdefault(section, {})[k] = value
    return scenario_from_dict({"scenario": {"name": case.id}, **tables})
