"""Issue 13's reproducers: every one is a clean error (exit 2, one line), a clean failed
run (``success`` false with the reason) or a correct result — never a traceback or a hang."""

import json
import math

import pytest

import semidamp as sd
from semidamp.cli import main


def cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


NUMBERS = [  # (scenario, overrides, the key named in the error, or None for a clean failed run)
    ("paper-fig4", ["plant.mass=1e-300"], "plant.mass"),
    ("paper-fig4", ["controller.kd=1e308"], "controller.kd"),
    ("paper-fig4", ["controller.bf=1e308"], "controller.bf"),
    ("paper-fig4", ["controller.kp2=1e300"], "controller.kp2"),
    ("paper-fig4", ["environment.stiffness=1e308"], "environment.stiffness"),
    ("paper-fig4", ["environment.damping=1e308"], "environment.damping"),
    ("paper-fig4", ["controller.period=1e308"], "controller.period"),
    ("paper-fig4", ["environment.stiffness=1e300"], "environment.stiffness"),
    ("paper-fig8", ["sim.duration=1e-300"], "sim.duration"),
    ("paper-fig8", ["sim.duration=1e308"], "sim.duration"),
    ("ur10-balloon-semiactive-real", ["actuator.delay=1000000000"], "actuator.delay"),
    ("paper-fig4", ["plant.mass=" + "1" * 5000], "plant.mass"),
    ("paper-fig4", ["controller.period=1e-300"], "controller.period"),
    ("paper-fig4", ["sim.output_step=1e-300"], "sim.output_step"),
    ("paper-fig8", ["sim.atol=1e-300"], "sim.atol"),
    ("paper-fig8-learning", ["estimator.period=1e-300"], "estimator.period"),
    ("paper-fig4", ["sim.duration=1e3", "controller.period=1e-5"], "sim.duration"),
    # valid numbers whose run would need an unbounded grid: a clean failed run, at once
    ("paper-fig4", ["controller.kd=1e15"], None),
    ("paper-fig4", ["controller.kp1=1e15", "controller.kd=0"], None),
    ("paper-fig4", ["plant.mass=1e-6"], None),
    ("paper-fig4", ["controller.period=1e-4", "environment.stiffness=1e15"], None),
]


@pytest.mark.parametrize("name, overrides, key", NUMBERS)
def test_extreme_numbers_are_a_clean_error_or_a_clean_failed_run(capsys, name, overrides, key):
    argv = ["simulate", name, "--json"] + [a for o in overrides for a in ("--set", o)]
    code, out, err = cli(capsys, *argv)
    if key is not None:
        assert code == 2 and out == "" and err.count("\n") == 1 and key in err
    else:
        data = json.loads(out)
        assert code == 1 and data["success"] is False
        assert "a stated limit" in data["message"] or "numerical failure" in data["message"]


def test_a_numerical_failure_inside_the_loop_is_a_failed_run(monkeypatch):
    import semidamp.sim as simmod

    def boom(*args, **kwargs):
        raise OverflowError("math range error")
    monkeypatch.setattr(simmod, "run_continuous", boom)
    res = sd.simulate(sd.load_scenario("paper-fig5"))
    assert res.success is False and res.message.startswith("numerical failure: OverflowError")


@pytest.fixture
def files(tmp_path):
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00binary")
    (tmp_path / "deep.toml").write_text("a = " + "[" * 3000 + "]" * 3000)
    (tmp_path / "afile").write_text("x")
    return tmp_path


