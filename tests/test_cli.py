import csv
import json
import subprocess
import sys

import pytest

from semidamp.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_scenarios_lists_one_line_each(capsys):
    code, out, _ = run(capsys, "scenarios")
    assert code == 0
    lines = out.strip().splitlines()
    assert any(l.startswith("paper-fig4 ") for l in lines)
    assert all(len(l.split(None, 1)) == 2 for l in lines)


def test_simulate_json_is_exactly_one_object(capsys):
    code, out, _ = run(capsys, "simulate", "paper-fig5", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["success"] is True and data["message"] == "completed"
    assert data["peak_force_N"] == pytest.approx(40.0)
    assert data["post_impact_peak_N"] is None
    for k in ("first_contact_s", "impact_velocity_mps", "max_penetration_m", "overshoot_pct",
              "settling_time_s", "contact_losses", "airborne_s", "final_force_N", "rms_force_error_N", "energy_J"):
        assert k in data


def test_simulate_set_log_and_plot(capsys, tmp_path):
    log, png = tmp_path / "run.csv", tmp_path / "run.png"
    code, out, _ = run(capsys, "simulate", "paper-fig4", "--set", "controller.bf=50", "--set", "sim.duration=1.1",
                       "--json", "--log", str(log), "--plot", str(png))
    assert code == 0 and json.loads(out)["success"]
    with open(log) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "x", "xdot", "force", "command", "mode", "in_contact"]
    body = [list(map(float, r)) for r in rows[1:]]
    assert body[-1][0] == pytest.approx(1.1)
    assert {r[5] for r in body} == {0.0, 1.0} and {r[6] for r in body} == {0.0, 1.0}
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_failed_run_exits_1_with_partial_metrics(capsys):
    code, out, _ = run(capsys, "simulate", "paper-fig4", "--json", "--set", "controller.period=5e-3",
                       "--set", "sim.duration=5", "--set", "sim.divergence_limit=2")
    assert code == 1
    data = json.loads(out)
    assert data["success"] is False and "diverged" in data["message"]
    assert data["first_contact_s"] is not None


@pytest.mark.parametrize("args, needle", [
    (["--set", "controller.kp9=1"], "controller.kp9=1: unknown configuration key"),
    (["--set", "plant.mass=-1"], "plant.mass=-1.0: must be > 0"),
    (["--set", "controller.kp1=nan"], "controller.kp1=nan: must not be NaN"),
    (["--set", "controller.period=-0.01"], "controller.period=-0.01: must be >= 0"),
])
def test_bad_input_one_line_exit_2_nothing_written(capsys, tmp_path, args, needle):
    log = tmp_path / "never.csv"
    code, out, err = run(capsys, "simulate", "paper-fig4", "--log", str(log), *args)
    assert code == 2 and out == ""
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not log.exists()


def test_console_script_no_traceback(tmp_path):
    p = subprocess.run([sys.executable, "-m", "semidamp.cli", "simulate", "nope"], capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr and "no such built-in scenario" in p.stderr
