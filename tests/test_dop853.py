"""The vectorised DOP853 dense output against scipy's own ``OdeSolution``, bit for bit."""

import numpy as np
import pytest

import semidamp as sd
from semidamp.sim.dop853 import Dop853Table


@pytest.fixture(scope="module")
def nonlinear():
    """The state-dependent-damping segments of paper-fig8 (DOP853 regions)."""
    run = sd.simulate(sd.load_scenario("paper-fig8"))
    segs = [s for s in run.segments if s.A is None and s.sol is not None]
    assert segs
    return segs


def _times(seg, rng):
    """Random times, every step boundary, and a little outside the segment [s]."""
    span = seg.t1 - seg.t0
    return np.concatenate([rng.uniform(seg.t0, seg.t1, 200), seg.sol.ts, seg.t,
                           [seg.t0 - 0.1 * span, seg.t1 + 0.1 * span]])


def test_one_solution_is_scipys_bit_for_bit(nonlinear):
    rng = np.random.default_rng(3)
    for seg in nonlinear:
        tab = Dop853Table.from_solutions([seg.sol])
        t = _times(seg, rng)
        np.testing.assert_array_equal(tab(t), seg.sol(t).T)
        for ti in t[:5]:
            np.testing.assert_array_equal(tab(ti)[0], seg.sol(ti))
        x, v, held = seg.state(t)                # the segment evaluates through the table
        np.testing.assert_array_equal(np.stack([x, v]), seg.sol(t))
        assert np.isnan(held).all()


def test_many_solutions_in_one_table_are_each_solution(nonlinear):
    rng = np.random.default_rng(4)
    tab = Dop853Table.from_solutions([s.sol for s in nonlinear])
    ts = [_times(s, rng) for s in nonlinear]
    which = np.repeat(np.arange(len(nonlinear)), [len(t) for t in ts])
    got = tab(np.concatenate(ts), which)
    want = np.concatenate([s.sol(t).T for s, t in zip(nonlinear, ts)])
    np.testing.assert_array_equal(got, want)


def test_other_solutions_are_refused(nonlinear):
    assert Dop853Table.from_solutions([]) is None
    assert Dop853Table.from_solutions([object()]) is None
    assert Dop853Table.from_solutions([s.sol for s in nonlinear][::-1]) is None     # out of time order


def test_a_pickled_segment_leaves_its_table_behind(nonlinear):
    import pickle
    seg = nonlinear[0]
    t = np.linspace(seg.t0, seg.t1, 7)
    want = seg.state(t)                          # builds the table
    assert seg._table
    back = pickle.loads(pickle.dumps(seg))
    assert back._table is None
    for a, b in zip(back.state(t), want):
        np.testing.assert_array_equal(a, b)
