"""``semidamp.sweep``: one row of figures per point of a box, on any executor.

The points are drawn once, in the caller (:mod:`semidamp.sweeps.space`), and cut into
chunks; a chunk (thousands of points) is the unit of work that an executor runs. Each
point is simulated on its own, so the rows depend only on the scenario, the box and
the seed: serial, a ``concurrent.futures`` pool and a Dask ``Client`` give the same
table, row for row.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..params import ParameterError, Scenario
from .space import Range, axis_scale, check_seed, grid_points, make_axis, make_range, sample_points
from .table import COLUMNS, empty_columns, frame, store_row

__all__ = ["sweep", "run_points", "prepare", "point_scenario", "point_builder", "check_backend", "CHUNK"]

#: Largest number of points per task.
CHUNK = 20000


def _base(scenario, overrides) -> tuple[dict, bool]:
    """(the scenario as nested tables, whether controller.mass follows plant.mass)."""
    from ..scenarios import load_scenario
    if isinstance(scenario, Scenario):
        if overrides:
            raise ParameterError("overrides", overrides, "give overrides with a scenario name or path, "
                                 "or apply them to the Scenario first")
        base, follows = scenario, False
    else:
        base = load_scenario(scenario, overrides=overrides)
        probe = load_scenario(scenario, overrides=list(_items(overrides)) + [f"plant.mass={2 * base.plant.mass + 1!r}"])
        follows = probe.controller.mass == probe.plant.mass
    data = base.to_dict()
    data["scenario"] = {"name": data.pop("name"), "description": data.pop("description")}
    return data, follows


def _items(overrides):
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{k}={v!r}" for k, v in overrides.items()]
    return list(overrides)


def point_scenario(data: dict, follows: bool, keys: Sequence[str], values) -> Scenario:
    """The scenario at one point: ``data`` with ``keys`` set to ``values`` (validated).

    Parameters
    ----------
    data : dict
        The base scenario as nested tables (:meth:`Scenario.to_dict` form).
    follows : bool
        True when the base scenario's controller.mass is plant.mass (left unset).
    keys : sequence of str
        Dotted keys.
    values : sequence of float
        Their values at the point.
    """
    return point_builder(data, follows, keys)(values)


def point_builder(data: dict, follows: bool, keys: Sequence[str]):
    """``values -> Scenario``: :func:`point_scenario` for many points of one box.

    The base scenario is built and validated once; a point rebuilds only the sections
    its keys name, from their tables with the point's values (validated again), and then
    the scenario (its cross-section checks), keeping every other section of the base. So
    it equals ``scenario_from_dict`` of the changed tables, in a fraction of the time,
    and an invalid point raises the same error, naming the same key.

    Parameters
    ----------
    data, follows, keys
        As in :func:`point_scenario`; ``data`` must be a valid scenario (as
        :func:`prepare` returns it), since its base is built first.

    Returns
    -------
    callable
        ``build(values) -> Scenario``; raises :class:`~semidamp.params.ParameterError`
        for a point outside a section's valid values.
    """
    from dataclasses import replace

    from ..params import SECTIONS
    from ..scenarios import scenario_from_dict, section_from_table
    from .space import is_integer_key
    base = scenario_from_dict(data)
    plan = [(key.partition(".")[0], key.partition(".")[2], int if is_integer_key(key) else float) for key in keys]
    free_mass = follows and "plant.mass" in keys and "controller.mass" not in keys
    named = {sec for sec, _, _ in plan} | ({"controller"} if free_mass else set())
    sections = [sec for sec in SECTIONS if sec in named]      # the file's order, as scenario_from_dict checks

    def build(values) -> Scenario:
        changes: dict[str, dict[str, Any]] = {sec: dict(data[sec]) for sec in sections}
        for (sec, name, kind), value in zip(plan, values):
            changes[sec][name] = kind(value)
        if free_mass:
            changes["controller"]["mass"] = None      # resolved to plant.mass by Scenario
        return replace(base, **{sec: section_from_table(sec, table) for sec, table in changes.items()})
    return build


def check_backend(backend: str) -> str:
    """``backend`` if it names one (``"batch"``, ``"scalar"``) that can run here.

    Raises
    ------
    ParameterError
        Another name, or ``"batch"`` without numba (the ``sweep`` extra).
    """
    if backend not in ("batch", "scalar"):
        raise ParameterError("backend", backend, "must be 'batch' or 'scalar'")
    if backend == "batch":
        import importlib.util
        if importlib.util.find_spec("numba") is None:
            raise ParameterError("backend", backend, "the batched kernel needs numba: pip install "
                                 "'semidamp[sweep]', or run the reference simulator with backend='scalar'")
    return backend


def run_points(data: dict, follows: bool, keys: Sequence[str], values: np.ndarray,
               backend: str = "batch") -> dict[str, np.ndarray]:
    """Simulate every point of ``values`` and return the table's columns (one task).

    Parameters
    ----------
    data, follows
        The base scenario (see :func:`point_scenario`).
    keys : sequence of str
        The varied keys.
    values : ndarray, shape (n, len(keys))
        The points.
    backend : str
        ``"scalar"``: :func:`semidamp.simulate` and :func:`semidamp.contact_metrics` per
        point (the reference); ``"batch"``: the batched kernel where it applies
        (:mod:`semidamp.batch`), the scalar path elsewhere.

    Returns
    -------
    dict of str to ndarray
        Columns :data:`~semidamp.sweeps.table.COLUMNS` (without the varied keys), n rows.
    """
    from ..analysis.stability import stability_verdict
    n = len(values)
    cols = empty_columns(n)
    scns = []
    build = point_builder(data, follows, keys)
    for i in range(n):
        try:
            scns.append((i, build(values[i])))
        except Exception as exc:  # noqa: BLE001 - one bad point must not end a sweep of thousands
            store_row(cols, i, None, False, f"{type(exc).__name__}: {exc}", None, None)
    for (i, scn), (metrics, success, message) in zip(scns, _simulate([s for _, s in scns], backend)):
        try:
            stable, rho, _ = stability_verdict(scn)
            store_row(cols, i, metrics, success, message, stable, rho)
        except Exception as exc:  # noqa: BLE001
            store_row(cols, i, metrics, success, f"{message}; stability: {type(exc).__name__}: {exc}", None, None)
    return cols


def _simulate(scenarios, backend: str):
    """(metrics, success, message) of each scenario: the scalar path, or the batched
    kernel where it applies (:func:`semidamp.batch.run`, which falls back by itself)."""
    if check_backend(backend) == "batch":
        from ..batch import run
        return [r[:3] for r in run(scenarios)]
    from ..analysis import contact_metrics
    from ..sim import simulate
    out = []
    for scn in scenarios:
        try:
            res = simulate(scn)
            out.append((contact_metrics(res), res.success, res.message))
        except Exception as exc:  # noqa: BLE001
            out.append((None, False, f"{type(exc).__name__}: {exc}"))
    return out


def prepare(scenario, *, vary=None, samples=None, grid=None, seed=0, overrides=None):
    """Check the request and draw its points (everything :func:`sweep` does before running).

    Returns
    -------
    data : dict
    follows : bool
    keys : list of str
    points : ndarray, shape (n, len(keys))
    """
    if vary and grid:
        raise ParameterError("grid", list(grid), "give either vary (random samples) or grid, not both")
    if not vary and not grid:
        raise ParameterError("vary", None, "nothing to vary: give vary=... with samples=..., or grid=...")
    seed = check_seed(seed)
    data, follows = _base(scenario, overrides)
    if vary:
        ranges = [make_range(k, v) for k, v in (vary.items() if isinstance(vary, Mapping) else
                                                ((r.key, r) for r in vary))]
        if samples is None:
            raise ParameterError("samples", samples, "random sampling needs samples >= 1")
        points = sample_points(ranges, samples, seed)
        keys = [r.key for r in ranges]
        corners = [[r.lo for r in ranges], [r.hi for r in ranges]]
    else:
        if samples is not None:
            raise ParameterError("samples", samples, "a grid has no samples (it runs every grid point)")
        axes = {k: make_axis(k, v) for k, v in grid.items()}
        keys = list(axes)
        points = grid_points(axes)
        corners = [[a.min() for a in axes.values()], [a.max() for a in axes.values()]]
    if len(set(keys)) != len(keys):
        raise ParameterError("vary", keys, "a key is given twice")
    for corner in corners:                       # an invalid bound fails here, before any run
        point_scenario(data, follows, keys, corner)
    return data, follows, keys, points


def _axis_scales(vary, grid) -> dict[str, bool]:
    """{key: True for a log range or axis, False for a linear one}, for the keys whose
    spec says (a grid axis given by its values is left to the plot)."""
    if vary:
        items = vary.items() if isinstance(vary, Mapping) else ((r.key, r) for r in vary)
        return {k: make_range(k, v).log for k, v in items}
    return {k: axis_scale(v) for k, v in grid.items() if axis_scale(v) is not None}


def _gather(futures, bar):
    """Results of the futures in submission order, advancing ``bar`` as each completes."""
    if bar is not None and futures:
        if type(futures[0]).__module__.startswith("distributed"):
            from distributed import as_completed
        else:
            from concurrent.futures import as_completed
        sizes = {id(f): n for f, n in futures}
        for done in as_completed([f for f, _ in futures]):
            bar.update(sizes[id(done)])
    return [f.result() for f, _ in futures]


def sweep(scenario, vary: Mapping[str, Any] | Sequence[Range] | None = None, samples: int | None = None,
          grid: Mapping[str, Any] | None = None, executor=None, seed: int = 0, *, overrides=None,
          chunk_size: int | None = None, progress: bool = False, backend: str = "batch"):
    """Run a scenario at every point of a box and tabulate the figures.

    Parameters
    ----------
    scenario : str, Path or Scenario
        A built-in name, a scenario TOML path, or a Scenario.
    vary : mapping of str to range, optional
        Key → ``"lo:hi"``, ``"log:lo:hi"``, a (lo, hi) pair or a :class:`Range`: random
        points, uniform (or log-uniform) per key; needs ``samples``.
    samples : int, optional
        Number of random points, >= 1.
    grid : mapping of str to axis, optional
        Key → ``"lo:hi:n"``, ``"log:lo:hi:n"``, ``"a,b,c"`` or a sequence: every point of
        the Cartesian product (instead of ``vary``).
    executor : concurrent.futures.Executor or distributed.Client, optional
        Runs the chunks (anything with ``submit(fn, *args)`` returning a future with
        ``result()``); None runs them here, one after another.
    seed : int
        Seed of the random points.
    overrides : mapping or list of str, optional
        Fixed ``key=value`` overrides (``--set``), with a scenario name or path.
    chunk_size : int, optional
        Points per task (default: up to :data:`CHUNK`, at least 16 tasks for small sweeps).
    progress : bool
        Show a progress bar on stderr.
    backend : str
        ``"batch"`` (the default, as the command's): the compiled batched kernel where it
        applies (equal to the scalar figures to 1e-9; needs numba, the ``sweep`` extra),
        scalar elsewhere; ``"scalar"``: the reference simulator at every point.

    Returns
    -------
    pandas.DataFrame
        One row per point: the varied keys, every :func:`~semidamp.contact_metrics` key,
        ``success``, ``message``, ``stable`` and ``spectral_radius`` (the verdict of
        :func:`~semidamp.stability`). Missing figures are NaN. ``attrs`` holds the
        scenario, seed, backend, and the varied keys drawn or spaced on a log scale
        (``log_axes``) or a linear one (``linear_axes``), which the plot follows.

    Raises
    ------
    ParameterError
        An unknown key, a malformed or empty range, samples < 1, vary and grid both given,
        an unknown backend or ``"batch"`` without numba.
    """
    check_backend(backend)
    data, follows, keys, points = prepare(scenario, vary=vary, samples=samples, grid=grid, seed=seed,
                                          overrides=overrides)
    n = len(points)
    size = chunk_size or max(1, min(CHUNK, math.ceil(n / 16)))
    bounds = [(a, min(a + size, n)) for a in range(0, n, size)]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n, unit="run", file=sys.stderr, dynamic_ncols=True)
    try:
        if executor is None:
            parts = []
            for a, b in bounds:
                parts.append(run_points(data, follows, keys, points[a:b], backend))
                if bar is not None:
                    bar.update(b - a)
        else:
            futures = [(executor.submit(run_points, data, follows, keys, points[a:b], backend), b - a)
                       for a, b in bounds]
            parts = _gather(futures, bar)
    finally:
        if bar is not None:
            bar.close()
    cols = {k: np.concatenate([p[k] for p in parts]) for k in COLUMNS}
    scales = _axis_scales(vary, grid)
    return frame(keys, points, cols, attrs={"scenario": data["scenario"]["name"], "seed": seed, "backend": backend,
                                            "log_axes": [k for k in keys if scales.get(k) is True],
                                            "linear_axes": [k for k in keys if scales.get(k) is False]})
