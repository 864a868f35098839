"""Estimators: protocol conformance, oracles from scipy.optimize, Wolfe property,
in-loop convergence, RLS numerical safety, noise bounds, degenerate samples."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import approx_fprime, line_search, minimize

import semidamp as sd
from semidamp.analysis import estimator_metrics
from semidamp.estimation import (LEARNING_METHODS, Estimate, Estimator, LSEstimator, RLSEstimator, bfgs_minimize,
                                 make_estimator, wolfe_step)
from semidamp.estimation.base import K_MIN, EstimatorBase, project_box

KE, BE = 1e4, 20.0


def samples(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        x, v = float(rng.uniform(0, 2e-3)), float(rng.normal(0, 1))
        yield x, v, KE * x + BE * v


# ---------------------------------------------------------------- protocol
@pytest.mark.parametrize("method", LEARNING_METHODS)
def test_protocol_conformance(method):
    e = make_estimator(method)
    assert isinstance(e, Estimator)
    first = e.estimate
    assert isinstance(first, Estimate) and first.n_updates == 0
    for i, (x, v, f) in enumerate(samples(30), 1):
        est = e.update(x, v, f)
        assert isinstance(est, Estimate) and est.n_updates == i and est == e.estimate
        assert math.isfinite(est.k) and math.isfinite(est.b)
    e.reset()
    assert e.estimate == first


@pytest.mark.parametrize("method", LEARNING_METHODS)
def test_degenerate_samples_never_give_nan(method):
    e = make_estimator(method)
    bad = [(0.0, 0.0, 5.0), (float("nan"), 1.0, 1.0), (1e-3, float("inf"), 1.0), (1e-3, 1.0, float("nan"))]
    for s in bad:
        assert e.update(*s).n_updates == 0          # skipped
    for s in [(0.0, 2.0, 40.0)] * 50 + [(1e-3, 0.0, 10.0)] * 50 + [(1e-3, 1e-300, 10.0)] * 5:
        est = e.update(*s)                          # x = 0, ẋ = 0, repeated samples
        assert math.isfinite(est.k) and math.isfinite(est.b)


def test_the_learner_list_has_one_home():
    from semidamp import config, estimation
    from semidamp.params import EstimatorParams
    assert estimation.LEARNING_METHODS is config.LEARNING_METHODS
    assert estimation.METHODS is config.ESTIMATOR_METHODS == config.LEARNING_METHODS + ("none",)
    assert set(estimation._FACTORIES) == set(config.LEARNING_METHODS)   # every name bound, no class unlisted
    for m in config.ESTIMATOR_METHODS:
        est = estimation.estimator_from_params(EstimatorParams(method=m))
        assert (est is None) == (m == "none")


def test_rls_forgetting_is_not_called_lam():
    e = make_estimator("rls", forgetting=0.98)        # lam means only the semi-active gain λ
    assert e.forgetting == 0.98 and not hasattr(e, "lam")


def test_make_estimator_rejects_bad_input():
    with pytest.raises(ValueError, match="estimator.method='kalman'"):
        make_estimator("kalman")
    with pytest.raises(ValueError, match="takes no parameter 'memory'"):
        make_estimator("rls", memory=3)
    with pytest.raises(ValueError, match="forgetting"):
        make_estimator("rls", forgetting=1.5)
    with pytest.raises(ValueError, match="delta1"):
        make_estimator("bfgs", delta1=0.6, delta2=0.5)


# ---------------------------------------------------------------- oracles
def test_gradient_is_eq20():
    x, v, F, z = 1e-3, 0.7, 12.0, np.array([900.0, 3.0])
    J = lambda z: (F - z[0] * x - z[1] * v) ** 2                              # eq. (17)
    r = F - z @ [x, v]
    g_eq20 = np.array([-2 * x * r, -2 * v * r])                                # eq. (20)
    np.testing.assert_allclose(approx_fprime(z, J, 1e-6), g_eq20, rtol=1e-5)
    _, _, _, it, _ = bfgs_minimize(tuple(z), (1, 0, 1), (x * x, x * v, v * v), (F * x, F * v),
                                delta1=0.1, delta2=0.5, eps=1e300, n_max=5)
    assert it == 0                                                             # ‖∇J‖ <= ε: no iteration


def test_one_bfgs_iteration_matches_scipy_minimize():
    """|φ|² = 1/2 makes γ = 1 exact and ‖∇J‖ < 1, so scipy tries γ = 1 first too."""
    phi = np.array([0.5, 0.5])
    F, z0 = 0.3, np.zeros(2)
    J = lambda z: (F - z @ phi) ** 2
    G = lambda z: -2 * phi * (F - z @ phi)
    ref = minimize(J, z0, jac=G, method="BFGS", options={"maxiter": 1, "gtol": 1e-30})
    z, H, _, it, _ = bfgs_minimize((0.0, 0.0), (1.0, 0.0, 1.0), (0.25, 0.25, 0.25), (F * 0.5, F * 0.5),
                                delta1=1e-4, delta2=0.9, eps=1e-30, n_max=1)
    assert it == 1
    np.testing.assert_allclose(z, ref.x, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose([[H[0], H[1]], [H[1], H[2]]], ref.hess_inv, rtol=1e-10, atol=1e-12)


def _phi_factory(F, phi, z, d):
    def f(g):
        zz = z + g * d
        r = F - zz @ phi
        return r * r, float(d @ (-2 * phi * r))
    return f


def test_line_search_agrees_with_scipy_when_unit_step_is_acceptable():
    rng = np.random.default_rng(3)
    agreed = 0
    for _ in range(200):
        phi, z = rng.normal(size=2), rng.normal(size=2)
        F = float(rng.normal())
        g = -2 * phi * (F - z @ phi)
        d = -g * rng.uniform(0.05, 0.6) / max(phi @ phi, 1e-9)
        f = _phi_factory(F, phi, z, d)
        J0, D0 = f(0.0)
        ours = wolfe_step(f, J0, D0, delta1=1e-4, delta2=0.9)
        ref = line_search(lambda zz: (F - zz @ phi) ** 2, lambda zz: -2 * phi * (F - zz @ phi), z, d,
                          c1=1e-4, c2=0.9)[0]
        assert ours is not None and ref is not None
        for gam in (ours, ref):          # both satisfy eqs. (30)-(31)
            val, slope = f(gam)
            assert val <= J0 + 1e-4 * gam * D0 + 1e-15 and slope >= 0.9 * D0 - 1e-15
        if abs(f(1.0)[1]) <= 0.9 * abs(D0) and f(1.0)[0] <= J0 + 1e-4 * D0:
            assert ours == 1.0 == ref     # γ₀ = 1 accepted by both
            agreed += 1
    assert agreed > 20


@settings(max_examples=300, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(1e-4, 1e4), st.floats(-10, 10),
       st.floats(1e-6, 10), st.floats(1e-6, 10), st.floats(-0.99, 0.99),
       st.floats(0.01, 0.45), st.floats(0.55, 0.99))
def test_every_accepted_step_satisfies_wolfe(px, pv, scale, F, h1, h2, corr, d1, d2):
    """Eqs. (30)-(31) hold for every step the line search accepts, on single-sample
    costs with arbitrary positive-definite B⁻¹."""
    phi = np.array([px * 1e-3, pv]) * scale
    z = np.array([1000.0, 0.0])
    Hinv = np.array([[h1, corr * math.sqrt(h1 * h2)], [corr * math.sqrt(h1 * h2), h2]])
    g = -2 * phi * (F - z @ phi)
    d = -Hinv @ g
    f = _phi_factory(F, phi, z, d)
    J0, D0 = f(0.0)
    assume(D0 < -1e-12 * max(1.0, J0))            # a usable descent direction
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gam = wolfe_step(f, J0, D0, delta1=d1, delta2=d2)
    assert gam is not None                         # it never fails on a usable direction
    if gam is not None:
        val, slope = f(gam)
        assert val <= J0 + d1 * gam * D0 + 1e-12 * max(1.0, J0)     # eq. (30)
        assert slope >= d2 * D0 - 1e-12 * max(1.0, abs(D0))          # eq. (31)


# ---------------------------------------------------------------- in the loop
@pytest.fixture(scope="module")
def learned():
    """The paper's learning scenario per method; ``active[m]`` records the constraint's
    activity flags of every update the learner published."""
    out, active = {}, {}
    orig = EstimatorBase._publish
    with pytest.MonkeyPatch.context() as mp:
        for m in LEARNING_METHODS:
            seen = active[m] = []
            mp.setattr(EstimatorBase, "_publish",
                       lambda self, k, b, c, a=None, seen=seen: seen.append(a) or orig(self, k, b, c, a))
            r = sd.simulate(sd.load_scenario("paper-fig8-learning", {"estimator.method": m}))
            out[m] = (r, estimator_metrics(r))
    out["active"] = active
    return out


@pytest.mark.parametrize("method", ["lbfgs", "rls", "ls", "bfgs-cumulative"])
def test_well_posed_methods_converge_on_in_loop_data(learned, method):
    r, e = learned[method]
    assert r.success and len(r.est_t) > 400
    assert r.est_t[0] == pytest.approx(1.0, abs=1e-12)          # first sample is the touch
    assert np.allclose(np.diff(r.est_t), 1e-3, atol=1e-9)       # then every estimator.period
    assert e["converged_s"] is not None and e["converged_s"] <= 0.010
    assert e["k"] == pytest.approx(KE, rel=1e-3) and e["b"] == pytest.approx(BE, rel=1e-2)


def test_record_what_the_papers_bfgs_does(learned):
    """Canonical Algorithm 1 (per-sample cost): each sample only fixes its own residual,
    so k̂ creeps and b̂ is left wherever the last informative samples put it. Measured,
    not tuned: it does not reach the 1 %/5 % band on the paper's data."""
    for m in ("bfgs", "bfgs-fresh"):
        _, e = learned[m]
        assert e["converged_s"] is None
        assert abs(e["b"] - BE) > 100 * BE
    # while it keeps every sample's residual below ε = 1e-3 (its own test)
    assert learned["bfgs"][0].est_converged.mean() > 0.9


