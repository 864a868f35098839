"""`batch.tight_step.plain` against `batch.accum`, slot for slot, on one contact phase.

The oracle is the accumulator itself: each period of a held-input contact region is
accumulated twice, once by ``accum.interval`` + ``accum.row`` and once as the kernels'
tight loops run it: the state loaded once into locals and carried from period to period
by ``plain`` (with ``rare`` for what it leaves to the arrays), a special period stored,
run by accum and loaded again. After every period the carried state, stored into a copy,
must equal accum's in every slot of the state and of the prominence stack: to the bit,
except accum's scratch slots and ∫|F_c ẋ| dt (see :func:`_differ`). The force rises
through F_d and on, so most periods raise the force scale of the prominence threshold:
those are plain.
"""

from __future__ import annotations

import math

import numpy as np

from semidamp.batch import accum as A
from semidamp.batch.held import held_coefficients
from semidamp.batch.sampled import _nodes
from semidamp.batch.tight_step import PLAIN, SPECIAL, STACK, context, load, nodes_of, plain, rare, store

M, C, KE, BE, FD, H = 10.0, 400.0, 2e4, 20.0, 20.0, 1e-3   # kg, N·s/m, N/m, N·s/m, N, s


def _command(k):
    """A held input [N] that drives F up through F_d with a ripple (peaks and dips)."""
    return 4.0 * FD * min(1.0, k / 150.0) + 3.0 * math.sin(0.35 * k)


#: accum's scratch slots, an interval's message to the row after it (F at its start, an
#: extremum of F inside and its time): read only by that row, so plain leaves them alone
_SCRATCH = [A.EXT_V0, A.EXT_F, A.EXT_T]


def _differ(a, b):
    """The slots of two states that differ (NaN equals NaN), scratch excluded; ∫|F_c ẋ| dt
    to 1e-12 relative (where ẋ keeps its sign and is monotone plain sums it as |F_c||Δx|,
    what accum's Gauss–Legendre nodes sum to, up to rounding)."""
    d = ~((a == b) | (np.isnan(a) & np.isnan(b)))
    if a.ndim == 1:
        d[_SCRATCH] = False
        d[A.ENERGY] = not abs(a[A.ENERGY] - b[A.ENERGY]) <= 1e-12 * abs(a[A.ENERGY])
    return {int(i): (a.flat[i], b.flat[i]) for i in np.flatnonzero(d)}


def _phase(n=400, undecided_at=None):
    """Run n periods both ways; returns the codes plain gave and the scale-raising periods."""
    nd = _nodes(M, C, KE, H)
    c00, c01, c02, c10, c11, c12 = held_coefficients(M, C, KE, H)
    states = []
    for _ in range(2):
        S, stack = A.new_state(FD)
        S[A.TFC] = 0.0                           # a run that starts in contact (as the kernels set it)
        A.begin_segment(S, stack, True, 0.0)
        states.append((S, stack))
    x, v, u = 0.0, 0.01, _command(0)
    for S, stack in states:                     # the first row: always accum's
        A.row(S, stack, 0.0, x, KE * x + BE * v, M, C, KE, KE, BE, 0.0, x, v, u)
    rt, rx, rv, ru = 0.0, x, v, u
    x, v = c00 * x + c01 * v + c02 * u, c10 * x + c11 * v + c12 * u
    codes, raised = [], []
    (SA, stA), (SB, stB) = states
    st, ctx, ndt = load(SB, stB), context(SB), nodes_of(nd, KE, BE)
    for k in range(1, n):
        t, f, u = k * H, KE * x + BE * v, _command(k)
        A.interval(SA, M, C, KE, KE, BE, rt, rx, rv, t, x, v, ru, u, nd, H)
        A.row(SA, stA, t, x, f, M, C, KE, KE, BE, rt, rx, rv, ru)
        if k == undecided_at:                    # a peak of the stack left undecided (see the test)
            SB[A.UNDECIDED] = 1.0
            st = load(SB, stB)
        scale = st[-1]                           # the force scale the carried state holds
        code, st = plain(st, ctx, ndt, H, M, C, KE, KE, BE, True, rt, rx, rv, ru, ru, t, x, v, u, f)
        if k == undecided_at:
            return codes + [code], raised + [abs(f) > scale]
        if code == SPECIAL:                      # as tight.tight: to S, accum, and back
            store(SB, stB, st)
            A.interval(SB, M, C, KE, KE, BE, rt, rx, rv, t, x, v, ru, u, nd, H)
            A.row(SB, stB, t, x, f, M, C, KE, KE, BE, rt, rx, rv, ru)
            st, ctx = load(SB, stB), context(SB)
        elif code > PLAIN:
            st = rare(SB, stB, st, code, t, f)
        SC, stC = SB.copy(), stB.copy()          # the carried state, stored into a copy
        store(SC, stC, st)
        assert not _differ(SA, SC), f"period {k}, code {code}: slots differ {_differ(SA, SC)}"
        assert not _differ(stA, stC), f"period {k}: the prominence stacks differ"
        codes.append(code)
        raised.append(abs(f) > scale)
        rt, rx, rv, ru = t, x, v, u
        x, v = c00 * x + c01 * v + c02 * u, c10 * x + c11 * v + c12 * u
    return codes, raised


def test_plain_matches_accum_slot_for_slot_and_a_new_force_scale_is_plain():
    codes, raised = _phase()
    codes, raised = np.array(codes), np.array(raised)
    assert raised.sum() >= 20                    # the run sets a new force scale many times
    assert (codes[raised] != SPECIAL).all()      # ... and each of those periods is plain
    assert (codes == SPECIAL).sum() < 0.1 * len(codes)
    assert (codes[codes != SPECIAL] & STACK).any()    # grid peaks were pushed through rare


def test_a_new_force_scale_with_an_undecided_peak_is_special():
    codes, raised = _phase()
    k = 1 + int(np.flatnonzero(np.array(raised) & (np.array(codes) != SPECIAL))[0])
    codes, raised = _phase(undecided_at=k)
    assert raised[-1] and codes[-1] == SPECIAL   # its bounds would move with the threshold


def test_root_of_takes_a_bracket_with_two_equal_values():
    """A caller tests a bracket's signs on its own values, so root_of may get one whose two
    ends are equal (here ẋ of a free, frictionless, unforced stretch: constant): it answers
    with a time inside it (no secant through two equal values, no ZeroDivisionError)."""
    from semidamp.batch.locate import root_of
    for which in (0, 1, 2):
        t = root_of(which, 2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1e-3)
        assert 0.0 <= t <= 1e-3
