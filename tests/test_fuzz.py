"""Property fuzz (issue 13): hostile inputs end in exactly one of a clean error (exit 2 /
ParameterError / ValueError naming the problem), a completed run or a failed run with a
reason — never another exception, never a hang (a per-example deadline).

Seeded and derandomised for CI (``FUZZ_SCALE`` multiplies the example counts for a
longer local profile: ``FUZZ_SCALE=10 make fuzz``)."""

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import semidamp as sd
from semidamp.config import SECTIONS, ParameterError

SCALE = float(os.environ.get("FUZZ_SCALE", "1"))


def profile(n, deadline_ms=2000):
    return settings(max_examples=max(1, int(n * SCALE)), derandomize=True, deadline=deadline_ms,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture])


KEYS = sorted(f"{s}.{f}" for s, cls in SECTIONS.items() for f in cls.__dataclass_fields__)
HOSTILE = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, -1e-308, 0.0, -0.0, -1.0, 1.0,
                     0, -1, 2**63, 10**400, True, False, "", "abc", "inf", "-z", "1,2,3", [], [1.0], [[1]], {}]),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.text(max_size=20),
    st.lists(st.floats(), max_size=4))
BASES = ["paper-fig4", "paper-fig8", "paper-fig8-learning", "ur10-balloon-semiactive", "ur10-plate-bf1800-real"]


@profile(4000, deadline_ms=1000)
@given(base=st.sampled_from(BASES), key=st.sampled_from(KEYS), value=HOSTILE)
def test_any_value_of_any_key_is_accepted_or_a_parameter_error(base, key, value):
    try:
        sd.load_scenario(base, {key: value})
    except ParameterError as exc:
        assert key.split(".")[0] in str(exc) or "sim.duration" in str(exc) or "sensor." in str(exc)


SHORT = {"sim.duration": 0.02}


@profile(1500, deadline_ms=5000)
@given(base=st.sampled_from(BASES), key=st.sampled_from(KEYS), value=HOSTILE)
def test_a_valid_hostile_configuration_completes_or_fails_cleanly(base, key, value):
    """At short durations: the run completes, or fails with success false and a reason.
    A valid long ``sim.duration`` (e.g. 853 s of paper-fig4: 3.8e6 rows, 1–10 s on two
    shared cores) is validated here but not run: it is ordinary work within the stated
    budget, not a short hostile run."""
    try:
        scn = sd.load_scenario(base, {**SHORT, key: value})
    except ParameterError:
        return
    if scn.sim.duration > 1.0:
        event("a valid long duration: validated, not run")
        return
    res = sd.simulate(scn)
    assert isinstance(res.success, bool) and res.message
    if res.success:
        assert np.isfinite(res.x).all() and np.isfinite(res.force).all()
    sd.contact_metrics(res)


@profile(1500, deadline_ms=1000)
@given(argv=st.lists(st.one_of(st.sampled_from(["simulate", "stability", "estimate", "run", "scenarios", "--json",
                                                "--set", "--log", "--plot", "--fast", "--robot", "paper-fig4",
                                                "ur10-balloon-semiactive", "sim.duration=0.01", "--duration", "0.01",
                                                "-1", "nan", "/proc/x", ""]),
                                st.text(max_size=12)), max_size=6))
def test_any_command_line_is_handled(argv, capsys):
    """Exit 0, 1, 2 or 3, never a traceback (argparse's own usage errors exit 2 too)."""
    from semidamp.cli import main
    if argv and argv[0] in ("simulate", "stability", "run"):
        argv = argv + ["--set", "sim.duration=0.01"]
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:                # argparse: --help (0) or a usage error (2)
        code = exc.code
    _, err = capsys.readouterr()
    assert code in (0, 1, 2, 3) and "Traceback" not in err


@profile(1500, deadline_ms=500)
@given(method=st.sampled_from(["bfgs", "bfgs-fresh", "bfgs-cumulative", "lbfgs", "rls", "ls"]),
       samples=st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True),
                                  st.floats(allow_nan=True, allow_infinity=True),
                                  st.floats(allow_nan=True, allow_infinity=True)), max_size=30))
def test_estimators_never_report_a_non_finite_estimate(method, samples):
    est = sd.make_estimator(method)
    for x, v, f in samples:
        e = est.update(x, v, f)
        assert math.isfinite(e.k) and math.isfinite(e.b)


@profile(1500, deadline_ms=500)
@given(t=st.floats(allow_nan=True, allow_infinity=True), x=st.floats(allow_nan=True, allow_infinity=True),
       v=st.floats(allow_nan=True, allow_infinity=True), f=st.floats(allow_nan=True, allow_infinity=True),
       k=st.floats(min_value=1e-9, max_value=1e15))