def test_x_fd_follows_the_estimate_and_starts_from_z0(learned):
    r, _ = learned["ls"]
    assert r.x_fd[0] == pytest.approx(10.0 / 1000.0)          # z₀ until the first sample
    assert r.x_fd[-1] == pytest.approx(10.0 / r.est_k[-1])
    assert np.all(r.est_x_fd > 0) and np.all(np.isfinite(r.est_x_fd))


def test_noise_error_within_theoretical_bounds():
    """σ = 0.01·F_d: the LS error is within 5 standard errors σ·sqrt((ΦᵀΦ)⁻¹)."""
    sigma = 0.1
    r = sd.simulate(sd.load_scenario("paper-fig8-learning", {"estimator.method": "ls",
                                                              "sensor.force_noise": sigma, "sensor.seed": 7}))
    # regressors the estimator saw
    t = r.est_t
    x = r.sample(t)["x"]
    v = r.sample(t)["xdot"]
    S = np.array([[x @ x, x @ v], [x @ v, v @ v]])
    se = sigma * np.sqrt(np.diag(np.linalg.inv(S)))
    err = np.array([r.est_k[-1] - KE, r.est_b[-1] - BE])
    assert np.all(np.abs(err) <= 5 * se), (err, se)
    e = estimator_metrics(r)
    assert e["converged_s"] is not None and e["converged_s"] <= 0.010


