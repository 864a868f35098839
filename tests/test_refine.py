"""The tools behind refined metrics, each against an independent reference."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import find_peaks

import semidamp as sd
from semidamp.analysis.series import illinois, poly_eval, poly_root, prominent_peaks, shifted_offset

RUNS = {"continuous": ("paper-fig4", {}), "sampled": ("paper-fig4", {"controller.period": 5e-4}),
        "speed mode, lag": ("ur10-balloon-bf50", {"actuator.lag": 0.008})}


@pytest.fixture(scope="module", params=list(RUNS))
def run(request):
    name, overrides = RUNS[request.param]
    return sd.simulate(sd.load_scenario(name, overrides))


def test_series_and_node_values_equal_expm_to_rounding(run):
    rng = np.random.default_rng(1)
    u = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
    for seg in [s for s in run.segments if s.A is not None and len(s.t) > 3][:4]:
        j = np.unique(rng.integers(0, len(seg.t) - 1, 12))
        cx, cv = seg.series(j)
        xv = seg.at_fractions(u)
        for jj, row_x, row_v in zip(j, cx, cv):
            dt = seg.t[jj + 1] - seg.t[jj]
            ref = np.array([expm(seg.A * (f * dt)) @ seg.z[jj] for f in u])
            scale = np.abs(seg.z[:, :2]).max(axis=0)
            np.testing.assert_allclose(poly_eval(row_x[None], u[None])[0], ref[:, 0], rtol=0, atol=1e-14 * scale[0])
            np.testing.assert_allclose(poly_eval(row_v[None], u[None])[0], ref[:, 1], rtol=0, atol=1e-14 * scale[1])
            np.testing.assert_allclose(xv[0][:, jj], ref[:, 0], rtol=0, atol=1e-14 * scale[0])
            np.testing.assert_allclose(xv[1][:, jj], ref[:, 1], rtol=0, atol=1e-14 * scale[1])
        t = rng.uniform(seg.t0, seg.t1, 20)
        x, v, _ = seg.state(t)
        k = np.clip(np.searchsorted(seg.t, t, side="right") - 1, 0, len(seg.t) - 2)
        ref = np.array([expm(seg.A * (ti - seg.t[ki])) @ seg.z[ki] for ti, ki in zip(t, k)])
        np.testing.assert_allclose(x, ref[:, 0], rtol=0, atol=1e-14 * np.abs(seg.z[:, 0]).max())


def test_prominent_peaks_are_scipys_find_peaks():
    rng = np.random.default_rng(0)
    for _ in range(3000):
        n = int(rng.integers(1, 60))
        y = rng.integers(0, 6, n).astype(float) * rng.choice([1.0, 1e-10])
        thr = float(rng.choice([0.0, 0.5, 1.0, 2.0, 1e-10]))
        np.testing.assert_array_equal(prominent_peaks(y, thr), find_peaks(y, prominence=thr)[0])
    t = np.linspace(0, 1, 4001)
    y = 10 + np.exp(-5 * t) * np.sin(60 * t) + 1e-15 * rng.standard_normal(len(t))   # settles into noise
    for thr in (1e-9, 1e-3, 0.1):
        np.testing.assert_array_equal(prominent_peaks(y, thr), find_peaks(y, prominence=thr)[0])


def test_bracketed_roots():
    c = np.array([[-0.25, 0.0, 1.0], [1.0, -3.0, 0.0]])
    np.testing.assert_allclose(poly_root(c, np.zeros(2), np.ones(2)), [0.5, 1.0 / 3.0], rtol=0, atol=1e-15)
    tight = np.array([[-1.0, 0.0, 0.0, 1.0]])                           # u³ − 1, root at the end
    assert poly_root(tight, np.array([0.0]), np.array([1.0]))[0] == pytest.approx(1.0, abs=1e-15)
    r = illinois(np.cos, np.array([1.0, 4.0]), np.array([2.0, 5.0]), np.cos([1.0, 4.0]), np.cos([2.0, 5.0]))
    np.testing.assert_allclose(r, [np.pi / 2, 3 * np.pi / 2], rtol=0, atol=1e-14)


def test_shifted_offset_is_p_of_t0_plus_u_dt():
    offset = (3.0, -2.0, 0.5, 0.25)
    t0, dt = np.array([0.0, 1.5, -2.0]), np.array([1.0, 0.1, 3.0])
    q = shifted_offset(offset, t0, dt)
    for u in (0.0, 0.3, 1.0):
        np.testing.assert_allclose(poly_eval(q, np.full(3, u)), np.polyval(offset[::-1], t0 + u * dt), rtol=1e-14)


def test_refined_extrema_match_an_expm_oracle_at_a_kink():
    """Sampled control: F_e has a kink at every sample; the refined peak is the sampled
    value or the interior stationary point, found to rounding (checked on a fine expm grid)."""
    r = sd.simulate(sd.load_scenario("paper-fig5", {"controller.period": 5e-4}))
    m = sd.contact_metrics(r)
    seg = next(s for s in r.segments if s.contact)
    f_grid = seg.grid_outputs()["force"]
    inner = np.flatnonzero((f_grid[1:-1] > f_grid[:-2]) & (f_grid[1:-1] > f_grid[2:])) + 1
    p = inner[np.argmax(f_grid[inner])]                  # the highest grid peak after touch
    best = -np.inf
    for j in (p - 1, p):                                 # 2000 exact steps of expm(A h / 2000)
        step = expm(seg.A * ((seg.t[j + 1] - seg.t[j]) / 2000))
        z = seg.z[j].copy()
        for _ in range(2001):
            best = max(best, seg.ke * z[0] + seg.be * z[1])
            z = step @ z
    assert m["post_impact_peak_N"] == pytest.approx(best, rel=1e-12)
