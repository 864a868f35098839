"""The batched refinement paths give the answers of the one-at-a-time ones."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import semidamp as sd
from semidamp.analysis import intervals
from semidamp.analysis.series import bounded_min

#: Runs with many short segments (sampled chatter, bounces) and a lag-0 speed-mode run.
RUNS = {"chatter": ("paper-fig4", {"controller.period": 1e-3}),
        "bounces": ("paper-fig4", {"environment.damping": 0.0, "sim.duration": 3.0}),
        "speed mode": ("ur10-balloon-semiactive", {})}


@pytest.mark.parametrize("name", list(RUNS))
def test_table_of_short_segments_matches_segment_by_segment(name, monkeypatch):
    scn, overrides = RUNS[name]
    res = sd.simulate(sd.load_scenario(scn, overrides))
    batched = sd.contact_metrics(res)
    monkeypatch.setattr(intervals, "SHORT", 0)          # every segment on its own
    single = sd.contact_metrics(res)
    assert batched.keys() == single.keys()
    for k, a in batched.items():
        b = single[k]
        if isinstance(a, float) and isinstance(b, float):
            assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12), (k, a, b)
        else:
            assert a == b, (k, a, b)


def test_bounded_min_takes_the_steps_of_scipys_bounded_search():
    rng = np.random.default_rng(3)
    n = 40
    coef = rng.normal(size=(n, 5))
    lo = rng.uniform(-2.0, 0.0, n)
    hi = lo + rng.uniform(0.0, 3.0, n)
    hi[:3] = lo[:3]                                    # empty ranges stop at once
    kink = rng.uniform(-1.0, 1.0, n)                   # |t − kink| makes some minima one-sided

    def f(t, idx):
        c = coef[idx]
        return c[:, 0] * t ** 4 + c[:, 1] * t ** 3 + c[:, 2] * t ** 2 + c[:, 3] * t + np.abs(c[:, 4]) * np.abs(t - kink[idx])
    xatol = 1e-12 * np.maximum(1.0, np.abs(hi))
    x, fx = bounded_min(f, lo, hi, xatol)
    for i in range(n):
        def g(t, i=i):
            return float(f(np.array([t]), np.array([i]))[0])
        ref = minimize_scalar(g, bounds=(lo[i], hi[i]), method="bounded",
                              options={"xatol": float(xatol[i]), "maxiter": 200})
        assert float(ref.x) == x[i] and float(ref.fun) == fx[i], i
