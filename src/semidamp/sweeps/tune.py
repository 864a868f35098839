"""``semidamp.tune``: gains that minimise the worst case over an uncertainty box, certified.

The problem: over the free box (the gains), minimise the worst case over the
uncertainty box (the environment) of one objective of :func:`semidamp.contact_metrics`
— ``"settling"`` (settling_time_s), ``"peak"`` (peak_force_N) or ``"rms"``
(rms_force_error_N) — subject to

- every run succeeds and has the figure (contact made; for settling: settled);
- zero contact losses;
- the peak force at most ``max_peak`` (a number [N] or ``"1.2*force_desired"``);
- the stability certificate (:mod:`semidamp.sweeps.tune_cert`).

The search is seeded: a Latin-hypercube start over the free box (plus the scenario's own
gains), then Nelder–Mead (scipy) from the best start (:mod:`semidamp.sweeps.search`), each
candidate scored on the worst case of a sample of the uncertainty box plus its corners
(the adversarial corners), with the certificate evaluated on a coarse 3-per-key grid. An
infeasible candidate is ranked lexicographically
(:func:`~semidamp.sweeps.search.feasibility_score`): an unstable mode is worse than a
failed or unsettled run, which is worse than a contact loss, which is worse than a peak
over its bound. So the search is led back to the feasible set, and never trades
convergence for a smaller peak. The best candidates then get the full refined
certificate and a fresh, denser validation sample; the first that passes both is the
answer. The same seed gives
the same result on every executor: each point is simulated on its own.
"""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import ParameterError, Scenario
from .search import PENALTY, feasibility_score, minimise
from .space import Range, check_seed, make_range, sample_points

__all__ = ["tune", "TuneResult", "OBJECTIVES", "PENALTY", "parse_max_peak", "evaluate_points"]

#: Objective name → the :func:`~semidamp.contact_metrics` key it minimises.
OBJECTIVES = {"settling": "settling_time_s", "peak": "peak_force_N", "rms": "rms_force_error_N"}
_FIELDS = ("settling_time_s", "peak_force_N", "rms_force_error_N", "contact_losses", "success")


def parse_max_peak(text, force_desired: float) -> float | None:
    """The peak-force bound [N] from a number or ``"<factor>*force_desired"``.

    Parameters
    ----------
    text : str, float or None
        ``60``, ``"60"``, ``"1.2*force_desired"`` or ``"force_desired"``; None: no bound.
    force_desired : float
        F_d [N] of the scenario.

    Returns
    -------
    float or None
    """
    if text is None:
        return None
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        s = str(text).strip().replace(" ", "")
        m = re.fullmatch(r"(?:([0-9.eE+-]+)\*)?force_desired|([0-9.eE+-]+)", s)
        try:
            if m is None:
                raise ValueError
            value = float(m.group(2)) if m.group(2) else float(m.group(1) or 1.0) * force_desired
        except ValueError:
            raise ParameterError("max_peak", text, "must be a number [N] or <factor>*force_desired") from None
    if not (math.isfinite(value) and value > 0):
        raise ParameterError("max_peak", text, "must be a finite force > 0 N")
    return value


