"""`semidamp bench-control` on a reduced grid: rows, the tuner, goal line, winners, outputs."""

import csv
import json

import pytest

from semidamp.bench import CONTESTANTS, QUICK_GRID, make_cases, run_suite, split_cases
from semidamp.bench.goal import goal_met, references, winners
from semidamp.bench.report import summary, write_all
from semidamp.bench.tuning import SPACES, Dim, own_values, run_cost

TINY = {"stiffness": (1e4,), "damping": (20.0,), "speed": (0.3,), "surface": ("known", "unknown")}


@pytest.fixture(scope="module")
def tiny():
    return run_suite(TINY, budget=2, loops=["sampled-1kHz", "speed-125Hz"], reference_bf=(10.0, 1000.0))


def test_the_grid_split_and_offsets_are_seeded_and_stated():
    cases = make_cases()
    assert len(cases) == 5 * 4 * 3 * 2 * 4                      # every loop class, known and unknown
    assert make_cases(seed=1) != cases and make_cases() == cases
    tune, ev = split_cases(cases)
    assert len(tune) == 4 * 30 and not {c.id for c in tune} & {c.id for c in ev}
    assert split_cases(cases) == (tune, ev) and split_cases(cases, seed=1) != (tune, ev)
    unknown = [c.offset for c in cases if c.surface == "unknown"]
    assert all(abs(o) <= 0.005 for o in unknown) and len(set(unknown)) == len(unknown)
    assert all(c.offset == 0 for c in cases if c.surface == "known")
    assert len(make_cases(QUICK_GRID)) == 4 * 8


def test_every_contestant_runs_every_case_with_tuned_parameters(tiny):
    rows = tiny.rows
    assert len(rows) == 2 * 2 * len(CONTESTANTS)
    assert {r["contestant"] for r in rows} == set(CONTESTANTS)
    for r in rows:
        assert r["success"] in (True, False) and r["split"] in ("tuning", "evaluation")
        assert r["peak_bound_N"] == pytest.approx(max(11.0, 1.05 * 20 * 0.3))
        assert set(json.loads(r["params"])) <= set(SPACES[r["contestant"]])
    assert len(tiny.reference_rows) == 2 * 2 * 2
    for (name, loop), d in tiny.tuned.items():                          # the own values first, equal budget
        start = {k: SPACES[name][k].value(SPACES[name][k].unit(v)) for k, v in own_values(name, loop).items()}
        assert d.budget == 2 and len(d.history) == 2 and d.history[0][0] == start
        assert d.params == min(d.history, key=lambda h: h[1])[0]
    ties = sum(w.startswith("tie: ") for w in tiny.winners.values())
    assert sum(r["winner"] for r in rows) + ties == 4 == len(tiny.winners)     # one per case, or a tie


def test_the_suite_is_deterministic_and_independent_of_workers(tiny):
    again = run_suite(TINY, budget=2, loops=["sampled-1kHz", "speed-125Hz"], reference_bf=(10.0, 1000.0), workers=2)
    strip = lambda rows: [{k: v for k, v in r.items()} for r in rows]      # noqa: E731
    assert strip(again.rows) == strip(tiny.rows)


def test_every_contestant_is_tuned_by_the_tuners_minimise_with_the_same_budget(monkeypatch):
    import semidamp.sweeps.search as search
    from semidamp.bench import run as run_mod
    calls, runs = [], {}
    real_minimise, real_rows = search.minimise, run_mod.run_rows

    def minimise(score, p, budget, rng, start=None, **kw):
        calls.append((p, budget))
        return real_minimise(score, p, budget, rng, start, **kw)

    def run_rows(tasks, pool=None, done=None):
        tasks = list(tasks)
        for name, _, _ in tasks:
            runs[name] = runs.get(name, 0) + 1
        return real_rows(tasks, pool, done)
    monkeypatch.setattr(search, "minimise", minimise)
    monkeypatch.setattr(run_mod, "run_rows", run_rows)
    grid = {**TINY, "surface": ("known",), "stiffness": (1e3, 1e4), "damping": (2.0, 20.0)}
    res = run_suite(grid, budget=8, loops=["speed-125Hz"], contestants=["paper", "fixed-damping"],
                    reference_bf=(100.0,))
    assert sorted(calls) == [(2, 8), (4, 8)]                        # one search each, the same budget
    assert res.settings["tuner"] == "semidamp.sweeps.search.minimise"
    n_tune = res.settings["tuning_cases"]
    for name in ("paper", "fixed-damping"):
        scored = len(res.tuned[(name, "speed-125Hz")].history)
        assert scored == 8                                          # 8 distinct candidates, each on every tuning case
        assert runs[name] == scored * n_tune + 4 + (4 if name == "fixed-damping" else 0)   # + evaluation (+ ref)


