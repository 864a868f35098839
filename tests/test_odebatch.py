"""The DOP853 segments refined together (OdeBatch) against the segment-by-segment path, bit for bit."""

import math

import numpy as np
import pytest

import semidamp as sd
from semidamp.analysis.dense import DenseRefiner
from semidamp.analysis.intervals import _brent_scalar, quadrature
from semidamp.analysis.odebatch import OdeBatch
from semidamp.analysis.series import illinois
from semidamp.sim.result import Segment


@pytest.fixture(scope="module")
def run():
    """paper-fig8-learning: hundreds of DOP853 regions (the estimate changes the law)."""
    return sd.simulate(sd.load_scenario("paper-fig8-learning"))


@pytest.fixture(scope="module")
def batch(run):
    b = OdeBatch.build(run.segments)
    assert b is not None and len(b.ids) > 100
    return b


def test_values_are_the_segments_own(run, batch):
    rng = np.random.default_rng(5)
    pick = rng.choice(batch.ids, 40, replace=False)
    ts = [rng.uniform(run.segments[i].t0, run.segments[i].t1, 30) for i in pick]
    got = batch.values(np.concatenate(ts), np.repeat(batch.pos[pick], 30))
    for k, (i, t) in enumerate(zip(pick, ts)):
        want = run.segments[i].sample(t)
        for name in ("x", "xdot", "force", "command"):
            np.testing.assert_array_equal(got[name][30 * k:30 * (k + 1)], want[name])


def test_brent_searches_side_by_side_are_scipys_one_by_one(run, batch):
    rng = np.random.default_rng(6)
    pick = rng.choice(batch.ids, 30, replace=False)
    a = np.array([run.segments[i].t0 for i in pick])
    b = np.array([run.segments[i].t1 for i in pick])
    lo = a + rng.uniform(0.0, 0.3, 30) * (b - a)
    hi = np.where(np.arange(30) % 7 == 0, lo, b)                 # some empty ranges
    key = rng.random(30) < 0.5
    sign = rng.choice([-1.0, 1.0], 30)
    t, v = batch.brent_extrema(pick, lo, hi, key, sign)
    for k, i in enumerate(pick):
        ref = _brent_scalar(run.segments[i], lo[k:k + 1], hi[k:k + 1], key[k:k + 1], sign[k:k + 1])
        assert (t[k], v[k]) == (ref[0][0], ref[1][0])


def test_split_energy_is_each_segments_own(run, batch):
    ref = DenseRefiner(run.to_log(), run.segments)
    ref._ode = False                             # this refiner: segment by segment
    gx = ref.log.command * ref.log.xdot
    split = {int(i): ref._energy_parts(i, gx)[1] for i in batch.ids}
    split = {i: j for i, j in split.items() if len(j)}
    assert len(split) >= 3
    got = batch.split_energy(split)
    for i, j in split.items():
        assert got[i] == ref._split(i, j, "energy", 0.0, -math.inf)


def test_metrics_are_bit_for_bit_the_segment_by_segment_ones(run):
    new = sd.contact_metrics(run)
    try:
        DenseRefiner.batch = Segment.tabled = False
        old = sd.contact_metrics(run)
    finally:
        DenseRefiner.batch = Segment.tabled = True
    assert new.keys() == old.keys()
    for k in new:
        assert new[k] == old[k] or (new[k] != new[k] and old[k] != old[k]), k


def test_grouped_illinois_is_illinois_per_group():
    rng = np.random.default_rng(7)
    n = 60
    freq = rng.uniform(0.5, 20.0, n)             # roots of sin(freq u) − level on [0, π/(2 freq)]
    level = rng.uniform(0.05, 0.95, n)
    a, b = np.zeros(n), np.pi / (2.0 * freq)

    def f(u, idx):
        return np.sin(freq[idx] * u) - level[idx]
    fa, fb = f(a, np.arange(n)), f(b, np.arange(n))
    group = np.repeat(np.arange(12), 5)
    got = illinois(f, a, b, fa, fb, group=group)
    for g in range(12):
        s = np.flatnonzero(group == g)
        want = illinois(lambda u, s=s: f(u, s), a[s], b[s], fa[s], fb[s])
        np.testing.assert_array_equal(got[s], want)


def test_grouped_quadrature_is_quadrature_per_group():
    rng = np.random.default_rng(8)
    n = 40
    dt = rng.uniform(0.1, 1.0, n)
    group = np.sort(rng.integers(0, 6, n))
    cut = rng.uniform(0.0, 1.0, n)
    every = np.arange(n)
    cuts = [(every, np.zeros(n)), (every, np.ones(n)), (every, cut)]
    coef = rng.standard_normal((n, 3))

    def values(rr, un):
        p = coef[rr, 0, None] + coef[rr, 1, None] * un + coef[rr, 2, None] * un * un
        return {"command": p, "xdot": np.ones_like(p)}
    got = quadrature(cuts, dt, values, "energy", 0.0, group=group)
    for k, g in enumerate(np.unique(group)):
        s = np.flatnonzero(group == g)
        pos = {int(r): m for m, r in enumerate(s)}
        sub = [(np.array([pos[int(r)] for r in c[0][np.isin(c[0], s)]]), c[1][np.isin(c[0], s)]) for c in cuts]
        want = quadrature(sub, dt[s], lambda rr, un, s=s: values(s[rr], un), "energy", 0.0)
        assert got[k] == want