@pytest.mark.parametrize("argv, words", [
    (["simulate", "{d}/bin.toml"], "not UTF-8"),
    (["simulate", "{d}/deep.toml"], "nested too deeply"),
    (["simulate", "paper-fig5", "--log", "/proc/x.csv"], "--log"),
    (["simulate", "paper-fig5", "--log", "{d}"], "is a directory"),
    (["simulate", "paper-fig5", "--log", "/dev/full"], "not a regular file"),
    (["simulate", "paper-fig5", "--plot", "{d}/run.xyz"], "unknown figure format"),
    (["simulate", "paper-fig5", "--plot", "/proc/run.png"], "--plot"),
    (["reproduce", "--out", "/proc/x"], "--out"),
    (["reproduce", "--out", "/dev/null/x"], "not a directory"),
    (["reproduce", "--out", "{d}/afile/sub"], "not a directory"),
    (["reproduce", "--out", ""], "must not be empty"),
    (["estimate", "{d}/bin.toml", "--plot", "{d}/e.xyz"], "unknown figure format"),
    (["run", "ur10-balloon-semiactive", "--fast", "--log", "/proc/x.csv"], "--log"),
])
def test_bad_paths_are_one_line_exit_2_and_nothing_is_written(capsys, files, argv, words):
    before = sorted(p.name for p in files.iterdir())
    code, out, err = cli(capsys, *[a.format(d=files) for a in argv])
    assert code == 2 and err.count("\n") == 1 and words in err
    assert sorted(p.name for p in files.iterdir()) == before


def test_ctrl_c_is_one_line_and_exit_130(capsys, monkeypatch):
    import semidamp.sim as simmod

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(simmod, "simulate", interrupted)
    code, out, err = cli(capsys, "simulate", "paper-fig5")
    assert code == 130 and err.count("\n") == 1 and "interrupted" in err


def test_an_interrupted_reproduce_leaves_the_old_report_as_it_was(capsys, monkeypatch, tmp_path):
    """Write then rename: the old report.md and metrics.json stay, and no new figure or
    temporary directory is left beside them."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("old report")
    (out / "metrics.json").write_text("{}")
    import semidamp.report.reproduce as rep

    def plan(progress=True):
        return {"claims": []}, {}

    def draw(where, summary, results):
        (where / "fig.png").write_bytes(b"half")
        raise KeyboardInterrupt
    monkeypatch.setattr(rep, "run_plan", plan)
    monkeypatch.setattr(rep, "draw_figures", draw)
    code, _, err = cli(capsys, "reproduce", "--out", str(out), "--quiet")
    assert code == 130
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "report.md"]
    assert (out / "report.md").read_text() == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_log_write_that_fails_leaves_no_partial_file(capsys, monkeypatch, tmp_path):
    import semidamp.results as results

    def full(self, path):
        with open(path, "w") as fh:
            fh.write("t,x\n0,")
        raise OSError(28, "No space left on device", str(path))
    monkeypatch.setattr(results.Log, "to_csv", full)
    code, _, err = cli(capsys, "simulate", "paper-fig5", "--log", str(tmp_path / "run.csv"))
    assert code == 1 and "No space left on device" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def _controllers():
    from semidamp.control import make_controller, make_speed_mode
    scn = sd.load_scenario("paper-fig8")
    ur = sd.load_scenario("ur10-balloon-semiactive")
    return {"paper-fig8 hybrid": make_controller(scn),
            "ur10 speed mode": make_speed_mode(ur, make_controller(ur))}


@pytest.mark.parametrize("which", ["paper-fig8 hybrid", "ur10 speed mode"])
def test_no_non_finite_command_ever_leaves_a_controller(which):
    """The fuzz's 60 non-finite or huge inputs: each either raises NonFiniteError (policy:
    stop, the caller commands nothing) or gives a finite command."""
    from semidamp.control import Measurement
    from semidamp.control.base import NonFiniteError
    ctrl = _controllers()[which]
    bad = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 1e300]
    good = (1.0, 0.001, 0.0, 10.0)
    raised = 0
    for field in range(4):
        for v in bad:
            for sign in (1.0, -1.0):
                args = list(good)
                args[field] = sign * v
                t, x, xd, f = args
                try:
                    cmd = ctrl.step(t, Measurement(x, xd, f))
                except NonFiniteError:
                    raised += 1
                    continue
                assert math.isfinite(cmd.force) and (cmd.velocity is None or math.isfinite(cmd.velocity))
    assert raised >= 24                      # every NaN and inf input at least


def test_a_speed_mode_that_refuses_keeps_its_integrator():
    from semidamp.control import Measurement
    from semidamp.control.base import NonFiniteError
    speed = _controllers()["ur10 speed mode"]
    speed.reset(velocity=0.03)
    with pytest.raises(NonFiniteError, match="xdot"):
        speed.step(0.0, Measurement(0.0, float("nan"), 0.0))
    assert speed.v_cmd == 0.03


def test_a_tiny_learned_stiffness_is_refused():
    from semidamp.control import make_controller
    c = make_controller(sd.load_scenario("paper-fig8"))
    with pytest.raises(ValueError, match="stiffness"):
        c.set_stiffness(1e-300)


def test_a_controller_that_emits_nan_makes_a_failed_run():
    """simulate's success is false whenever a state or command went non-finite."""
    from semidamp.control import Command

    class Broken:
        def reset(self):
            pass

        def step(self, t, m):
            return Command(float("nan") if t > 0.5 else 0.0, 0)
    res = sd.simulate(sd.load_scenario("paper-fig4", {"controller.period": 1e-3}), controller=Broken())
    assert res.success is False and ("non-finite" in res.message or "diverged" in res.message)
    import numpy as np
    assert np.isfinite(res.x).all() and np.isfinite(res.command).all() and res.t[-1] <= 0.501
    sd.contact_metrics(res)                      # the part that ran, finite


