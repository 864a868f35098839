"""``semidamp estimate`` on real-like logs: dialects, refused rows, the whole-log fit and
its identifiability warnings (issue 13)."""

import json

import numpy as np
import pytest

from semidamp.cli import main
from semidamp.estimation import LEARNING_METHODS
from semidamp.estimation.offline import estimate_log, whole_log_fit
from semidamp.results import Log


def cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def spring_bench(seed=3, k=8000.0, b=12.0, n=1500, noise=0.05, bias=0.2, poor=False, offset=2e-3,
                 still=(0.5, 1.0), rest=2e-3):
    """A two-mass spring bench at 1 kHz: the measured spring force F = k (x1 − x2) +
    b (ẋ1 − ẋ2) + bias + noise against the relative motion x = x1 − x2 (oscillating
    about ``offset`` [m]), with a segment of poor excitation over ``still`` [s] (the
    bench at rest at x = ``rest`` [m]) when ``poor``."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    x = 1e-3 * (np.sin(2 * np.pi * 3 * t) + 0.4 * np.sin(2 * np.pi * 11 * t + 1.0)) + offset
    v = np.gradient(x, t)
    if poor:
        quiet = (t > still[0]) & (t < still[1])
        x[quiet], v[quiet] = rest, 0.0
    f = k * x + b * v + bias + rng.normal(0.0, noise, n)
    return Log(t=t, x=x, xdot=v, force=f)


def resting_bench(strong=False):
    """The logs that drove the unconstrained learners to negative stiffness: a 2000 N/m
    bench excited for 1.5 s, then 1.5 s at rest at a small compression (x = −0.2 mm)
    with a 0.5 N force-sensor bias and 0.3 N noise. At rest F ≈ bias while x < 0, so
    the recent samples alone say k < 0; ``strong`` (a 5 N bias at −0.5 mm) makes the
    whole log say so too."""
    return spring_bench(k=2000.0, n=3000, noise=0.3, bias=5.0 if strong else 0.5, poor=True, offset=0.0,
                        still=(1.5, 3.0), rest=-5e-4 if strong else -2e-4)


@pytest.mark.parametrize("method", LEARNING_METHODS)
def test_every_learner_ends_near_the_whole_log_fit_or_warns(method):
    log = spring_bench(poor=True)
    r = estimate_log(log, method, all_rows=True)
    fit = r["fit"]
    assert fit["k"] == pytest.approx(8000.0, rel=0.05)      # the 0.2 N bias over x ≈ 2 mm shifts it ~1 %
    near = r["k"] is not None and abs(r["k"] - fit["k"]) <= 0.15 * abs(fit["k"])
    assert near or r["warnings"], (method, r["k"], fit["k"])


@pytest.mark.parametrize("method", LEARNING_METHODS)
def test_on_the_resting_bench_every_learner_is_near_the_fit_or_warns(method):
    """The same check on the log that ends at rest (whole-log fit 1887 N/m): ls, the
    cumulative BFGS and lbfgs end within 15 %; rls (forgetting 0.99: the rest segment
    dominates) and the per-sample BFGS variants warn."""
    r = estimate_log(resting_bench(), method, all_rows=True)
    near = abs(r["k"] - r["fit"]["k"]) <= 0.15 * abs(r["fit"]["k"])
    assert near or any("disagrees with the whole-log fit" in w for w in r["warnings"]), (method, r["k"])
    assert near == (method in ("ls", "bfgs-cumulative", "lbfgs"))


def test_unidentifiable_damping_is_warned_about():
    """ẋ = 0 everywhere carries no information about b; one row identifies nothing."""
    t = np.arange(200) * 1e-3
    x = 1e-3 + 1e-4 * np.sin(t)
    log = Log(t=t, x=x, xdot=np.zeros_like(t), force=5000.0 * x)
    r = estimate_log(log, "ls", all_rows=True)
    assert any("not separately identifiable" in w or "not identifiable" in w for w in r["warnings"])
    one = estimate_log(Log(t=t[:1], x=x[:1], xdot=x[:1], force=x[:1]), "rls", all_rows=True)
    assert any("only 1 contact rows" in w for w in one["warnings"])


def test_whole_log_fit_standard_errors_match_the_closed_form():
    rng = np.random.default_rng(0)
    x, v = rng.normal(size=500), rng.normal(size=500)
    f = 3.0 * x - 2.0 * v + rng.normal(0, 0.1, 500)
    fit = whole_log_fit(x, v, f)
    X = np.column_stack([x, v])
    theta = np.linalg.solve(X.T @ X, X.T @ f)
    s2 = np.sum((f - X @ theta) ** 2) / 498
    se = np.sqrt(np.diag(s2 * np.linalg.inv(X.T @ X)))
    assert (fit["k"], fit["b"]) == pytest.approx(tuple(theta), rel=1e-12)
    assert (fit["k_se"], fit["b_se"]) == pytest.approx(tuple(se), rel=1e-9)


def _write(path, rows, sep=",", bom=False):
    text = "\n".join(sep.join(str(c) for c in r) for r in rows) + "\n"
    path.write_text(("\ufeff" if bom else "") + text, encoding="utf-8")


@pytest.mark.parametrize("sep, bom", [(",", True), (";", False), ("\t", False), (";", True)])
def test_bom_and_separators_are_read(capsys, tmp_path, sep, bom):
    rows = [("t", "x", "xdot", "force")] + [(i * 1e-3, 1e-3 * (1 + i % 7), 0.01 * (i % 5 - 2),
                                             2000 * 1e-3 * (1 + i % 7) + 0.01 * (i % 5 - 2)) for i in range(50)]
    _write(tmp_path / "log.csv", rows, sep, bom)
    code, out, _ = cli(capsys, "estimate", str(tmp_path / "log.csv"), "--json")
    data = json.loads(out)
    assert code == 0 and data["samples_used"] == 50 and data["fit"]["k"] == pytest.approx(2000.0, rel=1e-9)


def test_huge_rows_are_counted_as_refused_and_a_nan_threshold_is_an_error(capsys, tmp_path):
    rows = [("t", "x", "xdot", "force")] + [(i * 1e-3, 1e-3, 0.01 * (i % 3), 2.0) for i in range(20)]
    rows[5] = (0.004, 1e120, 0.0, 1.0)
    _write(tmp_path / "log.csv", rows)
    code, out, _ = cli(capsys, "estimate", str(tmp_path / "log.csv"), "--json")
    data = json.loads(out)
    assert code == 0 and data["samples_used"] + data["rows_rejected"] + data["rows_skipped"] == 20
    assert data["rows_rejected"] == 1
    code, _, err = cli(capsys, "estimate", str(tmp_path / "log.csv"), "--contact-force", "nan")
    assert code == 2 and "--contact-force" in err


def test_converged_s_is_reported_offline(capsys, tmp_path):
    log = spring_bench(noise=0.0, bias=0.0)
    r = estimate_log(log, "ls", all_rows=True)
    assert r["converged_s"] is not None and 0.0 <= r["converged_s"] < 0.1


# ---------------------------------------------------------------- physical constraints
def _rest_fit(log):
    quiet = log.t > 1.5
    return np.linalg.lstsq(np.column_stack([log.x[quiet], log.xdot[quiet]]), log.force[quiet], rcond=None)[0]


@pytest.mark.parametrize("method", ["rls", "lbfgs"])
def test_the_learners_that_ended_at_negative_k_are_held_feasible_and_say_so(method, monkeypatch):
    """rls and lbfgs ended this log at k = −645 and −660 N/m (the rest segment alone fits
    k = −511 N/m; the whole-log fit is 1887 N/m). With the constraint every estimate is
    physical and the projections are counted."""
    from tests.test_estimators import unconstrained
    log = resting_bench()
    assert _rest_fit(log)[0] < -400.0 and whole_log_fit(log.x, log.xdot, log.force)["k"] > 1800.0
    r = estimate_log(log, method, all_rows=True)
    assert r["k"] >= 100.0 and r["b"] >= 0.0
    assert all(k >= 100.0 and b >= 0.0 for _, k, b in r["history"])
    c = r["constraints"]
    assert c["k_min"] == 100.0 and c["projected_updates"] > 0
    with monkeypatch.context() as mp:
        unconstrained(mp)
        free = estimate_log(log, method, all_rows=True)
    assert free["k"] < 0.0 and free["constraints"]["projected_updates"] == 0     # the failure it fixes


@pytest.mark.parametrize("method", LEARNING_METHODS)
def test_every_learner_on_a_log_that_says_k_below_k_min(method, monkeypatch):
    """With a 5 N bias at rest the whole log fits k = −569 N/m: every learner ends on the
    bound k = k_min, reports it active with its count of projected updates, and warns;
    unconstrained, each one ended at negative k."""
    from tests.test_estimators import unconstrained
    log = resting_bench(strong=True)
    assert whole_log_fit(log.x, log.xdot, log.force)["k"] < -500.0
    r = estimate_log(log, method, all_rows=True)
    c = r["constraints"]
    assert r["k"] == 100.0 and r["b"] >= 0.0 and c["k_active"] and c["projected_updates"] > 0
    assert any("held by its bound k ≥ k_min = 100 N/m" in w for w in r["warnings"])
    with monkeypatch.context() as mp:
        unconstrained(mp)
        assert estimate_log(log, method, all_rows=True)["k"] < 0.0


def test_constrained_ls_is_the_bounded_least_squares_solution():
    """The ls learner's constrained estimate against scipy's BVLS on the same cost (the
    samples plus its prior rows), and the cumulative BFGS reaches the same minimiser."""
    from scipy.optimize import lsq_linear
    from semidamp.estimation import LSEstimator
    log = resting_bench(strong=True)
    e = LSEstimator()
    X = np.column_stack([log.x, log.xdot])
    rows = np.vstack([X, np.diag(1.0 / np.sqrt(e.p0))])
    rhs = np.concatenate([log.force, np.array([e.k0, e.b0]) / np.sqrt(e.p0)])
    ref = lsq_linear(rows, rhs, bounds=([100.0, 0.0], [np.inf, np.inf]), method="bvls").x
    r = estimate_log(log, "ls", all_rows=True)
    assert (r["k"], r["b"]) == pytest.approx(tuple(ref), rel=1e-9)
    cum = estimate_log(log, "bfgs-cumulative", all_rows=True)
    assert (cum["k"], cum["b"]) == pytest.approx(tuple(ref), rel=1e-3)


def test_estimate_json_reports_the_constraint(capsys, tmp_path):
    log = resting_bench()
    rows = [("t", "x", "xdot", "force")] + list(zip(log.t, log.x, log.xdot, log.force))
    _write(tmp_path / "bench.csv", rows)
    code, out, err = cli(capsys, "estimate", str(tmp_path / "bench.csv"), "--method", "rls", "--all-rows", "--json")
    data = json.loads(out)
    assert code == 0 and data["k"] == 100.0
    assert data["constraints"] == {"k_min": 100.0, "k_active": True, "b_active": False,
                                   "projected_updates": data["constraints"]["projected_updates"]}
    assert data["constraints"]["projected_updates"] > 0 and "held by its bound" in err
