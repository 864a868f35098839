"""semidamp.sweep and `semidamp sweep`: rows, determinism across executors, bad input."""

import math
import socket
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
import pytest

import semidamp as sd
from semidamp.cli import main
from semidamp.sweeps.table import COLUMNS

pytest.importorskip("numba")                          # the default backend, the batched kernel

SCN = "ur10-balloon-semiactive"
FIX = {"sim.duration": 0.8}
BOX = {"environment.stiffness": "log:1e3:3e4", "controller.lam": "0:4e4"}


def small_sweep(**kw):
    return sd.sweep(SCN, vary=BOX, samples=10, seed=3, overrides=FIX, **kw)


@pytest.fixture(scope="module")
def serial():
    return small_sweep()


def test_one_row_per_run_with_every_metric_and_the_verdict(serial):
    """A row is the scenario's own figures: exactly ``simulate`` + ``contact_metrics`` on the
    scalar backend, and to 1e-9 on the default (the batched kernel)."""
    scalar = small_sweep(backend="scalar")
    assert list(serial.columns) == list(scalar.columns) == list(BOX) + list(COLUMNS)
    assert len(serial) == len(scalar) == 10
    row, fast = scalar.iloc[4], serial.iloc[4]
    scn = sd.load_scenario(SCN, {**FIX, "environment.stiffness": row["environment.stiffness"],
                                 "controller.lam": row["controller.lam"]})
    res = sd.simulate(scn)
    m = sd.contact_metrics(res)
    for k, v in m.items():
        assert (v is None and math.isnan(row[k])) or row[k] == v, k
        assert (v is None and math.isnan(fast[k])) or fast[k] == pytest.approx(v, rel=1e-9, abs=0), k
    assert row["success"] == res.success and row["stable"] == sd.stability(scn)["stable"]
    assert fast["success"] == res.success and fast["stable"] == row["stable"]
    k = serial["environment.stiffness"]
    assert (k >= 1e3).all() and (k <= 3e4).all()


def test_the_seed_decides_the_points_not_the_chunking(serial):
    again = small_sweep(chunk_size=3)
    pd.testing.assert_frame_equal(serial, again)
    other = sd.sweep(SCN, vary=BOX, samples=10, seed=4, overrides=FIX)
    assert not np.array_equal(other["controller.lam"], serial["controller.lam"])


def test_process_pool_gives_the_same_rows(serial):
    with ProcessPoolExecutor(2) as pool:
        pooled = small_sweep(executor=pool, chunk_size=4)
    pd.testing.assert_frame_equal(serial, pooled)


