"""Running the suite: one run per (contestant, parameters, case), in parallel, into rows.

:func:`run_suite` tunes every contestant per loop class on the tuning cases with the
tuner of ``semidamp tune`` (:func:`~semidamp.bench.tuning.tune_contestant`, equal budget),
evaluates every case with the tuned parameters, runs the fixed-damping reference scan of
the goal line, and returns a :class:`SuiteResult`. Runs are deterministic (seeded
sensors, seeded searches), so the rows do not depend on the number of workers.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..params import ParameterError
from .cases import CONTESTANTS, GRID, case_scenario, make_cases, split_cases
from .goal import REFERENCE_BF, goal_met, references, winners
from .tuning import tune_contestant, tuner_seed

__all__ = ["evaluate", "run_rows", "run_suite", "SuiteResult", "METRICS"]

#: The contact metrics kept per run.
METRICS = ("first_contact_s", "impact_velocity_mps", "peak_force_N", "contact_losses", "settling_time_s",
           "settled_at_s", "energy_J", "rms_force_error_N", "final_force_N")


def _num(v):
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else v


def evaluate(task) -> dict:
    """One run: ``task = (contestant, parameters, case)`` → its row (metrics, the stability
    verdict of the described law, the goal line's inputs). A failure is a row, never an
    exception."""
    name, params, case = task
    from ..analysis import contact_metrics, stability
    from ..sim import simulate
    row = {"contestant": name, "case": case.id, "loop": case.loop, "stiffness": case.stiffness,
           "damping": case.damping, "speed": case.speed, "surface": case.surface, "offset_m": case.offset,
           "floor_N": case.floor, "peak_bound_N": case.peak_bound, "params": json.dumps(params, sort_keys=True)}
    try:
        scn = case_scenario(case, name, params)
        with warnings.catch_warnings(), np.errstate(all="ignore"):   # diverging runs overflow: they are data
            warnings.simplefilter("ignore", RuntimeWarning)
            res = simulate(scn)
            m = contact_metrics(res)
            try:
                row["stable"] = bool(stability(scn)["stable"])
            except (TypeError, ValueError):
                row["stable"] = None
        row.update(success=bool(res.success), message=res.message)
        row.update({k: _num(m[k]) for k in METRICS})
    except Exception as exc:                           # a failed run is data
        row.update(success=False, message=f"{type(exc).__name__}: {exc}".splitlines()[0], stable=None)
        row.update({k: None for k in METRICS})
    peak = row.get("peak_force_N")
    row["peak_over_floor"] = None if peak is None else peak / case.floor
    return row


def run_rows(tasks, pool=None, done=None) -> list[dict]:
    """Rows of many tasks, in order (on ``pool``, a ``concurrent.futures`` executor, if given);
    ``done()``, if given, is called once per finished row (a progress bar's tick)."""
    tasks = list(tasks)
    rows = []
    for row in (map(evaluate, tasks) if pool is None or len(tasks) < 2 else pool.map(evaluate, tasks)):
        rows.append(row)
        if done is not None:
            done()
    return rows


@dataclass
class SuiteResult:
    """What :func:`run_suite` found.

    Attributes
    ----------
    rows : list of dict
        One per (contestant, case), tuned parameters; ``split`` is ``tuning`` or ``evaluation``.
    reference_rows : list of dict
        The fixed-damping reference scan (``contestant`` ``fixed-damping-ref``).
    tuned : dict
        (contestant, loop) → :class:`~semidamp.bench.tuning.Tuned`.
    winners : dict
        Case id → winner.
    references : dict
        Case id → the reference settling time [s] or None.
    settings : dict
        Grid, budget, seed, split fraction, tuner, workers, wall time.
    """

    rows: list = field(default_factory=list)
    reference_rows: list = field(default_factory=list)
    tuned: dict = field(default_factory=dict)
    winners: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)


def _say(progress, text, bar=None):
    """One progress line on stderr (above the progress bar, when one runs)."""
    if bar is not None:
        bar.write(f"bench-control: {text}", file=sys.stderr)
    elif progress:
        print(f"bench-control: {text}", file=sys.stderr, flush=True)


def run_suite(grid=None, *, budget: int = 24, seed: int = 0, fraction: float = 0.25, workers: int = 1,
              loops=None, contestants=None, reference_bf=REFERENCE_BF,
              progress: bool = False) -> SuiteResult:
    """Tune, evaluate and judge every contestant on every case (see the module).

    Parameters
    ----------
    grid : dict, optional
        :data:`~semidamp.bench.cases.GRID` by default.
    budget : int
        Distinct candidates per contestant and loop class (the same for all).
    seed : int
        Seeds the split, the unknown surfaces, the sensors and the tuner.
    fraction : float
        Share of each loop class's cases used for tuning.
    workers : int
        Processes.
    loops, contestants : iterable of str, optional
        Subsets (default all).
    reference_bf : sequence of float
        The fixed-damping reference scan's b_f [N·s/m].
    progress : bool
        A progress bar over every run, and one line per stage, on stderr.
    """
    t0 = time.perf_counter()
    names = list(CONTESTANTS if contestants is None else contestants)
    cases = make_cases(grid, loops, seed=seed)
    loop_names = list(dict.fromkeys(c.loop for c in cases))
    tune_cases, judged = split_cases(cases, fraction, seed=seed)
    short = [lp for lp in loop_names if not any(c.loop == lp for c in judged)]
    if short:
        n = sum(c.loop == short[0] for c in cases)
        raise ParameterError("grid", f"{n} case(s) in {short[0]}",
                             "the tuning split leaves no case to judge: give at least 2 cases per loop class")
    tuning_ids = {c.id for c in tune_cases}
    out = SuiteResult()
    bar = None
    if progress:                       # every run of the suite: each search scores exactly its budget
        from tqdm import tqdm
        n_runs = sum(budget * sum(c.loop == loop for c in tune_cases) for loop in loop_names for _ in names)
        n_runs += len(cases) * (len(names) + len(reference_bf))        # evaluation, the reference scan
        bar = tqdm(total=n_runs, unit="run", file=sys.stderr, dynamic_ncols=True, desc="bench-control")
    tick = None if bar is None else (lambda: bar.update(1))
    # spawned, not forked: the searches run in threads, and a fork while another thread holds a
    # lock (an import, the executor's own) leaves a worker deadlocked
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) \
        if workers > 1 else None
    try:
        def tune(name, loop):
            tc = [c for c in tune_cases if c.loop == loop]
            d = tune_contestant(name, loop, tc, lambda tasks: run_rows(tasks, pool, tick), budget=budget,
                                seed=tuner_seed(seed, name, loop))
            _say(progress, f"tuned {name} for {loop} on {len(tc)} cases, {len(d.history)} candidates "
                           f"(cost {d.cost:.3g})", bar)
            return d
        # every (contestant, loop) search at once, so the workers stay busy; each is seeded alone
        pairs = [(n, loop) for loop in loop_names for n in names]
        with ThreadPoolExecutor(max_workers=len(pairs)) as threads:
            for pair, d in zip(pairs, threads.map(lambda p: tune(*p), pairs)):
                out.tuned[pair] = d
        t_tuned = time.perf_counter()
        out.rows = run_rows([(n, out.tuned[(n, c.loop)].params, c) for c in cases for n in names], pool, tick)
        t_evaluated = time.perf_counter()
        _say(progress, f"evaluated {len(out.rows)} runs", bar)
        kp2 = {loop: out.tuned[("fixed-damping", loop)].params.get("fixed_damping.kp2")
               for loop in loop_names} if "fixed-damping" in names else {}
        ref_tasks = []
        for c in cases:
            base = {} if kp2.get(c.loop) is None else {"fixed_damping.kp2": kp2[c.loop]}
            ref_tasks += [("fixed-damping", {**base, "fixed_damping.bf": bf}, c) for bf in reference_bf]
        out.reference_rows = run_rows(ref_tasks, pool, tick)
        _say(progress, f"ran the fixed-damping reference scan ({len(out.reference_rows)} runs)", bar)
        t_done = time.perf_counter()
    finally:
        if bar is not None:
            bar.close()
        if pool is not None:
            pool.shutdown()
    for r in out.rows:
        r["split"] = "tuning" if r["case"] in tuning_ids else "evaluation"
    for r in out.reference_rows:
        r["contestant"] = "fixed-damping-ref"
    out.references = references(out.reference_rows)
    for r in out.rows:
        r["reference_settling_s"] = out.references.get(r["case"])
        r["goal"] = goal_met(r, r["reference_settling_s"])
    out.winners = winners(out.rows, names)
    for r in out.rows:
        r["winner"] = out.winners[r["case"]] == r["contestant"]
    out.settings = {"grid": {k: list(v) for k, v in (GRID if grid is None else grid).items()},
                    "budget": budget, "seed": seed, "fraction": fraction, "workers": workers,
                    "tuner": "semidamp.sweeps.search.minimise", "score": "mean run_cost over the tuning cases",
                    "contestants": names,
                    "reference_bf": list(reference_bf), "cases": len(cases), "tuning_cases": len(tune_cases),
                    "tuning_runs": sum(len(d.history) * sum(c.loop == loop for c in tune_cases)
                                       for (_, loop), d in out.tuned.items()),
                    "wall_s": time.perf_counter() - t0, "wall_tuning_s": t_tuned - t0,
                    "wall_evaluation_s": t_evaluated - t_tuned, "wall_reference_s": t_done - t_evaluated}
    return out

