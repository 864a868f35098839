"""The tight loop of the batched sampled force loop, with its metric state in registers.

The periods of one region with one sub-step each and no possible crossing (the tight
path of :func:`semidamp.sim.sampled.run_sampled`) make nearly all of a run. Calling
:func:`~semidamp.batch.accum.interval` and :func:`~semidamp.batch.accum.row` for each
of them cost 120–190 ns a period (measured by removing them from the loop, T = 1e-4 s:
free motion, steady contact, λ > 0): ~75 ns each call, mostly the calls themselves
(arrays passed and reference-counted, state read and written through memory); the
loop without them 10–11 ns, the bare recursion with a constant law 6 ns. Here the state
those two touch on an ordinary period is held in local variables, and each period runs
:func:`~semidamp.batch.tight_step.plain` (inlined, shared with the speed-mode loop); a
special period writes the locals back into ``S``, runs the two functions of
:mod:`~semidamp.batch.accum`, and reads the locals again.
"""

from __future__ import annotations

import math

from numba import njit

from . import accum as A
from ._jit import borrowed
from .tight_step import PLAIN, SPECIAL, context, load, nodes_of, plain, rare, store

__all__ = ["law", "surface", "tight"]


@njit(cache=True, inline="always")
def surface(p):
    """(x_fd [m], w [m]) of the parameter row ``p``: x_fd = F_d/k_e (eq. (9), k_e = p[2],
    the law's believed stiffness) and the half-width w = b_v,max/λ of the ramp of b_v
    (inf without a finite b_v,max or without λ; x_fd is 0 without λ, where the law does
    not read it). Constants of a run: a loop computes them once (and again when a learner
    changes p[2]), not at every sample, with the same two divisions the law made there, so
    every command is the same to the bit."""
    fd, ke, lam, bvmax = p[4], p[2], p[7], p[8]
    x_fd = fd / ke if lam > 0.0 else 0.0
    width = bvmax / lam if lam > 0.0 and math.isfinite(bvmax) else math.inf
    return x_fd, width


@njit(cache=True, inline="always")
def law(p, sf, t, x, v, F):
    """F_c [N] of the hybrid controller at a sample (eqs. (3), (7), (9); the compiled
    kernel's arithmetic), for the parameter row ``p`` of :func:`semidamp.batch.parameters`
    and its :func:`surface` ``sf``."""
    n = int(p[17])
    if x >= 0.0:
        fd, kp2, bf, lam, bvmax = p[4], p[5], p[6], p[7], p[8]
        u = (1.0 + kp2) * fd + 0.0 * x + (-bf) * v + (-kp2) * F            # eq. (7)
        if lam > 0.0:                                                       # eq. (9)
            x_fd, width = sf
            if math.isfinite(bvmax) and (x + (-(x_fd + width)) >= 0.0 or x + (-(x_fd - width)) < 0.0):
                bv = bvmax
            else:
                e = x + (-x_fd)
                bv = lam * e if e >= 0.0 else -lam * e
            u = u - bv * v
        return u
    acc = 0.0                                                               # eq. (3)
    for i in range(n - 1, -1, -1):
        acc = acc * t + p[18 + i]
    return acc + (-p[15]) * x + (-p[16]) * v + 0.0 * F


@borrowed
def tight(p, S, stack, k, k_stop, T, x, v, u, has, rt, rx, rv, ru, ke, be, c, kk, cf, nd, h, s0, limit, M):
    """Periods k.. < k_stop of one region with one sub-step each (the tight path of
    ``sim.sampled._tight``): sample, accumulate, propagate exactly, and stop at the first
    period with a possible crossing or a divergence.

    u [N] is the last command (returned if no period runs); (rt, rx, rv, ru) is the previous row (t [s], x [m], ẋ [m/s], F_c [N]) of the open
    segment when ``has``; region: mass M [kg], c = b + b_e [N·s/m], kk = k_e [N/m],
    F = ke x + be ẋ; ``cf`` the sub-step's coefficients, ``nd`` its Gauss–Legendre rows.
    Returns (k, x, v, u, has, rt, rx, rv, ru, sampled).
    """
    st, ctx, ndt = load(S, stack), context(S), nodes_of(nd, ke, be)
    c00, c01, c02, c10, c11, c12 = cf
    h2 = 2.0 * h
    sampled = False
    sf = surface(p)
    while k < k_stop:
        t = k * T
        f = ke * x + be * v
        u = law(p, sf, t, x, v, f)
        code, st = plain(st, ctx, ndt, h, M, c, kk, ke, be, has, rt, rx, rv, ru, ru, t, x, v, u, f)
        if code > PLAIN:
            st = rare(S, stack, st, code, t, f)
        elif code == SPECIAL:            # the state to S, accum's two functions, and back
            store(S, stack, st)
            if has:
                A.interval(S, M, c, kk, ke, be, rt, rx, rv, t, x, v, ru, u, nd, h)
            A.row(S, stack, t, x, f, M, c, kk, ke, be, rt, rx, rv, ru)
            st, ctx = load(S, stack), context(S)
        has, rt, rx, rv, ru = True, t, x, v, u
        x1 = c00 * x + c01 * v + c02 * u
        v1 = c10 * x + c11 * v + c12 * u
        if (s0 * x1 <= 0.0 or not -limit <= x1 <= limit
                or (s0 * v < 0.0 < s0 * v1 and min(s0 * x, s0 * x1) <= h2 * max(-s0 * v, s0 * v1))):
            sampled = True
            break
        x, v = x1, v1
        k += 1
    store(S, stack, st)
    return k, x, v, u, has, rt, rx, rv, ru, sampled