def test_metrics_refuse_non_finite_samples_by_name():
    import numpy as np
    with pytest.raises(ValueError, match="'force' has 1 non-finite"):
        sd.contact_metrics({"t": [0, 1, 2], "x": [-1, 0.5, 1], "xdot": [1, 1, 1], "force": [0, np.inf, 5]},
                           force_desired=10.0)


def test_an_ideal_speed_mode_robot_releases_a_unilateral_surface_at_the_velocity_jump():
    """Regression: at each sample the ideal actuator's velocity jumps, and k x + b ẋ can
    jump below 0 with it; no crossing was located inside the period, so the run went on
    "in contact" with a negative unilateral force (−797 N here)."""
    ov = {"environment.stiffness": 5020.055394628075, "environment.damping": 571.3749006565421,
          "environment.unilateral": True, "plant.mass": 0.38917637475307876,
          "controller.kp2": 171.77986339059856, "controller.bf": 661.367978373603, "sim.duration": 0.5}
    res = sd.simulate(sd.load_scenario("ur10-balloon-semiactive", ov))
    assert res.force.min() >= 0.0
    kinds = [e.kind for e in res.events]
    assert "unilateral-" in kinds
    jumps = [e for e in res.events if e.kind == "unilateral-"]
    T = 0.01
    assert any(abs(e.t / T - round(e.t / T)) < 1e-9 for e in jumps)      # located at a sample


RANDOM = [  # seeded random valid configurations (the fuzz's properties on every one)
    dict(base=b, **{"environment.stiffness": k, "environment.damping": c, "environment.unilateral": u,
                    "plant.mass": m, "controller.kp2": kp2, "controller.bf": bf, "sim.duration": 0.4})
    for b, k, c, u, m, kp2, bf in [
        ("paper-fig4", 1e4, 20.0, True, 1.0, 100.0, 1.0), ("paper-fig4", 3e5, 0.0, True, 0.05, 5.0, 300.0),
        ("paper-fig8", 2e3, 50.0, True, 0.3, 1.0, 10.0), ("ur10-balloon-semiactive", 8e3, 300.0, True, 1.0, 50.0, 50.0),
        ("ur10-plate-bf1800", 2.4e2, 388.0, True, 3.0, 8.4, 225.0), ("ur10-balloon-bf50", 1e5, 2.0, False, 1.0, 10.0, 50.0),
        ("ur10-balloon-semiactive-real", 2e3, 1.0, True, 1.0, 10.0, 50.0),
    ]]


@pytest.mark.parametrize("case", RANDOM, ids=lambda c: f"{c['base']}-{c['environment.stiffness']:g}")
def test_properties_hold_on_random_configurations(case):
    """t is non-decreasing; a unilateral force is >= 0; the metrics agree with the arrays:
    peak >= max(force), and the losses are the releases counted in the events."""
    import numpy as np
    case = dict(case)
    scn = sd.load_scenario(case.pop("base"), case)
    res = sd.simulate(scn)
    m = sd.contact_metrics(res)
    assert np.all(np.diff(res.t) >= 0)
    if scn.environment.unilateral:
        assert res.force.min() >= 0.0
    if m["peak_force_N"] is not None:
        assert m["peak_force_N"] >= res.force.max() * (1 - 1e-12)
        releases = sum(e.kind == "release" for e in res.events)
        assert m["contact_losses"] == releases


