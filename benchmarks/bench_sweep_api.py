"""Benchmark: ``semidamp.sweep`` end to end, the batched backend against the scalar one.

Issue 11's first example (``ur10-plate-semiactive`` over k_e, b_e and λ, seeded random
points) in this process, on one core: the whole sweep with ``backend="batch"`` (the
default) against ``backend="scalar"`` (the reference simulator per point) in the same
run, with the rows compared; then where the batched sweep's time goes, stage by stage,
on the same points:

- building and validating the points (:func:`semidamp.sweeps.run.point_builder`), against
  building each from its tables (:func:`semidamp.scenarios.scenario_from_dict`), the way
  a sweep built them before;
- the stability verdict of every row (:func:`semidamp.analysis.stability.stability_verdict`);
- the runs (:func:`semidamp.batch.run`: parameter rows, the compiled loop, the figures).

Run from the repository root: ``python -m benchmarks.bench_sweep_api`` (``make bench``);
``--samples N`` changes :data:`SAMPLES`.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ._common import best_of, print_table, sig

SAMPLES = 2000
SCENARIO = "ur10-plate-semiactive"
VARY = {"environment.stiffness": "log:1e3:3e5", "environment.damping": "0:40", "controller.lam": "log:1e4:1e7"}


def _from_tables(data, keys, values):
    """The point built from its tables with ``scenario_from_dict`` (the way sweeps built
    each point before ``point_builder``; the box here leaves controller.mass alone)."""
    from semidamp.scenarios import scenario_from_dict
    from semidamp.sweeps.space import is_integer_key
    d = {s: dict(t) for s, t in data.items()}
    for key, value in zip(keys, values):
        section, _, name = key.partition(".")
        d[section][name] = int(value) if is_integer_key(key) else float(value)
    return scenario_from_dict(d)


def main(samples: int = SAMPLES) -> None:
    import semidamp as sd
    from semidamp import batch
    from semidamp.analysis.stability import stability_verdict
    from semidamp.sweeps.run import point_builder, prepare

    sd.sweep(SCENARIO, vary=VARY, samples=20, seed=1)                  # load the compiled kernels
    t_batch, fast = best_of(lambda: sd.sweep(SCENARIO, vary=VARY, samples=samples, seed=1), 3)
    t_scalar, ref = best_of(lambda: sd.sweep(SCENARIO, vary=VARY, samples=samples, seed=1, backend="scalar"), 1)
    floats = [c for c in ref.columns if ref[c].dtype == float]
    a, b = fast[floats].to_numpy(), ref[floats].to_numpy()
    both = np.isfinite(a) & np.isfinite(b) & (b != 0)
    worst = float(np.max(np.abs(a[both] - b[both]) / np.abs(b[both]))) if both.any() else 0.0
    same_nan = bool((np.isnan(a) == np.isnan(b)).all())
    same_verdict = bool((fast["stable"] == ref["stable"]).all())

    data, follows, keys, points = prepare(SCENARIO, vary=VARY, samples=samples, seed=1)
    build = point_builder(data, follows, keys)
    t_points, scns = best_of(lambda: [build(v) for v in points], 3)
    t_tables, _ = best_of(lambda: [_from_tables(data, keys, v) for v in points], 1)
    t_verdicts, _ = best_of(lambda: [stability_verdict(s) for s in scns], 3)
    t_runs, _ = best_of(lambda: batch.run(scns), 3)

    print(f"### `semidamp.sweep` end to end: {SCENARIO}, {samples} points, one core\n")
    print_table(("path", "time", "per row", "ratio"), [
        ("`backend=\"batch\"` (the default)", sig(t_batch, 3) + " s", sig(t_batch / samples * 1e3, 3) + " ms",
         f"{t_scalar / t_batch:.1f}× faster"),
        ("`backend=\"scalar\"`", sig(t_scalar, 3) + " s", sig(t_scalar / samples * 1e3, 3) + " ms", "1×"),
    ])
    print(f"\nrows: largest relative difference {worst:.1e}; NaN in the same cells: {same_nan}; "
          f"the same verdicts: {same_verdict}\n")
    print("### the batched sweep's stages, on the same points\n")
    print_table(("stage", "time", "per row", "share of the sweep"), [
        ("points (`point_builder`)", sig(t_points, 3) + " s", sig(t_points / samples * 1e3, 3) + " ms",
         f"{t_points / t_batch:.0%}"),
        ("  built from their tables instead", sig(t_tables, 3) + " s", sig(t_tables / samples * 1e3, 3) + " ms",
         f"({t_tables / t_points:.1f}× the builder)"),
        ("stability verdicts", sig(t_verdicts, 3) + " s", sig(t_verdicts / samples * 1e3, 3) + " ms",
         f"{t_verdicts / t_batch:.0%}"),
        ("runs (`batch.run`)", sig(t_runs, 3) + " s", sig(t_runs / samples * 1e3, 3) + " ms",
         f"{t_runs / t_batch:.0%}"),
    ])


if __name__ == "__main__":
    n = SAMPLES
    if "--samples" in sys.argv:
        n = int(sys.argv[sys.argv.index("--samples") + 1])
    t0 = time.perf_counter()
    main(n)
    print(f"\n({time.perf_counter() - t0:.0f} s)")
