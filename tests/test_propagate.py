"""HeldInput2 against scipy.linalg.expm and against expm(A t) in exact decimal arithmetic.

How errors are measured. For z = [x, v, u] and the step t, output i of a result is
compared with the reference in units of

    scale_i = Σ_j |Φ_ij z_j| + |t ż_i(t)| + Σ_p |∂z_i(t)/∂log p|,   p in (k/M, c/M, 1/M),

what relative changes of 1 in each datum (x, v, u, t and the three entries of A)
change z_i(t) by, to first order (Φ = expm(A t)). A method whose backward error is
a few roundings in each datum has errors of a few eps (2.2e-16) in this unit, and no
method can do better in general: a state that passes through zero mid-step, or a
phase after many periods, is only as well determined as that. Plain relative error
|Δz_i|/|z_i| would demand the impossible at a zero of z_i; a norm of the whole
matrix would hide a wrong tiny entry (x←v is 1e-40 next to x←u = 1e6 for tiny k).

Tolerances (never widened to pass):

- against the exact decimal reference: ``TOL = 1e-13`` in every regime (the brief's
  target); the largest error seen over the grid below, ρt up to 1000, and 3000
  random plants and steps is 5.5e-16 (2.5 eps). Without the three terms of A's
  entries in the unit (t, x, v and u only) it is still below 6e-16 for ρt <= 30,
  and 6e-15 at ρt = 1000 underdamped: the phase after 160 periods;
- against ``scipy.linalg.expm``: the same 1e-13, where expm itself is that accurate.
  expm is not componentwise accurate on this badly scaled matrix when ρt is large
  (ρ the spectral radius of the 2×2 block): measured against the decimal reference,
  it is within 2e-14 for ρt <= 3, 8e-14 near ρt = 4, 2e-8 at ρt = 20 and wrong by
  orders of magnitude in small entries at ρt >= 100. So the expm comparisons use
  ρt <= 2 (the sampled loop's sub-steps have ρt <= 0.25) and the exact reference
  covers the rest.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from semidamp.sim.propagate import HeldInput2

TOL = 1e-13
TINY = np.finfo(float).tiny     # 2.2e-308, the smallest normal double
EXPM_RHO_T = 2.0       # ρt up to which scipy's expm is itself accurate to well below TOL


def a_matrix(M, c, k):
    """A of ż = A z, z = [x, ẋ, u], with the float entries the propagator uses."""
    return np.array([[0.0, 1.0, 0.0], [-k / M, -c / M, 1.0 / M], [0.0, 0.0, 0.0]])


def _mul(X, Y):
    n = len(X)
    return [[sum((X[i][m] * Y[m][j] for m in range(n) if X[i][m] and Y[m][j]), Decimal(0))
             for j in range(n)] for i in range(n)]


def _expm_decimal(X, digits):
    """exp(X) by scaling, Taylor series and squaring, in ``digits`` significant digits."""
    n = len(X)
    norm, j = max(sum(abs(x) for x in row) for row in X), 0
    while norm > Decimal(2) ** -8:
        norm, j = norm / 2, j + 1
    X = [[x / 2 ** j for x in row] for row in X]
    E = [[Decimal(int(i == m)) for m in range(n)] for i in range(n)]
    term, tiny = [row[:] for row in E], Decimal(10) ** (-digits - 5)
    for m in range(1, 1000):
        term = [[x / m for x in row] for row in _mul(term, X)]
        E = [[E[i][jj] + term[i][jj] for jj in range(n)] for i in range(n)]
        if max(abs(x) for row in term for x in row) < tiny:
            break
    for _ in range(j):
        E = _mul(E, E)
    return E


def _digits(M, c, k, t):
    """Decimal digits for the reference: squaring forms small entries as differences of
    products of the largest ones, so it needs log10(largest/smallest) digits more than
    the 40 kept (down to the underflow of doubles, where an entry is 0)."""
    est = np.abs(np.vstack([expm(a_matrix(M, c, k) * t)[:2].ravel(),
                            np.array(HeldInput2(M, c, k).coefficients(t))]))
    structural = 2 if k == 0.0 else 0          # v←x is exactly 0 in both
    nz = est[est > 0.0]
    lo = -324.0 if nz.size < est.size - structural else math.log10(nz.min())
    return 40 + int(max(0.0, math.log10(est.max()) - lo))


def exact(M, c, k, t):
    """expm(A t)[:2] of the float A and t in exact arithmetic (enough decimal digits),
    with the first-order changes of Φ: t dΦ/dt and dΦ/dlog p for the entries p of A's
    second row (Fréchet derivatives from the block matrix [[X, E], [0, X]]).

    Returns (Φ, [t dΦ/dt, dΦ/dlog(k/M), dΦ/dlog(c/M), dΦ/dlog(1/M)]) as float arrays.
    """
    A, digits = a_matrix(M, c, k), _digits(M, c, k, t)
    with localcontext() as ctx:
        ctx.prec = digits
        X = [[Decimal(float(A[i, j])) * Decimal(float(t)) for j in range(3)] for i in range(3)]
        P = _expm_decimal(X, digits)
        sens = [_mul(X, P)]
        for j in range(3):
            Z = [[Decimal(0)] * 6 for _ in range(6)]
            for a in range(3):
                for b in range(3):
                    Z[a][b] = Z[a + 3][b + 3] = X[a][b]
            Z[1][j + 3] = X[1][j]          # E = X[1][j] at (1, j): d/dlog of that entry
            if X[1][j]:
                sens.append([row[3:] for row in _expm_decimal(Z, digits)[:3]])

        def f(m):
            return np.array([[float(m[i][j]) for j in range(3)] for i in range(2)])
        return f(P), [f(s) for s in sens]


def scale(phi, sens, z):
    """The error unit of each output for the state z (see the module docstring)."""
    z = np.asarray(z, dtype=float)
    return np.abs(phi) @ np.abs(z) + sum(np.abs(s @ z) for s in sens)


def error(got, phi, sens, z):
    """Largest error of the outputs ``got`` against Φ z, in units of :func:`scale`; an
    absolute error up to the smallest normal double is not counted (below it a double
    has no relative precision: e^(-737) = 1.4e-320 carries 10 bits)."""
    z = np.asarray(z, dtype=float)
    miss = np.maximum(np.abs(np.asarray(got) - phi @ z) - TINY, 0.0)
    return float(np.max(miss / np.maximum(scale(phi, sens, z), TINY)))


def coefficient_error(p, t, ref_phi, sens):
    """Largest error of the 6 coefficients, each in units of its own column's scale."""
    got = np.array(p.coefficients(t)).reshape(2, 3)
    return max(error(got[:, j], ref_phi, sens, np.eye(3)[j]) for j in range(3))


