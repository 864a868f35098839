"""Tuning in the suite: each contestant's search space, the run cost, and the tuner.

Every contestant, the paper's included, is tuned by the tuner of ``semidamp tune``,
:func:`semidamp.sweeps.search.minimise` (a seeded Latin-hypercube start, then Nelder–Mead
in the unit cube), with the same budget of distinct candidates, per loop class, on that
class's tuning cases (:func:`~semidamp.bench.cases.split_cases`):

- the unit cube maps onto the contestant's :data:`SPACES` box, dimension by dimension
  (:meth:`Dim.value`: log-uniform or uniform; values below ``zero_below`` become 0);
- the search starts from the contestant's own values in the loop class
  (:func:`own_values`, clipped into the box: e.g. the loop classes' λ = 0 starts at
  the box's lowest λ);
- a candidate's score is the **mean** of :func:`run_cost` over its tuning cases, run as
  one batch (on the suite's process pool).

Why the mean and not the worst case that ``semidamp tune`` minimises, with its
lexicographic ranking of infeasible candidates
(:func:`~semidamp.sweeps.search.feasibility_score`): ``semidamp tune`` asks for gains
that hold over one uncertainty box, which may be feasible; the suite's tuning cases
span k_e over four decades, b_e·v_c up to 100 N and a 0.25 m/s² actuator, so some of
them no controller can meet (the peak is the environment's b_e·v_c, or the robot
cannot brake in 5 cm). There the worst case would tune every contestant for its
hardest case alone, and the lexicographic penalty (1e12 per infeasible case) would make
the settling time of every other case irrelevant. The suite counts cases won and goal
lines met, case by case, so each contestant is tuned to do well on as many cases as it
can: the mean of a graded cost. The rule is the same for every contestant.

The cost of one run (lower is better), the goal line's parts as numbers, compressed by
log1p where they can be huge so that a smaller disaster still costs less:

    cost = settling [s] (window + 1 + log1p(|F_end − F_d|/F_d) when unsettled)
           + 3·log1p(losses) + 3·log1p(max(0, peak/bound − 1))    (100 + window + 1 for a failed run)
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from ..sweeps.space import Range
from .cases import FORCE_DESIRED, SETTLE_WINDOW, Case, case_scenario

__all__ = ["Dim", "SPACES", "Tuned", "own_values", "run_cost", "tune_contestant", "tuner_seed"]


@dataclass(frozen=True)
class Dim:
    """One tuned parameter: uniform or log-uniform on [low, high]; values below ``zero_below``
    are taken as 0 (a switch-off, e.g. the admittance stiffness)."""

    low: float
    high: float
    log: bool = True
    zero_below: float | None = None

    @property
    def range(self) -> Range:
        """The same box as the tuner's :class:`~semidamp.sweeps.space.Range` (one home of the map)."""
        return Range("", self.low, self.high, self.log)

    def value(self, u: float) -> float:
        """The parameter at ``u`` in [0, 1] (clipped)."""
        v = self.range.value(u)
        return 0.0 if self.zero_below is not None and v < self.zero_below else float(v)

    def unit(self, v: float) -> float:
        """The point of [0, 1] of the value ``v`` (clipped into [low, high]); inverse of :meth:`value`."""
        return self.range.unit(v)


#: Eq. (9)'s gains. b_v,max <= 1e4 N·s/m, the top of fixed damping's b_f range: beyond it the
#: continuous loop's semi-active region is too stiff to integrate in the suite's time.
_FORCE = {"controller.bf": Dim(1.0, 3000.0), "controller.lam": Dim(1e1, 1e9), "controller.bv_max": Dim(10.0, 1e4),
          "controller.kp2": Dim(0.5, 200.0)}

