"""semidamp.tune and `semidamp tune` (issue 11, section 4).

The analytic case: continuous control, λ = 0, b_e = 0, starting at rest on the surface
(x = 0, ẋ = 0). In contact, m ẍ + b_f ẋ + (1 + k_p2) k_e x = (1 + k_p2) F_d, and F = k_e x
is the step response of a second-order system with ω_n² = (1 + k_p2) k_e / m and
ζ = b_f / (2 √((1 + k_p2) k_e m)). Its 2 % settling time is smallest when the overshoot
is exactly 2 %: ζ* = −ln 0.02 / √(π² + ln² 0.02) = 0.7797; below ζ* it jumps up (the
response leaves the band at its first peak), above it the first entry into the band at
0.98 comes later. Over k_e ∈ [k1, k2], ζ falls and ω_n rises with k_e, so for ζ(k2) ≥ ζ*
the worst case is k1, growing with b_f; for ζ(k2) < ζ* the overshoot at k2 breaks the band.
The minimax is therefore b_f* = 2 ζ* √((1 + k_p2) k2 m), with worst settling time the
first 0.98 crossing of the step response at k1 — computed here in closed form (brentq on
the formula), independent of the simulator.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import io
import json
import math
import os

import numpy as np
import pytest
from scipy.optimize import brentq

from semidamp import load_scenario
from semidamp.cli import main
from semidamp.params import ParameterError
from semidamp.sweeps import tune
from semidamp.sweeps.run import _base
from semidamp.sweeps.space import make_range, sample_points
from semidamp.sweeps.tune import parse_max_peak
from semidamp.sweeps.tune_cert import certify, margins
from semidamp.sweeps.tune_command import scenario_toml

STEP = {"environment.damping": 0.0, "controller.lam": 0.0, "initial.position": 0.0, "initial.velocity": 0.0,
        "sim.duration": 0.03}
K1, K2, KP2, M = 1e4, 1.2e4, 100.0, 1.0            # paper-fig5: k_p2 = 100, m = 1 kg
ZETA = -math.log(0.02) / math.sqrt(math.pi ** 2 + math.log(0.02) ** 2)


def _rise_98(bf: float, k: float) -> float:
    """First time the step response reaches 0.98 (closed form, ζ < 1) [s]."""
    wn = math.sqrt((1 + KP2) * k / M)
    z = bf / (2 * math.sqrt((1 + KP2) * k * M))
    wd = wn * math.sqrt(1 - z * z)

    def y(t):
        return 1 - math.exp(-z * wn * t) * (math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))
    return brentq(lambda t: y(t) - 0.98, 1e-12, math.pi / wd, xtol=1e-16)


def _step_tune(**kw):
    args = dict(uncertain={"environment.stiffness": f"{K1}:{K2}"}, free={"controller.bf": "500:4000"},
                objective="settling", overrides=STEP, seed=1, budget=40, samples=4, validate=8)
    args.update(kw)
    return tune("paper-fig5", **args)


def test_finds_the_analytic_minimax_settling_gain():
    bf_star = 2 * ZETA * math.sqrt((1 + KP2) * K2 * M)
    j_star = _rise_98(bf_star, K1)
    r = _step_tune()
    bf = r.gains["controller.bf"]
    assert r.feasible and r.certificate.holds
    # stated tolerance: 1e-3 relative on the gain and on the worst settling time
    assert abs(bf / bf_star - 1) < 1e-3, (bf, bf_star)
    assert abs(r.validation["worst"] / j_star - 1) < 1e-3, (r.validation["worst"], j_star)
    # the simulator's worst case is the closed form's at the tuned gain (exact refinement)
    assert r.validation["worst"] == pytest.approx(_rise_98(bf, K1), rel=1e-9)
    # and better than the scenario's own b_f = 900 (ζ = 0.45, 25 % overshoot)
    assert r.baseline["worst"] > 1.5 * r.validation["worst"]


def _cli_stability(base: str, sets: dict) -> dict:
    out = io.StringIO()
    argv = ["stability", base, "--json"] + [a for k, v in sets.items() for a in ("--set", f"{k}={v!r}")]
    with contextlib.redirect_stdout(out):
        assert main(argv) == 0
    return json.loads(out.getvalue())


GAINS = {"controller.lam": 1e5, "controller.bv_max": 500.0}


@pytest.mark.parametrize("box, holds", [
    ({"environment.stiffness": "log:1e3:1e5", "environment.damping": "10:40"}, True),
    ({"environment.stiffness": "log:1e3:1e5", "controller.period": "2e-4:8e-4"}, False),
])
def test_certificate_agrees_with_semidamp_stability_at_50_random_points(box, holds):
    over = {"controller.period": 3e-4}
    data, follows = _base("paper-fig5", over)
    ranges = [make_range(k, v) for k, v in box.items()]
    cert = certify(data, follows, list(GAINS), list(GAINS.values()), ranges)
    assert cert.holds is holds
    pts = sample_points(ranges, 50, seed=7)
    mine = margins(data, follows, list(GAINS) + list(box), np.column_stack([np.tile(list(GAINS.values()),
                                                                                    (50, 1)), pts]))
    for p, (margin, rho) in zip(pts, mine):
        st = _cli_stability("paper-fig5", {**over, **GAINS, **dict(zip(box, p.tolist()))})
        assert st["stable"] == (margin > 0)
        assert st["spectral_radius"] == pytest.approx(rho, rel=1e-12)
        if cert.holds:
            assert st["stable"]
    worst = _cli_stability("paper-fig5", {**over, **GAINS, **cert.worst_point})
    assert worst["stable"] == holds
    assert 1 - worst["spectral_radius"] == pytest.approx(cert.worst_margin, rel=1e-9, abs=1e-12)
    if not holds:                                   # the grid was refined at the boundary
        assert cert.points > 25 and 0 < cert.unstable < cert.points


def test_same_seed_same_result_serial_thread_and_process_pools_and_dask():
    distributed = pytest.importorskip("distributed")
    a = _step_tune(budget=12)
    b = _step_tune(budget=12)
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        c = _step_tune(budget=12, executor=ex)
    with concurrent.futures.ProcessPoolExecutor(2) as ex:
        p = _step_tune(budget=12, executor=ex)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        q = _step_tune(budget=12, executor=client)
    for r in (b, c, p, q):
        assert r.gains == a.gains
        assert r.validation == a.validation and r.search == a.search
        assert np.array_equal(r.values, a.values, equal_nan=True)
        assert r.certificate.summary() == a.certificate.summary()
    d = _step_tune(budget=12, seed=2)
    assert d.gains != a.gains


def test_infeasible_candidates_rank_lexicographically():
    from semidamp.sweeps.search import PENALTY, TIERS, feasibility_score
    order = [feasibility_score(1.0, unstable=1e-9),           # any instability is worst …
             feasibility_score(1.0, failed=1 / 64),           # … then any failed or unsettled run …
             feasibility_score(1.0, losses=1 / 64),           # … then any contact loss …
             feasibility_score(1.0, peak_excess=1e6),         # … then a peak over its bound, however far
             feasibility_score(1e9)]                          # feasible: the objective itself
    scores = [s for s, _ in order]
    assert scores == sorted(scores, reverse=True) and scores[-1] == 1e9 < PENALTY <= scores[-2]
    assert [t for _, t in order] == [*TIERS, None]
    assert feasibility_score(1.0, failed=0.5)[0] < feasibility_score(1.0, failed=0.75)[0]   # graded in a tier
    assert feasibility_score(1.0, losses=math.nan)[1] == "contact_losses"


def test_when_nothing_is_feasible_convergence_is_not_traded_for_a_smaller_peak():
    # A bound below the 2 % band: every settled run breaks it, and b_f up to 40000 (ζ ≈ 20)
    # leaves runs unsettled with smaller peaks. The answer must be a settled one.
    r = _step_tune(budget=16, max_peak=9.5, free={"controller.bf": "500:40000"})
    assert not r.feasible
    assert r.search["violated"] == "peak" and r.search["failed"] == 0 and r.search["contact_losses"] == 0
    assert r.search["worst_peak_N"] > 9.5


def test_max_peak_expressions():
    assert parse_max_peak("1.2*force_desired", 50.0) == pytest.approx(60.0)
    assert parse_max_peak("1.2 * force_desired", 50.0) == pytest.approx(60.0)
    assert parse_max_peak("force_desired", 50.0) == 50.0
    assert parse_max_peak("75", 50.0) == 75.0 and parse_max_peak(75, 50.0) == 75.0
    assert parse_max_peak(None, 50.0) is None
    for bad in ("1.2*fd", "x", "-3", "0", "inf"):
        with pytest.raises(ParameterError):
            parse_max_peak(bad, 50.0)


def test_peak_bound_is_enforced():
    r = _step_tune(budget=10, max_peak=10.1)            # 1 % overshoot allowed
    assert r.max_peak == 10.1
    assert r.validation["worst_peak_N"] <= 10.1
    assert r.feasible


def test_cli_writes_a_loadable_scenario_with_the_comment_block(tmp_path):
    out, fig = tmp_path / "tuned.toml", tmp_path / "tuned.png"
    argv = ["tune", "paper-fig5", "--uncertain", f"environment.stiffness={K1}:{K2}", "--free",
            "controller.bf=500:4000", "--budget", "8", "--samples", "2", "--validate", "3", "--seed", "3",
            "--out", str(out), "--plot", str(fig), "--quiet", "--json"]
    argv += [a for k, v in STEP.items() for a in ("--set", f"{k}={v!r}")]
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(argv)
    summary = json.loads(buf.getvalue())
    assert rc == (0 if summary["feasible"] else 1)
    text = out.read_text()
    for needle in ("# uncertainty box: environment.stiffness in [10000, 12000]", "# objective: minimise the worst "
                   "settling_time_s", "# certificate (tuned): HOLDS", "# validation, fresh sample of 5 points"):
        assert needle in text
    scn = load_scenario(out)
    assert scn.controller.bf == summary["gains"]["controller.bf"]
    assert scn.environment.damping == 0.0 and scn.name == "paper-fig5-tuned"
    assert fig.stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tuned.png", "tuned.toml"]


def test_toml_round_trips_every_value():
    r = _step_tune(budget=3)
    path_text = scenario_toml(r)
    import tomllib
    data = tomllib.loads(path_text)
    assert data["controller"]["bv_max"] == math.inf
    assert data["scenario"]["description"] == r.scenario.description


@pytest.mark.parametrize("args, needle", [
    (["--uncertain", "environment.stifness=1e4:2e4", "--free", "controller.bf=0:10"], "environment.stifness"),
    (["--uncertain", "environment.stiffness=1e4-2e4", "--free", "controller.bf=0:10"], "malformed range"),
    (["--uncertain", "environment.stiffness=1e4:1e4", "--free", "controller.bf=0:10"], "empty range"),
    (["--uncertain", "environment.stiffness=1e4:2e4"], "empty box"),
    (["--free", "controller.bf=0:10"], "empty box"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "controller.bf=x:10"], "not a number"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "controller.bf=0:10", "--samples", "0"], "samples"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "controller.bf=0:10", "--budget", "0"], "budget"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "controller.bf=0:10", "--validate", "0"],
     "validate"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "environment.stiffness=0:10"],
     "both free and uncertain"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "controller.bf=0:10", "--max-peak", "2*fd"],
     "max_peak"),
    (["--uncertain", "environment.stiffness=-1:2e4", "--free", "controller.bf=0:10"], "environment.stiffness"),
    (["--uncertain", "environment.stiffness=1e4:2e4", "--free", "controller.bf=0:10", "--out", "x.csv"],
     ".toml"),
])
def test_bad_input_is_one_line_exit_2_and_no_file(tmp_path, capsys, args, needle):
    out = tmp_path / "tuned.toml"
    argv = ["tune", "paper-fig5", *args]
    if "--out" not in args:
        argv += ["--out", str(out)]
    else:
        argv[argv.index("x.csv")] = str(tmp_path / "x.csv")
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("semidamp: error:") and needle in err, err
    assert os.listdir(tmp_path) == []


def test_api_bad_input_raises_parameter_error():
    with pytest.raises(ParameterError, match="objective"):
        _step_tune(objective="fast")
    with pytest.raises(ParameterError, match="empty box"):
        _step_tune(free={})
    with pytest.raises(ParameterError, match="samples"):
        _step_tune(samples=0)


@pytest.mark.parametrize("budget", [1, 2, 5, 6, 9, 40])
def test_the_search_scores_exactly_its_budget_even_when_nelder_mead_stops_early(budget):
    from semidamp.sweeps.search import minimise
    seen = []

    def flat(z):                    # a flat score: Nelder–Mead stops at once
        seen.append(tuple(z))
        return 1.0
    pts = minimise(flat, 2, budget, np.random.default_rng(0), start=np.array([0.5, 0.5]))
    assert len(pts) == budget == len(seen) == len(set(seen))
    assert next(iter(pts)) == (0.5, 0.5)                        # the start is scored first
    again = minimise(flat, 2, budget, np.random.default_rng(0), start=np.array([0.5, 0.5]))
    assert list(again) == list(pts)                             # seeded