def rho(M, c, k):
    """Spectral radius of the 2×2 block [1/s]."""
    return HeldInput2(M, c, k).rho


def from_zeta(M, zeta, k):
    """(M, c, k) with damping ratio ζ = c / (2 sqrt(k M))."""
    return M, 2.0 * zeta * math.sqrt(k * M), k


# -- the regimes, by name: (M, c, k) and the ρt (or t for ρ = 0) of the steps --------
RHO_T = (1e-12, 1e-6, 1e-3, 0.05, 0.25, 0.7, 1.0, 2.0, 2.49, 2.51, 5.0, 30.0)
REGIMES = {
    "undamped": from_zeta(1.0, 0.0, 1e4),
    "underdamped 0.01": from_zeta(1.0, 0.01, 1e4),
    "underdamped 0.5": from_zeta(2.0, 0.5, 3e3),
    "critical": (1.0, 200.0, 1e4),
    "near-critical 1-1e-8": from_zeta(1.0, 1.0 - 1e-8, 1e4),
    "near-critical 1+1e-8": from_zeta(1.0, 1.0 + 1e-8, 1e4),
    "fig. 5 contact 1.005": from_zeta(10.0, 1.005, 5e3),
    "overdamped 1.5": from_zeta(1.0, 1.5, 1e4),
    "overdamped 100": from_zeta(1.0, 100.0, 1e4),
    "tiny k": (10.0, 0.5, 1e-6),
    "tiny k undamped": (10.0, 0.0, 1e-6),
    "tiny k near-critical": from_zeta(10.0, 1.0 + 1e-8, 1e-6),
    "large k": from_zeta(1.0, 0.3, 1e12),
    "large k critical": from_zeta(1.0, 1.0, 1e12),
    "heavily damped": (1.0, 1e6, 1.0),
    "free, friction": (2.0, 3.0, 0.0),
}
FREE_T = (0.0, 1e-300, 1e-9, 1e-3, 1.0, 1e3)