def test_rls_noise_bound():
    sigma = 0.1
    r = sd.simulate(sd.load_scenario("paper-fig8-learning", {"estimator.method": "rls",
                                                              "sensor.force_noise": sigma, "sensor.seed": 3}))
    e = estimator_metrics(r)
    # with forgetting 0.99 the effective window is ~100 samples at x ≈ x_fd
    x_fd = 1e-3
    se_k = sigma / (x_fd * math.sqrt(100 / 2))
    assert abs(e["k"] - KE) <= 5 * se_k
    assert abs(e["b"] - BE) <= 0.05 * BE          # b is seen only in the transient, then held
    assert e["converged_s"] is not None


# ---------------------------------------------------------------- RLS safety
def test_rls_stays_finite_symmetric_pd_over_a_million_updates():
    e = RLSEstimator(forgetting=0.99)
    rng = np.random.default_rng(0)
    xs = rng.uniform(0, 2e-3, 10 ** 6)
    vs = rng.normal(0, 1, 10 ** 6)
    fs = KE * xs + BE * vs + rng.normal(0, 0.1, 10 ** 6)
    worst_det = math.inf
    for x, v, f in zip(xs.tolist(), vs.tolist(), fs.tolist()):
        e.update(x, v, f)
        p11, p12, p22 = e.P
        worst_det = min(worst_det, p11 * p22 - p12 * p12)
    p11, p12, p22 = e.P
    P = np.array([[p11, p12], [p12, p22]])
    assert np.isfinite(P).all() and np.allclose(P, P.T)
    assert np.all(np.linalg.eigvalsh(P) > 0) and worst_det > 0
    assert e.estimate.k == pytest.approx(KE, rel=1e-3)