def test_the_progress_bar_counts_every_run_of_the_suite(capsys):
    import re
    grid = {**TINY, "surface": ("known",), "stiffness": (1e3, 1e4)}
    res = run_suite(grid, budget=3, loops=["speed-125Hz"], contestants=["paper", "fixed-damping"],
                    reference_bf=(100.0,), progress=True)
    made = len(res.rows) + len(res.reference_rows) + sum(len(d.history) for d in res.tuned.values()) * \
        res.settings["tuning_cases"]
    last = re.findall(r"(\d+)/(\d+) \[", capsys.readouterr().err)[-1]
    assert int(last[0]) == int(last[1]) == made                     # the total was right and reached


def test_dims_map_the_unit_cube_onto_the_box():
    log, lin, off = Dim(1.0, 1e4), Dim(0.0, 2.0, log=False), Dim(0.1, 1e5, zero_below=1.0)
    assert log.value(0) == 1.0 and log.value(0.5) == pytest.approx(100.0) and log.value(1) == pytest.approx(1e4)
    assert lin.value(0.25) == 0.5 and lin.unit(0.5) == 0.25 and log.unit(1e6) == 1.0 and log.unit(0.0) == 0.0
    assert off.value(0.1) == 0.0 and off.value(off.unit(10.0)) == pytest.approx(10.0)
    assert own_values("fixed-damping", "speed-125Hz") == {"fixed_damping.bf": 900.0, "fixed_damping.kp2": 10.0}


def test_goal_line_reference_and_winner_rules():
    base = {"success": True, "first_contact_s": 0.1, "peak_bound_N": 11.0, "case": "c"}
    ref = [{**base, "peak_force_N": 10.5, "contact_losses": 0, "settling_time_s": 0.2},
           {**base, "peak_force_N": 30.0, "contact_losses": 0, "settling_time_s": 0.05},    # over the bound
           {**base, "peak_force_N": 10.0, "contact_losses": 1, "settling_time_s": 0.01}]    # a loss
    assert references(ref) == {"c": 0.2}
    fast = {**base, "contestant": "paper", "peak_force_N": 10.9, "contact_losses": 0, "settling_time_s": 0.1}
    slow = {**fast, "contestant": "fixed-damping", "settling_time_s": 0.11}
    assert goal_met(fast, 0.2) and not goal_met(slow, 0.2) and goal_met(slow, None)
    assert not goal_met({**fast, "peak_force_N": 11.5}, 0.2)
    for r in (fast, slow):
        r["goal"] = goal_met(r, 0.2)
    assert winners([slow, fast], ["fixed-damping", "paper"]) == {"c": "paper"}
    twin = {**fast, "contestant": "fixed-damping"}
    assert winners([fast, twin], ["fixed-damping", "paper"]) == {"c": "tie: fixed-damping+paper"}
    assert run_cost(fast) < run_cost(slow) < run_cost({**slow, "contact_losses": 2}) < run_cost({"success": False})


def test_outputs_and_the_json_summary(tiny, tmp_path):
    paths = write_all(tiny, tmp_path)
    text = paths["report"].read_text()
    assert "## sampled-1kHz" in text and "semidamp.sweeps.search.minimise" in text and "Cases no controller meets" in text
    with open(paths["cases"]) as fh:
        assert [r["case"] for r in csv.DictReader(fh)] == list(tiny.winners)
    if paths["results"].suffix == ".parquet":           # pandas and pyarrow installed (the sweep extra)
        import pandas as pd
        assert len(pd.read_parquet(paths["results"])) == len(tiny.rows)
    else:
        with open(paths["results"]) as fh:
            assert len(list(csv.DictReader(fh))) == len(tiny.rows)
    assert {p.name for p in paths["figures"]} == {"winners-sampled-1kHz.png", "winners-speed-125Hz.png"}
    s = summary(tiny)
    assert set(s["loops"]) == {"sampled-1kHz", "speed-125Hz"}
    for loop, d in s["loops"].items():
        per = d.pop("tie")["cases"] + sum(v["won"] for v in d.values())
        assert per == sum(v["cases"] for v in d.values()) / len(CONTESTANTS)
    json.dumps(s, default=str)


def test_the_cli_runs_a_reduced_grid_and_rejects_bad_input_in_one_line(tmp_path, capsys):
    from semidamp.cli import main
    assert main(["bench-control", "--loops", "speed-125Hz", "--budget", "1", "--quick", "--json",
                 "--workers", "1", "--out", str(tmp_path / "b")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out["loops"]) == ["speed-125Hz"] and (tmp_path / "b" / "report.md").is_file()
    assert main(["bench-control", "--loops", "nope", "--out", str(tmp_path / "c")]) == 2
    assert "--loops='nope'" in capsys.readouterr().err
    assert main(["bench-control", "--axis", "stiffness=-1", "--out", str(tmp_path / "c")]) == 2
    assert "--axis='stiffness=-1'" in capsys.readouterr().err
    assert main(["bench-control", "--axis", "mass=1", "--out", str(tmp_path / "c")]) == 2