def test_a_closed_pipe_is_a_quiet_success(monkeypatch):
    """`semidamp stability x | head`: BrokenPipeError is an OSError, caught first."""
    import io
    import sys

    import semidamp.cli as climod

    def closed(args):
        raise BrokenPipeError(32, "Broken pipe")
    monkeypatch.setattr(climod, "cmd_scenarios", closed)
    monkeypatch.setattr(sys, "stderr", io.StringIO())       # main closes stderr on a broken pipe
    assert climod.main(["scenarios"]) == 0


STIFF = {"environment.stiffness": 4.2e5, "environment.damping": 671.0, "plant.mass": 0.02,
         "environment.unilateral": True, "sim.duration": 0.13, "trajectory.kind": "constant_velocity",
         "trajectory.start": -0.001, "trajectory.velocity": 0.1, "initial.position": -0.001,
         "initial.velocity": 0.1}


@pytest.mark.parametrize("learner", [{"estimator.method": "none"}, {"estimator.period": 1e-5}])
def test_a_stiff_continuous_run_stops_up_front_with_its_solver_work(learner):
    """The fuzz's slow case (issue 13): a 20 g plant on k_e = 4.2e5 N/m, b_e = 671 N·s/m.
    In contact the force feedback of the contact damping gives a closed-loop rate of
    ~3.4e6 1/s, so the output grid asks for 7.3e-8 s and DOP853's step cap (20 grid
    steps) for 1.5e-6 s: 8.2e4 steps and 1.6e6 rows for 0.12 s of contact, 16 s (23 s
    with a 100 kHz learner, whose samples end a region every 1e-5 s). It now stops at
    the touch, before any of that work, with the estimate in its reason."""
    from semidamp.sim.common import MAX_SOLVER_STEPS
    res = sd.simulate(sd.load_scenario("paper-fig8-learning", {**STIFF, **learner}))
    assert not res.success and "DOP853 steps" in res.message and f"at most {MAX_SOLVER_STEPS:g}" in res.message
    needed = float(res.message.split("needs about ")[1].split()[0])
    assert needed > 8e4
    assert res.t[-1] == pytest.approx(0.01, abs=1e-9) and len(res.t) < 1000   # stopped at the touch


def test_a_long_ordinary_continuous_run_is_within_the_solver_budget():
    """paper-fig8 for 12 s (about 8.6e3 DOP853 steps, 8× the default run) still completes."""
    res = sd.simulate(sd.load_scenario("paper-fig8", {"sim.duration": 12.0}))
    assert res.success and res.t[-1] == 12.0


@pytest.mark.parametrize("argv", [
    ["sweep", "paper-fig5", "--vary", "environment.stiffness=log:1e3:1e4", "--samples", "2", "--seed", "-5"],
    ["tune", "paper-fig5", "--uncertain", "environment.stiffness=log:1e3:1e4", "--free", "controller.bf=1:2",
     "--seed", "-1", "--budget", "1"],
    ["sweep", "paper-fig5", "--grid", "\x1e", "--samples", "2"],           # a control character echoed
])
def test_found_by_the_fuzz_a_negative_seed_and_an_unprintable_key_are_one_line(argv, capsys, tmp_path):
    from semidamp.cli import main
    out = tmp_path / "o.csv"
    assert main(argv + ["--out", str(out), "--set", "sim.duration=0.005", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("semidamp: error: ") and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_a_bench_grid_with_nothing_left_to_judge_is_one_line_and_writes_nothing(capsys, tmp_path):
    """One case per loop class: the tuning split takes it, and the report had nothing to
    judge (a traceback, after part of the output was written). Now refused up front."""
    from semidamp.cli import main
    out = tmp_path / "bench"
    argv = ["bench-control", "--loops", "speed-125Hz", "--budget", "1", "--workers", "1", "--axis", "stiffness=1e3",
            "--axis", "damping=2", "--axis", "speed=0.3", "--axis", "surface=known", "--out", str(out), "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "no case to judge" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() or list(out.iterdir()) == []