def test_controllers_never_emit_a_non_finite_command(t, x, v, f, k):
    from semidamp.control import Measurement, make_controller, make_speed_mode
    from semidamp.control.base import NonFiniteError
    scn = sd.load_scenario("ur10-balloon-semiactive")
    for ctrl in (make_controller(scn), make_speed_mode(scn, make_controller(scn))):
        ctrl.set_stiffness(k)
        try:
            cmd = ctrl.step(t, Measurement(x, v, f))
        except NonFiniteError:
            continue
        assert math.isfinite(cmd.force) and (cmd.velocity is None or math.isfinite(cmd.velocity))


@profile(1000, deadline_ms=500)
@given(text=st.text(max_size=200))
def test_any_log_file_reads_or_is_a_value_error(text, tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "log.csv"
    path.write_text(text, encoding="utf-8")
    try:
        log, skipped = sd.read_csv(path)
    except ValueError:
        return
    assert skipped >= 0 and np.isfinite(log.t).all()


# ---------------------------------------------------------------- scenario files
def _toml_value(v) -> str:
    """One TOML value (floats with nan/inf, strings JSON-escaped, which TOML accepts)."""
    import json
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


def _toml(doc: dict) -> str:
    lines = []
    for sec, body in doc.items():
        if isinstance(body, dict):
            lines.append(f"[{sec}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in body.items()]
        else:
            lines.insert(0, f"{sec} = {_toml_value(body)}")
    return "\n".join(lines) + "\n"


def _base_docs():
    import tomllib
    from importlib.resources import files
    return {b: tomllib.loads((files("semidamp.scenarios") / f"{b}.toml").read_text(encoding="utf-8")) for b in BASES}


DOCS = _base_docs()
#: TOML-writable hostile values (TOML has no null and no integers beyond 64 bits).
TOML_VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 0.0, -0.0, -1.0, 1.0, 0, -1,
                     2**63 - 1, -2**63, True, False, "", "abc", "inf", "none", [], [1.0], [[1]], {"a": 1}]),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**63, 2**63 - 1), st.text(max_size=12),
    st.lists(st.floats(), max_size=3))
NUMERIC = sorted({f"{sec}.{k}" for d in DOCS.values() for sec, body in d.items() if isinstance(body, dict)
                  for k, v in body.items() if isinstance(v, float) and not isinstance(v, bool)})
EDIT = st.one_of(
    st.tuples(st.just("scale"), st.sampled_from(NUMERIC), st.floats(0.5, 2.0)),     # a plausible variant
    st.tuples(st.just("scale"), st.sampled_from(NUMERIC), st.floats(0.5, 2.0)),
    st.tuples(st.just("set"), st.sampled_from(KEYS), TOML_VALUES),                  # a known key, any value
    st.tuples(st.just("set"), st.sampled_from([f"{s}.bogus" for s in SECTIONS] + ["nosection.key"]), TOML_VALUES),
    st.tuples(st.just("drop"), st.sampled_from(sorted(SECTIONS)), st.none()),       # a whole section gone
    st.tuples(st.just("scalar"), st.sampled_from(sorted(SECTIONS)), TOML_VALUES))   # a section that is a value


@profile(500, deadline_ms=3000)
@given(base=st.sampled_from(BASES), edits=st.lists(EDIT, max_size=4),
       corrupt=st.one_of(st.none(), st.none(), st.none(),
                         st.tuples(st.integers(0, 10**6), st.binary(min_size=0, max_size=4), st.integers(0, 3))))
def test_any_scenario_file_simulates_or_is_one_line(base, edits, corrupt, tmp_path_factory, capsys):
    """``semidamp simulate FILE``: a base scenario's document with keys set to hostile
    values, plausible variants (a number scaled by 0.5–2), unknown keys and sections,
    sections dropped or replaced by a value, and then (a quarter of the time) bytes
    overwritten anywhere (invalid UTF-8 or TOML). Exit 0 or 1 (a run),
    or exit 2 with one line; never a traceback."""
    import copy
    from semidamp.cli import main
    doc = copy.deepcopy(DOCS[base])
    for op, where, value in edits:
        sec, _, key = where.partition(".")
        if op == "drop":
            doc.pop(where, None)
        elif op == "scalar":
            doc[where] = value
        elif op == "scale":
            body = doc.get(sec)
            if isinstance(body, dict) and isinstance(body.get(key), float):
                body[key] *= value
        else:
            body = doc.setdefault(sec, {})
            if isinstance(body, dict):
                body[key] = value
    data = _toml(doc).encode("utf-8")
    if corrupt is not None:
        at, junk, cut = corrupt
        at %= len(data) + 1
        data = data[:at] + junk + data[at + cut:]
    path = tmp_path_factory.mktemp("scn") / "scenario.toml"
    path.write_bytes(data)
    capsys.readouterr()
    code = main(["simulate", str(path), "--set", "sim.duration=0.01", "--json"])
    out, err = capsys.readouterr()
    event(f"exit {code}")
    assert "Traceback" not in err
    assert code in (0, 1, 2), (code, err)
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("semidamp: error: "), err
    else:
        import json
        assert isinstance(json.loads(out)["success"], bool)