def test_dask_threads_cluster_gives_the_same_rows(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        got = small_sweep(executor=client, chunk_size=3)
    pd.testing.assert_frame_equal(serial, got)


def test_dask_process_cluster_gives_the_same_rows(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        got = small_sweep(executor=client, chunk_size=5)
    pd.testing.assert_frame_equal(serial, got)


def test_grid_runs_every_combination():
    df = sd.sweep("paper-fig4", grid={"controller.period": "1e-4:5e-4:3", "environment.damping": [0, 20]},
                  overrides={"sim.duration": 1.1})
    assert len(df) == 6
    assert df["controller.period"].tolist() == pytest.approx([1e-4, 1e-4, 3e-4, 3e-4, 5e-4, 5e-4], rel=1e-15)
    assert df["environment.damping"].tolist() == [0, 20] * 3


def test_varying_plant_mass_keeps_controller_mass_following_it():
    df = sd.sweep("paper-fig4", grid={"plant.mass": [2.0]}, overrides={"sim.duration": 1.1}, backend="scalar")
    ref = sd.contact_metrics(sd.simulate(sd.load_scenario("paper-fig4", {"plant.mass": 2.0, "sim.duration": 1.1})))
    assert df["peak_force_N"][0] == ref["peak_force_N"]


def cli(capsys, *args):
    code = main(["sweep", *args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_cli_writes_the_table_and_a_plot(tmp_path, capsys, ext):
    out, png = tmp_path / f"s.{ext}", tmp_path / "s.png"
    code, stdout, _ = cli(capsys, SCN, "--vary", "environment.stiffness=log:1e3:3e4", "--vary",
                          "controller.lam=0:4e4", "--samples", "10", "--seed", "3", "--set", "sim.duration=0.8",
                          "--out", str(out), "--plot", str(png), "--metric", "settling_time_s")
    assert code == 0, stdout
    back = pd.read_csv(out) if ext == "csv" else pd.read_parquet(out)
    ref = small_sweep(backend="batch")                  # the command's default
    assert len(back) == 10
    np.testing.assert_array_equal(back["peak_force_N"], ref["peak_force_N"])
    assert png.stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, png.name])   # no temporary left


def test_cli_grid_heat_map(tmp_path, capsys):
    png = tmp_path / "g.png"
    code, _, _ = cli(capsys, "paper-fig4", "--grid", "controller.period=1e-4:4e-4:2", "--grid",
                     "environment.damping=0:40:2", "--set", "sim.duration=1.1", "--plot", str(png))
    assert code == 0 and png.stat().st_size > 1000


@pytest.fixture
def closed_port():
    """A loopback port held bound but not listening for the test: a connection to it is
    refused, and no other process (another test worker's Dask cluster) can take it."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        yield s.getsockname()[1]


@pytest.mark.parametrize("args, names", [
    (["--vary", "environment.stifness=0:1", "--samples", "3"], "environment.stifness"),
    (["--vary", "environment.damping=0-40", "--samples", "3"], "malformed range"),
    (["--vary", "environment.damping=40:0", "--samples", "3"], "empty range"),
    (["--grid", "environment.damping=0:40:0"], "empty grid"),
    (["--vary", "environment.damping=0:40", "--samples", "0"], "samples"),
    (["--vary", "environment.stiffness=-5:40", "--samples", "2"], "environment.stiffness"),
    (["--vary", "estimator.method=0:1", "--samples", "2"], "not a numeric key"),
    ([], "nothing to vary"),
    (["--vary", "environment.damping=0:40", "--samples", "2", "--scheduler", "tcp://127.0.0.1:{port}"],
     "cannot reach the scheduler"),
])
def test_cli_bad_input_is_one_line_and_exit_2_with_no_file(tmp_path, capsys, args, names, closed_port):
    out = tmp_path / "s.csv"
    args = [a.replace("{port}", str(closed_port)) for a in args]
    code, stdout, err = cli(capsys, SCN, *args, "--set", "sim.duration=0.5", "--out", str(out), "--quiet")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and names in err, err
    assert list(tmp_path.iterdir()) == []


def test_cli_rejects_an_unknown_format(tmp_path, capsys):
    code, _, err = cli(capsys, SCN, "--vary", "environment.damping=0:40", "--samples", "2",
                       "--out", str(tmp_path / "s.xlsx"))
    assert code == 2 and ".csv or .parquet" in err


def test_batch_backend_rows_match_the_scalar_rows():
    pytest.importorskip("numba")
    box = {"controller.period": "log:1e-4:1e-3", "environment.damping": "0:40"}
    kw = dict(vary=box, samples=12, seed=2, overrides={"sim.duration": 1.05})
    a = sd.sweep("paper-fig4", backend="batch", **kw)
    b = sd.sweep("paper-fig4", backend="scalar", **kw)
    for col in b.columns:
        if b[col].dtype == float:
            np.testing.assert_allclose(a[col], b[col], rtol=1e-9, atol=0, equal_nan=True, err_msg=col)
        else:
            assert (a[col] == b[col]).all(), col


@pytest.mark.parametrize("name, vary", [
    ("paper-fig4", {"environment.stiffness": "log:1e3:3e5", "plant.mass": "0.5:20", "sim.max_events": "100:5000",
                    "controller.lam": "log:1e2:1e7"}),
    ("ur10-plate-semiactive", {"environment.damping": "0:40", "actuator.delay": "0:4", "plant.mass": "5:50"}),
])
def test_the_point_builder_equals_building_each_point_from_its_tables(name, vary):
    """A sweep builds its points by replacing the varied sections of one validated base
    (``point_builder``); each equals ``scenario_from_dict`` of the changed tables: integer
    keys, a plant mass the controller's follows (paper-fig4) or not (the UR10's own
    admittance mass), and a point outside the valid values fails with the same message."""
    from semidamp.params import ParameterError
    from semidamp.scenarios import scenario_from_dict
    from semidamp.sweeps.run import point_builder, prepare
    from semidamp.sweeps.space import is_integer_key
    data, follows, keys, points = prepare(name, vary=vary, samples=40, seed=3)
    assert follows == (name == "paper-fig4")
    build = point_builder(data, follows, keys)

    def tables(values):
        d = {s: dict(t) for s, t in data.items()}
        for key, value in zip(keys, values):
            section, _, field = key.partition(".")
            d[section][field] = int(value) if is_integer_key(key) else float(value)
        if follows:
            d["controller"]["mass"] = None
        return d
    for values in points:
        got = build(values)
        assert got == scenario_from_dict(tables(values))
        assert (got.controller.mass == got.plant.mass) == follows
    bad = np.array(points[0], dtype=float)
    for key in keys:                                  # invalid in two sections: the same one is named
        if not is_integer_key(key):
            bad[keys.index(key)] = -1.0
    with pytest.raises(ParameterError) as want:
        scenario_from_dict(tables(bad))
    with pytest.raises(ParameterError) as got:
        build(bad)
    assert str(got.value) == str(want.value) and "plant.mass" in str(got.value)


def test_an_unknown_backend_or_the_kernel_without_numba_is_a_clear_error(monkeypatch):
    """``backend`` is checked before anything runs: an unknown name, and the default
    ``"batch"`` where numba is not installed, each raise one ParameterError naming it and
    the way out; ``backend="scalar"`` still runs."""
    import importlib.util

    from semidamp.params import ParameterError
    with pytest.raises(ParameterError, match=r"^backend='fast': must be 'batch' or 'scalar'$"):
        small_sweep(backend="fast")
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "numba" else real(name, *a))
    with pytest.raises(ParameterError, match=r"needs numba: pip install 'semidamp\[sweep\]'.*backend='scalar'"):
        small_sweep()
    with pytest.raises(ParameterError, match="needs numba"):
        sd.tune(SCN, uncertain={"environment.stiffness": "log:1e3:3e4"}, free={"controller.bf": "0:100"}, budget=1)
    assert len(sd.sweep(SCN, vary=BOX, samples=2, seed=3, overrides=FIX, backend="scalar")) == 2


def test_the_plot_follows_the_ranges_and_a_wide_metric_gets_a_log_colour_scale():
    """A sweep records which keys were drawn or spaced on a log scale and which linearly;
    the plot's axes follow that (a uniform b_e over 0:40 stays linear however many decades
    its draws span) and its colours go logarithmic when the metric spans more than two
    decades (a diverging run's peak beside converging ones)."""
    from matplotlib.colors import LogNorm

    from semidamp.sweeps.plot import axis_scales, colour_norm
    df = small_sweep()
    assert df.attrs["log_axes"] == ["environment.stiffness"] and df.attrs["linear_axes"] == ["controller.lam"]
    assert axis_scales(df, list(BOX)) == [True, False]
    df.loc[0, "controller.lam"] = 1e-3                    # draws spanning decades: still the linear range
    assert axis_scales(df, list(BOX)) == [True, False]
    df.attrs.clear()                                      # a table without the record: the values decide
    assert axis_scales(df, list(BOX)) == [True, True]
    grid = sd.sweep("paper-fig4", grid={"controller.period": "log:1e-4:1e-3:2", "environment.damping": "0,20"},
                    overrides={"sim.duration": 1.05})
    assert grid.attrs["log_axes"] == ["controller.period"] and grid.attrs["linear_axes"] == []
    norm = colour_norm(np.array([20.0, np.nan, 35.0, 1.5e6]))
    assert isinstance(norm, LogNorm) and (norm.vmin, norm.vmax) == (20.0, 1.5e6)
    assert colour_norm(np.array([0.1, 0.9, np.nan])) is None
    assert colour_norm(np.array([0.0, 1e6])) is None      # a zero has no log