#: Contestant → its tuned parameters (the loop class's own gains k_p1, k_d, M stay fixed).
SPACES: dict[str, dict[str, Dim]] = {
    "paper": dict(_FORCE),
    "paper-learning": dict(_FORCE),
    "fixed-damping": {"fixed_damping.bf": Dim(1.0, 1e4), "fixed_damping.kp2": Dim(0.5, 200.0)},
    "admittance": {"admittance.mass": Dim(0.1, 100.0), "admittance.damping_ratio": Dim(0.1, 10.0),
                   "admittance.stiffness": Dim(0.1, 1e5, zero_below=1.0), "admittance.ft_filter": Dim(0.01, 1.0),
                   "admittance.joint_damping": Dim(0.1, 500.0)},
    "impedance-tracking": {"impedance_tracking.mass": Dim(0.1, 100.0), "impedance_tracking.damping": Dim(1.0, 1e4),
                           "impedance_tracking.rate": Dim(0.1, 1e3)},
    "slow-approach": {"slow_approach.distance": Dim(1e-3, 0.05), "slow_approach.speed": Dim(1e-3, 0.1), **_FORCE},
}


@dataclass
class Tuned:
    """One (contestant, loop class) search.

    Attributes
    ----------
    params : dict
        The best candidate's parameters (the earliest on ties: the start first).
    cost : float
        Its mean run cost over the tuning cases.
    history : list of (dict, float)
        Every candidate scored and its cost, in order (the start first).
    budget : int
        The budget given to the search (distinct candidates; ``len(history)`` is at most it).
    """

    params: dict
    cost: float
    history: list = field(default_factory=list)
    budget: int = 0


def run_cost(row: dict, window: float = SETTLE_WINDOW) -> float:
    """The cost of one run's row (see the module)."""
    if not row.get("success") or row.get("first_contact_s") is None or row.get("peak_force_N") is None:
        return 100.0 + window + 1.0
    settle = row.get("settling_time_s")
    if settle is None:
        fe = row.get("final_force_N")
        miss = 10.0 if fe is None or not math.isfinite(fe) else math.log1p(abs(fe - FORCE_DESIRED) / FORCE_DESIRED)
        settle = window + 1.0 + miss
    over = max(0.0, row["peak_force_N"] / row["peak_bound_N"] - 1.0)
    return float(settle + 3.0 * math.log1p(row.get("contact_losses") or 0) + 3.0 * math.log1p(over))


def own_values(name: str, loop: str) -> dict[str, float]:
    """The contestant's own values of its tuned keys in a loop class (the search's start).

    A baseline key whose default is None falls back to the controller's key of the same
    name (``fixed_damping.kp2`` → ``controller.kp2``), as the controllers do.
    """
    scn = case_scenario(Case(loop, 1e4, 0.0, 0.3, "known"), name, {})
    out = {}
    for key in SPACES[name]:
        section, _, k = key.partition(".")
        v = getattr(getattr(scn, section), k)
        out[key] = float(getattr(scn.controller, k) if v is None else v)
    return out


def tune_contestant(name: str, loop: str, cases, run_batch, *, budget: int, seed: int) -> Tuned:
    """Tune one contestant for one loop class with :func:`~semidamp.sweeps.search.minimise`.

    Parameters
    ----------
    name, loop : str
        A contestant and a loop class.
    cases : list of Case
        The loop class's tuning cases.
    run_batch : callable
        ``run_batch(list of (name, params, case)) -> list of rows`` (in order; in parallel).
    budget : int
        Distinct candidates (>= 1), the same for every contestant.
    seed : int
        Seeds the Latin-hypercube start (:func:`tuner_seed`).

    Returns
    -------
    Tuned
    """
    from ..sweeps import search
    space = SPACES[name]
    keys = sorted(space)
    own = own_values(name, loop)
    history: list = []

    def score(z) -> float:
        params = {k: space[k].value(u) for k, u in zip(keys, z)}
        rows = run_batch([(name, params, c) for c in cases])
        cost = float(np.mean([run_cost(r) for r in rows]))
        history.append((params, cost))
        return cost
    search.minimise(score, len(keys), budget, np.random.default_rng(seed),
                    start=np.array([space[k].unit(own[k]) for k in keys]))
    i = min(range(len(history)), key=lambda j: history[j][1])
    return Tuned(history[i][0], history[i][1], history, budget)


def tuner_seed(seed: int, contestant: str, loop: str) -> int:
    """The seed of one (contestant, loop class) search (stable across runs and machines)."""
    return zlib.crc32(f"{seed}:{contestant}:{loop}".encode())
