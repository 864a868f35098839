"""Metrics on any log: a simulation, the CSV of ``simulate --log``, or plain arrays."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import semidamp as sd
from semidamp.analysis.metrics import METRIC_KEYS, RESOLUTION_KEYS
from semidamp.cli import main
from semidamp.results import LOG_COLUMNS, Log, as_log, read_csv

FD = 10.0
INSTANTS = ("first_contact_s", "peak_time_s", "settled_at_s", "first_release_s", "last_contact_s")


def _step_change(log, col):
    """Largest change of a column over one sample step inside a piece."""
    same = log.piece[1:] == log.piece[:-1]
    return float(np.max(np.abs(np.diff(getattr(log, col)))[same]))


def _trapezoid_bound(t, g):
    """Σ ½ Δt |Δg|: the trapezoid rule's error bound where g is monotone between samples."""
    return float(np.sum(0.5 * np.diff(t) * np.abs(np.diff(g))))


@pytest.mark.parametrize("overrides", [[], ["--set", "controller.period=5e-4"]], ids=["continuous", "T=5e-4"])
def test_metrics_of_the_log_csv_equal_the_run_within_its_resolution(tmp_path, capsys, overrides):
    """Issue 8 acceptance: ``contact_metrics`` on the CSV of ``simulate --log`` equals the
    run's own (refined) metrics within the log's resolution, stated here:

    - instants within one sample step (``resolution_s``, the largest spacing);
    - forces within the largest change of F_e over one step (``force_resolution_N``);
    - penetration within the largest change of x over one step;
    - counts and the airborne time exactly (events sit on repeated rows);
    - integrals within the trapezoid rule's bound Σ ½ Δt |Δg| (g monotone between
      samples: the grid resolves the motion).
    """
    path = tmp_path / "run.csv"
    assert main(["simulate", "paper-fig4", "--json", "--log", str(path), *overrides]) == 0
    run = json.loads(capsys.readouterr().out)
    got = sd.contact_metrics(path, force_desired=FD)
    log = read_csv(path)[0]
    assert run["refined"] is True and got["refined"] is False
    dt, df = got["resolution_s"], got["force_resolution_N"]
    assert dt == np.max(np.diff(log.t)) and 0 < dt <= 1.001e-3
    assert df == _step_change(log, "force") and df > 0
    for k in INSTANTS:
        assert (run[k] is None) == (got[k] is None), k
        if run[k] is not None:
            assert abs(got[k] - run[k]) <= dt, k
    assert got["first_contact_s"] == run["first_contact_s"]          # the event rows are in the log
    assert got["impact_velocity_mps"] == run["impact_velocity_mps"]
    for k in ("peak_force_N", "final_force_N", "post_impact_peak_N"):
        assert (run[k] is None) == (got[k] is None), k
        if run[k] is not None:
            assert abs(got[k] - run[k]) <= df, k
    assert abs(got["overshoot_pct"] - run["overshoot_pct"]) <= df / FD * 100
    assert abs(got["max_penetration_m"] - run["max_penetration_m"]) <= _step_change(log, "x")
    assert got["contact_losses"] == run["contact_losses"] and got["airborne_s"] == run["airborne_s"]
    assert abs(got["energy_J"] - run["energy_J"]) <= _trapezoid_bound(log.t, log.command * log.xdot)
    span = log.t[-1] - run["first_contact_s"]
    after = log.t >= run["first_contact_s"]
    sq_bound = _trapezoid_bound(log.t[after], (log.force[after] - FD) ** 2)
    assert abs(got["rms_force_error_N"] ** 2 - run["rms_force_error_N"] ** 2) * span <= sq_bound


def test_every_source_gives_the_same_keys_and_a_simulation_is_refined(tmp_path):
    r = sd.simulate(sd.load_scenario("paper-fig5"))
    path = tmp_path / "r.csv"
    as_log(r).to_csv(path)
    arrays = {c: getattr(r, c) for c in ("t", "x", "xdot", "force", "command", "in_contact")}
    ms = [sd.contact_metrics(r), sd.contact_metrics(path, force_desired=FD),
          sd.contact_metrics(arrays, force_desired=FD), sd.contact_metrics(r.to_log())]
    for m in ms:
        assert list(m) == list(METRIC_KEYS) + list(RESOLUTION_KEYS)
    assert [m["refined"] for m in ms] == [True, False, False, True]
    assert ms[1] == ms[2]                              # the CSV holds every digit of the arrays
    assert ms[0]["peak_force_N"] == pytest.approx(40.0, rel=1e-12)
    assert ms[1]["peak_force_N"] == ms[0]["peak_force_N"]       # the touch jump is a sample


def test_csv_round_trip_keeps_the_log_columns_and_adds_the_estimates(tmp_path, capsys):
    path = tmp_path / "learn.csv"
    assert main(["simulate", "paper-fig8-learning", "--set", "sim.duration=1.1", "--log", str(path)]) == 0
    capsys.readouterr()
    header = path.read_text().splitlines()[0].split(",")
    assert header == list(LOG_COLUMNS) + ["k_hat", "b_hat", "x_fd"]
    log, skipped = read_csv(path)
    r = sd.simulate(sd.load_scenario("paper-fig8-learning", {"sim.duration": 1.1}))
    assert skipped == 0 and log.has_estimates
    for c in ("t", "x", "xdot", "force", "command", "k_hat", "b_hat", "x_fd"):
        np.testing.assert_array_equal(getattr(log, c), getattr(r, c))
    np.testing.assert_array_equal(log.in_contact, r.in_contact)
    np.testing.assert_array_equal(log.mode, r.mode)
    assert [(e.t, e.kind) for e in log.events] == [(e.t, e.kind) for e in r.contact_events]
    est = sd.estimator_metrics(path, stiffness=1e4, damping=20.0)
    assert est["k"] == pytest.approx(1e4, rel=1e-3) and est["b"] == pytest.approx(20.0, rel=1e-2)
    assert 0.0 <= est["converged_s"] <= 0.05
    assert sd.estimator_metrics(path)["converged_s"] is None        # true values unknown