# ---------------------------------------------------------------- robot and twin adapters
ROBOT_KEYS = sorted(f"robot.{f}" for f in SECTIONS["robot"].__dataclass_fields__)
ROBOT_FLAGS = ["--axis", "--frame", "--surface", "--force-limit", "--speed-limit", "--workspace",
               "--stale-periods", "--ramp-periods", "--change", "--duration"]
TEXT_VALUES = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e308", "-1", "0", "1", "2", "0.5", "tool", "base",
                                         "-z", "z", "0,0,1", "0,0,0", "1,2", "nan,0,1", "[0.0, 0.0, -1.0]",
                                         "[1, 2]", "'tool'", "\"base\"", "0,0,0:1,1,1", "1:controller.kp2=20",
                                         "true", "", "x=y", "1e-300"]),
                        st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text(max_size=10))


#: Values the robot and loop keys take in normal use (drawn two times in three).
PLAUSIBLE = {"robot.axis": ["[0.0, 0.0, -1.0]", "[0, 1, 0]", "[0.0, 0.6, -0.8]"], "robot.frame": ["base", "tool"],
             "robot.surface": ["[0.0, 0.0, 0.0]", "[0.1, 0.0, -0.01]"], "robot.force_limit": ["40", "inf", "5"],
             "robot.speed_limit": ["0.1", "inf", "1"], "robot.stale_periods": ["1", "3", "10"],
             "robot.ramp_periods": ["1", "50"], "sim.duration": ["0.2", "2"], "actuator.delay": ["1", "3"],
             "sensor.force_noise": ["0.5", "5"], "controller.period": ["0.01"],
             "estimator.method": ["rls", "none", "lbfgs"], "actuator.accel_limit": ["0.25", "5"],
             "actuator.lag": ["0.008", "0"], "plant.mass": ["1", "0.2"]}


def _setting(keys):
    return st.sampled_from(keys).flatmap(
        lambda k: st.tuples(st.just(k), st.one_of(st.sampled_from(PLAUSIBLE[k]), st.sampled_from(PLAUSIBLE[k]),
                                                  TEXT_VALUES)))


def _run_cli(argv, capsys):
    from semidamp.cli import main
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:                # argparse: a flag without its value
        code = exc.code
    _, err = capsys.readouterr()
    event(f"exit {code}")
    assert "Traceback" not in err
    assert code in (0, 1, 2, 3), (code, err)
    if code == 2 and err.startswith("semidamp: error: "):
        assert len(err.strip().splitlines()) == 1, err
    return code


@profile(300, deadline_ms=3000)
@given(sets=st.lists(_setting(ROBOT_KEYS + ["sim.duration", "actuator.delay", "sensor.force_noise",
                                            "controller.period", "estimator.method"]), max_size=3),
       flags=st.lists(st.tuples(st.sampled_from(ROBOT_FLAGS), TEXT_VALUES), max_size=1))
def test_run_on_the_simulated_robot_with_any_robot_settings(sets, flags, capsys):
    """``semidamp run --robot sim --fast`` with fuzzed ``robot.*`` keys, a few loop keys and
    the robot flags: a summary (exit 0, or 1/3 for a stop or a refusal), or one line
    and exit 2. 0.4 s of robot time: the approach and the touch."""
    _run_cli(_robot_argv("sim", "0.4", sets, flags), capsys)


@profile(150, deadline_ms=3000)
@given(sets=st.lists(_setting(ROBOT_KEYS + ["actuator.accel_limit", "actuator.lag", "plant.mass"]), max_size=3),
       flags=st.lists(st.tuples(st.sampled_from(ROBOT_FLAGS[:5]), TEXT_VALUES), max_size=1))
def test_run_on_the_mujoco_twin_with_any_robot_settings(sets, flags, capsys):
    """The same on the MuJoCo UR10 twin (``--robot mujoco --fast``), 0.05 s."""
    pytest.importorskip("mujoco")
    _run_cli(_robot_argv("mujoco", "0.05", sets, flags), capsys)


def _robot_argv(robot: str, duration: str, sets, flags) -> list[str]:
    """``semidamp run`` on the balloon with ``--set`` pairs and extra flags."""
    argv = ["run", "ur10-balloon-semiactive", "--robot", robot, "--fast", "--json", "--quiet", "--duration", duration]
    for k, v in sets:
        argv += ["--set", f"{k}={v}"]
    for f, v in flags:
        argv += [f, v]
    return argv