def regime_cases():
    for name, (M, c, k) in REGIMES.items():
        for rt in RHO_T:
            yield pytest.param(M, c, k, rt / rho(M, c, k), id=f"{name}-rho_t={rt:g}")
    for t in FREE_T:
        yield pytest.param(2.0, 0.0, 0.0, t, id=f"free, no friction-t={t:g}")


@pytest.mark.parametrize("M, c, k, t", list(regime_cases()))
def test_coefficients_equal_exact_expm_in_every_regime(M, c, k, t):
    p = HeldInput2(M, c, k)
    phi, sens = exact(M, c, k, t)
    assert coefficient_error(p, t, phi, sens) <= TOL
    r = rho(M, c, k) * t
    if r <= EXPM_RHO_T:     # and scipy's expm, where it is itself accurate
        ref = expm(a_matrix(M, c, k) * t)[:2]
        assert coefficient_error(p, t, ref, sens) <= TOL


def test_heavy_damping_where_exp_of_the_fast_mode_underflows():
    # c dt / M up to 1e7: e^(-c dt/M) is 0, the slow mode e^(-k dt/c) is not
    for c, t in ((1e4, 0.1), (1e6, 1e-3), (1e6, 10.0), (1e7, 1.0)):
        p = HeldInput2(1.0, c, 1.0)
        coefs = p.coefficients(t)
        assert all(math.isfinite(x) for x in coefs)
        phi, sens = exact(1.0, c, 1.0, t)
        assert coefficient_error(p, t, phi, sens) <= TOL
        assert coefs[0] == pytest.approx(math.exp(-t / c), rel=1e-6)     # the slow mode


def test_tiny_stiffness_keeps_the_input_response():
    # M = 10, k = 1e-6: Φ11 = 1 - O(1e-7 t²), so x←u = (1 - Φ11)/k would keep few
    # digits; the exact x←u is positive and well conditioned
    for c in (0.0, 1e-3, 1.0, 1e3):
        p = HeldInput2(10.0, c, 1e-6)
        for t in (1e-3, 1.0, 30.0, 1e3):
            phi, sens = exact(10.0, c, 1e-6, t)
            got = p.coefficients(t)
            assert got[2] == pytest.approx(phi[0, 2], rel=4 * np.finfo(float).eps)
            assert coefficient_error(p, t, phi, sens) <= TOL


@pytest.mark.parametrize("zeta", [1.0 - 1e-8, 1.0, 1.0 + 1e-8, 1.0 - 1e-12, 1.0 + 1e-12, 1.005])
def test_near_critical_damping(zeta):
    M, c, k = from_zeta(10.0, zeta, 5e3)
    p = HeldInput2(M, c, k)
    for rt in (1e-3, 0.25, 1.0, 2.0, 5.0, 20.0):
        t = rt / rho(M, c, k)
        phi, sens = exact(M, c, k, t)
        assert coefficient_error(p, t, phi, sens) <= TOL
        # and the entries, relatively, where they are not near a zero
        got = np.array(p.coefficients(t)).reshape(2, 3)
        far = np.abs(phi) > 0.5 * np.abs(sens[0])
        assert np.all(np.abs(got - phi)[far] <= 1e-14 * np.abs(phi)[far])