def evaluate_points(data: dict, follows: bool, keys, values: np.ndarray, backend: str = "batch") -> np.ndarray:
    """Simulate each point and keep the figures the tuner needs (one executor task).

    Parameters
    ----------
    data, follows
        The base scenario (see :func:`semidamp.sweeps.run.point_scenario`).
    keys : sequence of str
        The keys set at each point (gains, then uncertain keys).
    values : ndarray, shape (n, len(keys))
    backend : str
        ``"batch"`` (the compiled kernel where it applies) or ``"scalar"``.

    Returns
    -------
    ndarray, shape (n, 5)
        settling_time_s [s], peak_force_N [N], rms_force_error_N [N], contact_losses,
        success (1/0); NaN where a figure is None.
    """
    from .run import _simulate, point_builder
    out = np.full((len(values), len(_FIELDS)), np.nan)
    scns, rows = [], []
    build = point_builder(data, follows, keys)
    for i, v in enumerate(values):
        try:
            scns.append(build(v))
            rows.append(i)
        except Exception:  # noqa: BLE001 - an invalid point is a failed run
            out[i, 4] = 0.0
    for i, (m, ok, _msg) in zip(rows, _simulate(scns, backend)):
        out[i, 4] = 1.0 if ok else 0.0
        for j, k in enumerate(_FIELDS[:4]):
            v = None if m is None else m.get(k)
            out[i, j] = np.nan if v is None else float(v)
    return out


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found.

    Parameters
    ----------
    scenario : Scenario
        The scenario with the tuned gains.
    gains : dict of str to float
        Free key → tuned value.
    baseline_gains : dict of str to float
        Free key → the scenario's own value.
    objective : str
        ``"settling"``, ``"peak"`` or ``"rms"``.
    max_peak : float or None
        The peak-force bound [N].
    feasible : bool
        The tuned gains meet every constraint on the validation sample and the
        certificate holds.
    search : dict
        Worst case on the search sample (objective [s or N], peak [N], losses, failed runs).
    validation : dict
        The same on the fresh, denser validation sample, for the tuned gains.
    baseline : dict
        The same on the validation sample, for the scenario's own gains.
    certificate, baseline_certificate : Certificate
        The refined stability certificate over the box (:func:`~semidamp.sweeps.tune_cert.certify`).
    uncertain, free : list of Range
        The boxes.
    evaluations : int
        Candidates scored in the search.
    seed : int
    samples : dict
        Points per candidate in the search and in the validation.
    points : ndarray
        The validation sample (uncertain values), shape (n, len(uncertain)).
    values, baseline_values : ndarray
        The objective at each validation point, tuned and own gains (NaN: no figure).
    """

    scenario: Scenario
    gains: dict
    baseline_gains: dict
    objective: str
    max_peak: float | None
    feasible: bool
    search: dict
    validation: dict
    baseline: dict
    certificate: Any
    baseline_certificate: Any
    uncertain: list
    free: list
    evaluations: int
    seed: int
    samples: dict
    points: np.ndarray = field(repr=False, compare=False)
    values: np.ndarray = field(repr=False, compare=False)
    baseline_values: np.ndarray = field(repr=False, compare=False)

    def summary(self) -> dict:
        """The result as plain values (JSON-friendly)."""
        box = {r.key: [r.lo, r.hi, "log" if r.log else "linear"] for r in self.uncertain}
        free = {r.key: [r.lo, r.hi, "log" if r.log else "linear"] for r in self.free}
        return {"scenario": self.scenario.name, "objective": self.objective,
                "metric": OBJECTIVES[self.objective], "max_peak_N": self.max_peak, "feasible": self.feasible,
                "gains": self.gains, "baseline_gains": self.baseline_gains, "uncertain": box, "free": free,
                "search": self.search, "validation": self.validation, "baseline": self.baseline,
                "certificate": self.certificate.summary(),
                "baseline_certificate": self.baseline_certificate.summary(),
                "evaluations": self.evaluations, "seed": self.seed, "samples": self.samples}


def _ranges(spec, what: str) -> list[Range]:
    if spec is None or len(spec) == 0:
        raise ParameterError(what, spec, "empty box: give at least one key=lo:hi")
    items = spec.items() if isinstance(spec, Mapping) else ((r.key, r) for r in spec)
    out = [make_range(k, v) for k, v in items]
    if len({r.key for r in out}) != len(out):
        raise ParameterError(what, [r.key for r in out], "a key is given twice")
    return out


def _count(name: str, value, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ParameterError(name, value, f"must be a whole number >= {least}")
    return int(value)


def _corners(ranges: list[Range]) -> np.ndarray:
    return np.array([[r.hi if b else r.lo for r, b in zip(ranges, bits)]
                     for bits in np.ndindex(*(2,) * len(ranges))], dtype=float).reshape(-1, len(ranges))


def _unit(ranges: list[Range], values) -> np.ndarray:
    """Inverse of :meth:`Range.spread` (clipped to the box)."""
    return np.array([r.unit(v) for r, v in zip(ranges, values)])


def _spread(ranges: list[Range], z) -> np.ndarray:
    z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
    return np.array([float(r.spread(np.array([u]))[0]) for r, u in zip(ranges, z)])


def _worst(figs: np.ndarray, metric: int, max_peak: float | None) -> dict:
    """Worst case of one candidate over its points, and how far it is from feasible."""
    obj = figs[:, metric]
    ok = (figs[:, 4] == 1.0) & np.isfinite(obj)
    peak = figs[:, 1]
    losses = np.nan_to_num(figs[:, 3], nan=0.0)
    failed = int(np.sum(~ok))
    worst_peak = float(np.nanmax(peak)) if np.isfinite(peak).any() else None
    excess = max(0.0, worst_peak / max_peak - 1.0) if max_peak is not None and worst_peak is not None else 0.0
    viol = failed / len(figs) + float(losses.sum()) / len(figs) + excess
    return {"worst": float(np.max(obj[ok])) if ok.any() and failed == 0 else None,
            "worst_finite": float(np.max(obj[ok])) if ok.any() else None,
            "worst_peak_N": worst_peak, "contact_losses": int(losses.sum()), "failed": failed,
            "converged": int(np.sum(ok & (losses == 0))), "points": len(figs), "violation": viol,
            "peak_excess": excess}


def _map(executor, fn, data, follows, keys, blocks: list[np.ndarray], *extra) -> list:
    if executor is None:
        return [fn(data, follows, keys, b, *extra) for b in blocks]
    futures = [executor.submit(fn, data, follows, keys, b, *extra) for b in blocks]
    return [f.result() for f in futures]


def _blocks(values: np.ndarray, executor, n_tasks: int = 8) -> list[np.ndarray]:
    if executor is None or len(values) <= 1:
        return [values]
    size = max(1, math.ceil(len(values) / n_tasks))
    return [values[a:a + size] for a in range(0, len(values), size)]


def tune(scenario, uncertain: Mapping[str, Any], free: Mapping[str, Any], objective: str = "settling",
         max_peak=None, seed: int = 0, budget: int = 60, *, samples: int = 16, validate: int = 64,
         executor=None, overrides=None, backend: str = "batch", finalists: int = 3,
         progress: bool = False) -> TuneResult:
    """Tune gains for the worst case over an uncertainty box, with a stability certificate.

    Parameters
    ----------
    scenario : str, Path or Scenario
        A built-in name, a scenario TOML path, or a Scenario.
    uncertain : mapping of str to range
        The uncertainty box: key → ``"lo:hi"``, ``"log:lo:hi"``, a (lo, hi) pair or a
        :class:`~semidamp.sweeps.space.Range` (e.g. ``environment.stiffness``).
    free : mapping of str to range
        The free box: the keys tuned (e.g. ``controller.bf``), in the same forms.
    objective : str
        ``"settling"`` (worst settling time [s]), ``"peak"`` (worst peak force [N]) or
        ``"rms"`` (worst RMS force error after first contact [N]).
    max_peak : float or str, optional
        Peak-force bound [N], or ``"<factor>*force_desired"``.
    seed : int
        Seed of the start design and of both samples of the uncertainty box.
    budget : int
        Candidates scored in the search (start design and Nelder–Mead), >= 1.
    samples : int
        Random points of the uncertainty box per candidate (plus its 2^d corners), >= 1.
    validate : int
        Random points of the fresh validation sample (plus the corners), >= 1.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Runs the simulations and stability analyses in chunks; None: here.
    overrides : mapping or list of str, optional
        Fixed ``key=value`` overrides (``--set``), with a scenario name or path.
    backend : str
        ``"batch"`` (the compiled kernel where it applies) or ``"scalar"``.
    finalists : int
        Best candidates given the full certificate and validation, in score order.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    TuneResult

    Raises
    ------
    ParameterError
        An unknown key, a malformed or empty range, an empty box, a key both free and
        uncertain, an unknown objective, a bad ``max_peak``, samples, validate or
        budget < 1, an unknown backend or ``"batch"`` without numba.
    """
    from .run import _base, check_backend, point_scenario
    from .tune_cert import certify, margins
    check_backend(backend)
    if objective not in OBJECTIVES:
        raise ParameterError("objective", objective, f"must be one of {', '.join(OBJECTIVES)}")
    unc, fr = _ranges(uncertain, "uncertain"), _ranges(free, "free")
    both = {r.key for r in unc} & {r.key for r in fr}
    if both:
        raise ParameterError("free", sorted(both), "a key cannot be both free and uncertain")
    budget, samples, seed = _count("budget", budget, 1), _count("samples", samples, 1), check_seed(seed)
    validate, finalists = _count("validate", validate, 1), _count("finalists", finalists, 1)
    data, follows = _base(scenario, overrides)
    base = point_scenario(data, follows, [], [])
    peak_bound = parse_max_peak(max_peak, base.controller.force_desired)
    fkeys, ukeys = [r.key for r in fr], [r.key for r in unc]
    keys = fkeys + ukeys
    own = np.array([float(getattr(getattr(base, k.split(".")[0]), k.split(".")[1])) for k in fkeys])
    for corner in _corners(fr):                   # an invalid bound fails here, before any run
        for ucorner in _corners(unc)[[0, -1]]:
            point_scenario(data, follows, keys, np.concatenate([corner, ucorner]))
    seeds = np.random.SeedSequence(seed).spawn(3)
    corners = _corners(unc)
    search_pts = np.vstack([sample_points(unc, samples, int(seeds[0].generate_state(1)[0])), corners])
    valid_pts = np.vstack([sample_points(unc, validate, int(seeds[1].generate_state(1)[0])), corners])
    metric = _FIELDS.index(OBJECTIVES[objective])
    coarse_axis = [0.0, 0.5, 1.0]
    coarse = np.array([[float(r.spread(np.array([u]))[0]) for r, u in zip(unc, p)]
                       for p in np.array(np.meshgrid(*[coarse_axis] * len(unc), indexing="ij")).reshape(
                           len(unc), -1).T])
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=budget + 2 * finalists + 2, unit="candidate", file=sys.stderr, dynamic_ncols=True)
    cache: dict[tuple, tuple[float, dict]] = {}

    def figures(gains: np.ndarray, pts: np.ndarray) -> np.ndarray:
        vals = np.column_stack([np.tile(gains, (len(pts), 1)), pts])
        return np.vstack(_map(executor, evaluate_points, data, follows, keys, _blocks(vals, executor), backend))

    def score(z) -> float:
        gains = _spread(fr, z)
        key = tuple(gains.tolist())
        if key in cache:
            return cache[key][0]
        w = _worst(figures(gains, search_pts), metric, peak_bound)
        vals = np.column_stack([np.tile(gains, (len(coarse), 1)), coarse])
        m = np.vstack(_map(executor, margins, data, follows, keys, _blocks(vals, executor)))[:, 0]
        w["coarse_margin"] = float(np.min(m))
        unstable = -float(np.min(m)) + 0.01 if np.min(m) <= 0 else 0.0
        w["violation"] += unstable
        s, w["violated"] = feasibility_score(
            w["worst"], unstable=unstable, failed=w["failed"] / w["points"],
            losses=w["contact_losses"] / w["points"], peak_excess=w["peak_excess"])
        cache[key] = (s, w)
        if bar is not None:
            bar.update(1)
        return s

    try:
        minimise(score, len(fr), budget, np.random.default_rng(seeds[2]), start=_unit(fr, own))
        ranked = sorted(cache.items(), key=lambda kv: (kv[1][0], kv[0]))

        def validated(gains):
            figs = figures(np.asarray(gains), valid_pts)
            w = _worst(figs, metric, peak_bound)
            cert = certify(data, follows, fkeys, gains, unc,
                           run=lambda k, v: np.vstack(_map(executor, margins, data, follows, k,
                                                           _blocks(v, executor))))
            if bar is not None:
                bar.update(1)
            return w, cert, figs[:, metric]

        chosen = None
        for gains, (s, w) in ranked[:finalists]:
            vw, cert, vals = validated(gains)
            ok = s < PENALTY and vw["violation"] == 0 and vw["worst"] is not None and cert.holds
            if chosen is None or ok:
                chosen = (gains, w, vw, cert, vals, ok)
            if ok:
                break
        gains, sw, vw, cert, vals, ok = chosen
        bw, bcert, bvals = validated(tuple(own.tolist()))
    finally:
        if bar is not None:
            bar.close()
    tuned = point_scenario(data, follows, fkeys, gains)
    from dataclasses import replace
    tuned = replace(tuned, name=f"{base.name}-tuned")
    return TuneResult(scenario=tuned, gains=dict(zip(fkeys, map(float, gains))),
                      baseline_gains=dict(zip(fkeys, own.tolist())), objective=objective, max_peak=peak_bound,
                      feasible=bool(ok), search=sw, validation=vw, baseline=bw, certificate=cert,
                      baseline_certificate=bcert, uncertain=unc, free=fr, evaluations=len(cache), seed=seed,
                      samples={"search": len(search_pts), "validation": len(valid_pts)}, points=valid_pts,
                      values=vals, baseline_values=bvals)