def test_estimator_metrics_of_a_log_without_estimates_is_all_none(tmp_path):
    log = Log(t=[0.0, 1.0], x=[0.0, 0.1], xdot=[0.1, 0.1], force=[0.0, 10.0])
    est = sd.estimator_metrics(log, stiffness=100.0, damping=1.0)
    assert est["k"] is None and est["b"] is None and est["converged_s"] is None and est["samples"] is None


def test_arrays_need_the_desired_force_and_the_four_columns():
    arrays = {"t": [0.0, 1.0], "x": [-1.0, -0.5], "xdot": [0.5, 0.5], "force": [0.0, 0.0]}
    with pytest.raises(ValueError, match="force_desired"):
        sd.contact_metrics(arrays)
    with pytest.raises(ValueError, match="missing column 'xdot'"):
        sd.contact_metrics({"t": [0.0], "x": [0.0], "force": [0.0]}, force_desired=FD)
    with pytest.raises(ValueError, match="'force' has 1 rows"):
        Log(t=[0.0, 1.0], x=[0.0, 1.0], xdot=[0.0, 1.0], force=[0.0])
    with pytest.raises(ValueError, match="non-decreasing"):
        Log(t=[1.0, 0.0], x=[0.0, 1.0], xdot=[0.0, 1.0], force=[0.0, 0.0])
    with pytest.raises(TypeError, match="cannot make a log"):
        as_log(3.0)
    m = sd.contact_metrics(arrays, force_desired=FD)
    assert m["first_contact_s"] is None and m["energy_J"] is None and m["final_force_N"] == 0.0


def test_sampled_log_without_event_rows_interpolates_contact_and_integrates_exactly():
    # x crosses 0 at t = 0.25 between samples; F_e rises linearly to F_d and stays
    t = np.linspace(0.0, 1.0, 11)
    x = t - 0.25
    f = np.clip(40.0 * x, 0.0, FD)
    cmd = np.full(len(t), 2.0)
    xdot = np.ones(len(t))
    m = sd.contact_metrics({"t": t, "x": x, "xdot": xdot, "force": f, "command": cmd}, force_desired=FD)
    assert m["first_contact_s"] == pytest.approx(0.25, abs=1e-12)
    assert m["impact_velocity_mps"] == 1.0 and m["contact_losses"] == 0 and m["airborne_s"] == 0.0
    assert m["energy_J"] == pytest.approx(2.0, abs=1e-12)            # ∫ 2 · 1 dt, trapezoid-exact
    assert m["peak_force_N"] == FD and m["max_penetration_m"] == pytest.approx(0.75)
    # |F − F_d| > 0.2 until F = 9.8 N at x = 0.245, t = 0.495 (linear between samples)
    assert m["settled_at_s"] == pytest.approx(0.495, abs=1e-12)
    assert m["resolution_s"] == pytest.approx(0.1) and m["refined"] is False
    # trapezoid of (F − F_d)² from t = 0.25, where it is interpolated: 100 + (64 − 100)/2
    sq = 0.5 * 0.05 * (82.0 + 64.0) + 0.5 * 0.1 * (64.0 + 16.0) + 0.5 * 0.1 * (16.0 + 0.0)
    assert m["rms_force_error_N"] == pytest.approx(np.sqrt(sq / 0.75), rel=1e-12)


def test_contact_and_release_read_from_repeated_rows():
    t = np.array([0.0, 1.0, 1.0, 2.0, 2.0, 3.0])
    x = np.array([-1.0, 0.0, 0.0, 0.0, 0.0, -1.0])
    inc = np.array([0, 0, 1, 1, 0, 0], dtype=bool)
    log = Log(t=t, x=x, xdot=[1.0, 1.0, 1.0, -1.0, -1.0, -1.0], force=np.zeros(6), in_contact=inc,
              force_desired=FD)
    assert [(e.t, e.kind, e.xdot) for e in log.events] == [(1.0, "contact", 1.0), (2.0, "release", -1.0)]
    np.testing.assert_array_equal(log.piece, [0, 0, 1, 1, 2, 2])
    m = sd.contact_metrics(log)
    assert m["first_contact_s"] == 1.0 and m["first_release_s"] == 2.0 and m["contact_losses"] == 1
    assert m["airborne_s"] == 1.0 and m["last_contact_s"] is None


def test_import_does_not_load_scipy_signal_and_metrics_import_scipy_lazily():
    code = "import sys, semidamp; print('scipy.signal' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    root = Path(sd.__file__).parent
    for rel in ("results.py", "sim/result.py", "sim/segment.py", "analysis/metrics.py", "analysis/refine.py",
                "analysis/series.py", "analysis/peaks.py"):
        tree = ast.parse((root / rel).read_text())
        top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
        names = [a.name for n in top for a in n.names] + [n.module or "" for n in top if isinstance(n, ast.ImportFrom)]
        assert not any(m.startswith(("scipy.signal", "scipy.optimize")) for m in names), rel