def test_zero_and_tiny_steps():
    p = HeldInput2(3.0, 2.0, 1e5)
    assert p.coefficients(0.0) == (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    assert p.propagate(0.1, -2.0, 5.0, 0.0) == (0.1, -2.0)
    c0, c1, c2, c3, c4, c5 = p.coefficients(1e-300)
    assert (c0, c1, c4) == (1.0, 1e-300, 1.0)
    assert c5 == pytest.approx(1e-300 / 3.0, rel=1e-15)


def test_rejects_a_non_physical_plant():
    for args in ((0.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, -1.0), (1.0, math.inf, 1.0)):
        with pytest.raises(ValueError):
            HeldInput2(*args)


# -- properties over generated plants, steps and states ------------------------------
def plants():
    mass = st.floats(-2.0, 3.0).map(lambda e: 10.0 ** e)
    stiff = st.one_of(st.just(0.0), st.floats(-8.0, 13.0).map(lambda e: 10.0 ** e))
    raw = st.tuples(mass, st.one_of(st.just(0.0), st.floats(-6.0, 8.0).map(lambda e: 10.0 ** e)), stiff)
    near = st.tuples(mass, st.floats(-12.0, -1.0), st.sampled_from((-1.0, 1.0)),
                     st.floats(-8.0, 13.0).map(lambda e: 10.0 ** e)).map(
        lambda a: from_zeta(a[0], 1.0 + a[2] * 10.0 ** a[1], a[3]))
    return st.one_of(raw, near)


def step(M, c, k, rt):
    """A step of ρt = rt (or of rt seconds when ρ = 0)."""
    r = rho(M, c, k)
    return rt / r if r > 0.0 else rt


states = st.tuples(st.floats(-1.0, 1.0), st.floats(-10.0, 10.0), st.floats(-1e3, 1e3))


@settings(derandomize=True, max_examples=150, deadline=None)
@given(plants(), st.floats(0.0, EXPM_RHO_T), states)
def test_propagate_equals_scipy_expm(plant, rt, z):
    M, c, k = plant
    t = step(M, c, k, rt)
    p = HeldInput2(M, c, k)
    ref = expm(a_matrix(M, c, k) * t)
    _, sens = exact(M, c, k, t)
    x, v, a = p.evaluate(*z, t)
    assert error((x, v), ref[:2], sens, z) <= TOL
    assert p.propagate(*z, t) == (x, v)
    # ẍ is the plant's right-hand side at the new state
    assert a == p.accel(x, v, z[2])
    terms = np.array([-k * x, -c * v, z[2]]) / M
    assert abs(a - terms.sum()) <= 4 * np.finfo(float).eps * np.abs(terms).sum()


@settings(derandomize=True, max_examples=150, deadline=None)
@given(plants(), st.floats(-12.0, 2.0).map(lambda e: 10.0 ** e), states)
def test_propagate_equals_exact_expm(plant, rt, z):
    M, c, k = plant
    t = step(M, c, k, rt)
    phi, sens = exact(M, c, k, t)
    assert error(HeldInput2(M, c, k).propagate(*z, t), phi, sens, z) <= TOL


@settings(derandomize=True, max_examples=100, deadline=None)
@given(plants(), st.floats(0.0, 3.0), st.floats(0.0, 1.0), states)
def test_steps_compose(plant, rt, frac, z):
    # propagate(dt1) then propagate(dt2) = propagate(dt1 + dt2), to the errors of the
    # three propagations: each within TOL of its own scale, the first one's carried
    # over by Φ(dt2)
    M, c, k = plant
    t = step(M, c, k, rt)
    t1 = t * frac
    t2 = t - t1
    p = HeldInput2(M, c, k)
    z1 = (*p.propagate(*z, t1), z[2])
    two = p.propagate(*z1, t2)
    one = p.propagate(*z, t1 + t2)
    phi1, sens1 = exact(M, c, k, t1)
    phi2, sens2 = exact(M, c, k, t2)
    phi, sens = exact(M, c, k, t1 + t2)
    bound = scale(phi, sens, z) + scale(phi2, sens2, z1) \
        + np.abs(phi2[:, :2]) @ scale(phi1, sens1, z)
    assert np.all(np.abs(np.array(two) - np.array(one)) <= TOL * bound + 3 * TINY)