# ---------------------------------------------------------------- sweep, tune and twin arguments
RANGES = ["environment.stiffness=log:1e3:1e4", "environment.damping=0:40", "environment.stiffness=0:1e4:2",
          "controller.bf=10,100", "controller.lam=log:0:1", "controller.bf=nan:1", "controller.bf=1:0",
          "environment.stiffness=1e3:1e3", "nope.key=0:1", "controller.bf", "=0:1", "controller.bf=", "a=b:c",
          "controller.bf=1e400:1e401", "controller.bf=-inf:0", "controller.bf=0:1:0", "controller.bf=0:1:-3"]
SWEEP_FLAGS = {"--vary": RANGES, "--grid": RANGES, "--samples": ["0", "-1", "1", "2", "x", "1e3", ""],
               "--seed": ["0", "-5", "nan", "1.5"], "--set": ["sim.duration=-1", "controller.bf=nan", "x=1", "=",
                                                              "controller.kind=admittance", "sim.duration=0.005"],
               "--metric": ["peak_force_N", "nope", ""], "--backend": ["batch", "scalar", "gpu"],
               "--workers": ["0", "-1", "x"]}   # (no --scheduler: it would resolve a host name)
TUNE_FLAGS = {"--uncertain": RANGES, "--free": RANGES, "--objective": ["settling", "peak", "rms", "speed", ""],
              "--max-peak": ["1.2*force_desired", "force_desired", "0", "-3", "x*force_desired", "nan", "60"],
              "--set": SWEEP_FLAGS["--set"], "--backend": SWEEP_FLAGS["--backend"], "--seed": SWEEP_FLAGS["--seed"]}
TWIN_FLAGS = {"--set": SWEEP_FLAGS["--set"] + ["controller.kind=slow-approach", "robot.force_limit=1"],
              "--duration": ["0", "-1", "nan", "1e308", "0.01", "x"]}


def _flags(table):
    opt = st.sampled_from(sorted(table))
    return st.lists(opt.flatmap(lambda o: st.tuples(st.just(o), st.one_of(st.sampled_from(table[o]),
                                                                          st.text(max_size=8)))), max_size=4)


def _no_partial(out, code):
    """A refusal (exit 2) leaves nothing; a result (0, or tune's 1: infeasible, said in the
    file) is whole and loads."""
    left = [p.name for p in out.parent.iterdir() if p.name.startswith(out.stem)]
    if code not in (0, 1):
        assert left == [], (code, left)
    elif left:
        assert left == [out.name], left
        if out.suffix == ".toml":
            sd.load_scenario(str(out))
        else:
            import pandas as pd
            assert len(pd.read_csv(out) if out.suffix == ".csv" else pd.read_parquet(out)) > 0


@profile(200, deadline_ms=4000)
@given(flags=_flags(SWEEP_FLAGS), cmd=st.sampled_from(["sweep", "tune"]), fmt=st.sampled_from([".csv", ".parquet"]))
def test_sweep_and_tune_arguments_run_or_are_one_line(flags, cmd, fmt, capsys, tmp_path_factory):
    """``semidamp sweep`` and ``tune`` with fuzzed ranges, counts, seeds, backends and
    worker counts, bounded work (a 5 ms run, tiny budgets given last): a result, or one
    line and exit 2, with no partial output file."""
    out = tmp_path_factory.mktemp(cmd) / ("out" + (fmt if cmd == "sweep" else ".toml"))
    if cmd == "tune":
        flags = [(o, v) for o, v in flags if o in TUNE_FLAGS] + [("--free", "controller.bf=100:1000"),
                                                                 ("--uncertain", "environment.damping=0:40")]
    argv = [cmd, "paper-fig5"]
    for o, v in flags:
        argv += [o, v]
    argv += ["--set", "sim.duration=0.005", "--out", str(out), "--quiet"]
    argv += ["--samples", "2"] if cmd == "sweep" else ["--budget", "1", "--samples", "1", "--validate", "1"]
    if cmd == "sweep" and not any(o in ("--vary", "--grid") for o, _ in flags):
        argv += ["--vary", "environment.stiffness=log:1e3:1e4"]
    _no_partial(out, _run_cli(argv, capsys))


@profile(60, deadline_ms=4000)
@given(flags=_flags(TWIN_FLAGS))
def test_twin_arguments_run_or_are_one_line(flags, capsys):
    """``semidamp twin`` with fuzzed settings and durations (at most 0.02 s of twin time)."""
    pytest.importorskip("mujoco")
    argv = ["twin", "ur10-balloon-semiactive", "--json"]
    for o, v in flags:
        argv += [o, v]
    _run_cli(argv + ["--set", "sim.duration=0.02", "--duration", "0.02"], capsys)