def test_rls_bounded_under_constant_regressor():
    e = RLSEstimator(forgetting=0.99)
    tmax = e.trace_max
    peak = 0.0
    for _ in range(10 ** 6):
        e.update(1e-3, 0.0, 10.0)
        peak = max(peak, e.P[0] + e.P[2])
    p11, p12, p22 = e.P
    assert peak <= tmax * (1 + 1e-12) and math.isfinite(p11 + p22)
    assert p11 > 0 and p22 > 0 and p11 * p22 - p12 * p12 > 0
    assert e.estimate.k * 1e-3 == pytest.approx(10.0, rel=1e-9)


def test_huge_finite_samples_are_rejected_not_propagated():
    for m in LEARNING_METHODS:
        e = make_estimator(m)
        assert e.update(1e-3, 10.0, 1e308).n_updates == 0
        est = e.update(1e-3, 1.0, 30.0)
        assert math.isfinite(est.k) and math.isfinite(est.b) and est.n_updates == 1


def test_ls_is_the_batch_least_squares_solution():
    rows = list(samples(500, seed=5))
    e = LSEstimator(p0_k=1e30, p0_b=1e30)
    for s in rows:
        e.update(*s)
    A = np.array([[x, v] for x, v, _ in rows])
    F = np.array([f for *_, f in rows])
    np.testing.assert_allclose([e.estimate.k, e.estimate.b], np.linalg.lstsq(A, F, rcond=None)[0], rtol=1e-9)


# ---------------------------------------------------------------- physical constraints
def unconstrained(monkeypatch):
    """Take the bounds k̃ ≥ k_min, b̃ ≥ 0 out of every learner: the reference that a run
    whose constraint never binds must equal bit for bit (and the old behaviour)."""
    from semidamp.estimation import bfgs, lbfgs, rls
    orig = bfgs.bfgs_minimize

    def step(k, b, d1, d2, gam, lo1, lo2):
        s1, s2 = gam * d1, gam * d2
        return k + s1, b + s2, s1, s2, False, False
    monkeypatch.setattr(bfgs, "bfgs_minimize", lambda *a, **kw: orig(*a, **{**kw, "lower": None}))
    monkeypatch.setattr(lbfgs, "active_set", lambda *a: (False, False))
    monkeypatch.setattr(lbfgs, "pushed_out", lambda *a: None)
    monkeypatch.setattr(lbfgs, "box_step", step)
    monkeypatch.setattr(rls, "project_box", lambda k, b, *a: (k, b, False, False))


@pytest.mark.parametrize("method", LEARNING_METHODS)
def test_a_feasible_run_never_activates_the_constraint_and_is_bit_identical(learned, method, monkeypatch):
    """On the paper's learning scenario every learner stays inside {k̃ ≥ k_min, b̃ ≥ 0}:
    no update is projected, and the run equals the unconstrained learner's bit for bit."""
    r, _ = learned[method]
    flags = learned["active"][method]
    assert len(flags) == len(r.est_k) > 400
    assert all(a == (False, False) for a in flags)
    unconstrained(monkeypatch)
    free = sd.simulate(sd.load_scenario("paper-fig8-learning", {"estimator.method": method}))
    for name in ("est_k", "est_b", "x_fd", "x", "force"):
        assert np.array_equal(getattr(free, name), getattr(r, name)), name


def test_project_box_is_the_metric_projection():
    """Against scipy's bounded least squares (BVLS, an exact active-set method) on
    min ‖Lᵀ(z − ẑ)‖², W = L Lᵀ, over 400 seeded random metrics and points."""
    from scipy.optimize import lsq_linear
    rng = np.random.default_rng(13)
    for _ in range(400):
        M = rng.normal(size=(2, 2)) * [1.0, rng.uniform(1e-3, 1e3)]
        W = M @ M.T + 1e-6 * np.eye(2)
        zhat = rng.normal(0.0, 300.0, 2) + [50.0, 0.0]
        k_min = float(rng.uniform(1.0, 200.0))
        k, b, ka, ba = project_box(float(zhat[0]), float(zhat[1]), W[0, 0], W[0, 1], W[1, 1], k_min)
        L = np.linalg.cholesky(W)
        ref = lsq_linear(L.T, L.T @ zhat, bounds=([k_min, 0.0], [np.inf, np.inf]), method="bvls").x
        assert k >= k_min and b >= 0.0
        np.testing.assert_allclose([k, b], ref, rtol=1e-7, atol=1e-7 * (1 + np.abs(zhat).max()))
        inside = zhat[0] >= k_min and zhat[1] >= 0
        assert (ka or ba) != inside and (not ka or k == k_min) and (not ba or b == 0.0)


@given(st.lists(st.tuples(st.floats(-1e-2, 1e-2), st.floats(-2.0, 2.0), st.floats(-500.0, 500.0)),
                min_size=1, max_size=40),
       st.sampled_from(LEARNING_METHODS), st.floats(1e-3, 1e4))
@settings(max_examples=300, deadline=None, derandomize=True)
def test_every_estimate_is_physical_on_any_data(rows, method, k_min):
    """Whatever the samples (signs, noise, no physics at all), every published estimate
    has k̃ ≥ k_min and b̃ ≥ 0, and the activity flags agree with the bounds."""
    e = make_estimator(method, k_min=k_min)
    for x, v, f in rows:
        est = e.update(x, v, f)
        assert est.k >= k_min and est.b >= 0.0, (est, e.constraints)
        ka, ba = e.active
        assert (not ka or est.k == k_min) and (not ba or est.b == 0.0)
    assert 0 <= e.projected <= e.estimate.n_updates


def test_k_min_is_validated_and_an_outside_prior_starts_on_the_bound():
    for m in LEARNING_METHODS:
        for bad in (0.0, -1.0, math.nan, math.inf):
            with pytest.raises(ValueError, match="estimator.k_min"):
                make_estimator(m, k_min=bad)
        e = make_estimator(m, k0=10.0, b0=-3.0, k_min=50.0)
        assert (e.estimate.k, e.estimate.b) == (50.0, 0.0) and e.active == (True, True)
        assert e.constraints == {"k_min": 50.0, "k_active": True, "b_active": True, "projected_updates": 0}
    assert K_MIN == sd.load_scenario("paper-fig8").estimator.k_min == 100.0   # one default, the schema's


def test_the_sim_result_carries_the_constraint(learned):
    """``extras["estimator_constraints"]``: never active on the paper's scenario; in the
    realistic UR10 balloon run the 15 Hz force filter lags x, which reads as negative
    damping, and the ls learner ends on its bound b̂ = 0 (it ended at −12.9 N·s/m)."""
    r, _ = learned["ls"]
    assert r.extras["estimator_constraints"] == {"k_min": 100.0, "k_active": False, "b_active": False,
                                                 "projected_updates": 0}
    real = sd.simulate(sd.load_scenario("ur10-balloon-semiactive-real"))
    c = real.extras["estimator_constraints"]
    assert c["k_min"] == 10.0 and c["b_active"] and c["projected_updates"] > 0 and real.est_b[-1] == 0.0
    assert sd.simulate(sd.load_scenario("paper-fig4")).extras["estimator_constraints"] is None
