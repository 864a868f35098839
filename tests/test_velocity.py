"""The UR10 speed-mode loop: closed forms, actuator effects, scenarios, bad settings."""


import numpy as np
import pytest
from scipy.linalg import expm

import semidamp as sd
from semidamp.params import ParameterError
from semidamp.sim.velocity import _ACCEL, _CONST, _lag, closed_form, velocity_pieces

T, A_CMD = 0.01, 0.5


def ramp(**ov):
    """Free motion far from the surface with k_p1 = k_d = 0: F_c = M ẍ_d = M a, so
    v_cmd,k = v0 + k T a."""
    base = {"trajectory.kind": "polynomial", "trajectory.coefficients": [-10.0, 0.0, A_CMD / 2],
            "initial.position": -10.0, "initial.velocity": 0.0, "controller.kp1": 0.0, "controller.kd": 0.0,
            "sim.duration": 0.5, "estimator.method": "none"}
    base.update(ov)
    return sd.simulate(sd.load_scenario("ur10-balloon-bf500", base))


def samples(r):
    k = np.round(r.t / T)
    sel = np.isclose(r.t, k * T, atol=1e-12) & (r.t < r.t[-1] - 1e-12)   # samples, not the end point
    t, idx = np.unique(r.t[sel], return_index=True)
    return t, r.x[sel][idx], r.xdot[sel][idx]


def test_piece_closed_forms_equal_the_matrix_exponential():
    z = np.array([[0.1, 0.5, -0.3]])
    for kind, A in (("const", _CONST), ("accel", _ACCEL), ("lag", _lag(0.02))):
        for dt in (1e-4, 3e-3, 0.01):
            np.testing.assert_allclose(closed_form(kind, 0.02)(z, dt)[0], expm(A * dt) @ z[0], rtol=1e-13, atol=1e-15)


def test_velocity_pieces_split_at_the_acceleration_limit():
    p = velocity_pieces(0.0, 0.1, 0.0, 1.0, 0.5)
    assert [k for k, *_ in p] == ["accel", "const"] and p[0][3] == pytest.approx(0.1)
    p = velocity_pieces(0.0, 0.1, 0.02, 1.0, 0.5)          # saturated until |v_r − v| = a τ
    assert [k for k, *_ in p] == ["accel", "lag"] and p[0][3] == pytest.approx(0.08)
    assert sum(d for *_, d in p) == pytest.approx(0.5)


def test_ideal_speed_mode_follows_the_admittance_law():
    r = ramp()
    t, x, v = samples(r)
    k = np.arange(len(t))
    # the output holds the right limit: the velocity jumps to v_ref,k = (k + 1) T a at t_k
    np.testing.assert_allclose(v, A_CMD * T * (k + 1), rtol=1e-12, atol=1e-15)
    # x_{k+1} = x_k + T v_ref,k: closed form −10 + T² a k(k+1)/2
    np.testing.assert_allclose(x, -10.0 + T * T * A_CMD * k * (k + 1) / 2, rtol=1e-12)


def test_contact_loop_matches_its_discrete_closed_form():
    """Ideal sensor and actuator in contact: the sampled admittance loop is the linear
    recursion z_{k+1} = Φ z_k + γ in z = (x_k, v_{k−1}); compare with Φᵏ."""
    scn = sd.load_scenario("ur10-balloon-bf500", {"estimator.method": "none", "sim.duration": 2.0})
    r = sd.simulate(scn)
    c, e = scn.controller, scn.environment
    M, kp2, bf, fd, ke, be = c.mass, c.kp2, c.bf, c.force_desired, e.stiffness, e.damping
    # v_k = v_{k−1} + T/M [(1+kp2)(F_d − ke x_k − be v_{k−1}) − bf v_{k−1}];  x_{k+1} = x_k + T v_k
    a = T / M
    Phi = np.array([[1 - T * a * (1 + kp2) * ke, T * (1 - a * ((1 + kp2) * be + bf))],
                    [-a * (1 + kp2) * ke, 1 - a * ((1 + kp2) * be + bf)]])
    gam = np.array([T * a * (1 + kp2) * fd, a * (1 + kp2) * fd])
    t, x, v = samples(r)
    first = int(np.flatnonzero(x > 0)[1])                   # a sample well inside contact
    assert np.all(x[first:] > 0)
    # state (x_k, v_{k−1}); the output's velocity at sample k is the right limit v_k
    z0 = np.array([x[first], v[first - 1]])
    zstar = np.linalg.solve(np.eye(2) - Phi, gam)
    for n in range(0, 120, 7):
        pred = np.linalg.matrix_power(Phi, n) @ (z0 - zstar) + zstar
        np.testing.assert_allclose([x[first + n], v[first + n - 1]], pred, rtol=1e-9, atol=1e-12)


def test_lag_is_a_first_order_response():
    tau = 0.05
    r = ramp(**{"actuator.lag": tau})
    seg = r.segments[0]
    # inside one period the velocity relaxes exponentially to that period's reference
    k = 20
    t0 = k * T
    z0 = seg.z[np.argmin(np.abs(seg.t - t0))]
    tt = t0 + np.linspace(0, T, 11)
    v = seg.sample(tt)["xdot"]
    np.testing.assert_allclose(v, z0[2] + (z0[1] - z0[2]) * np.exp(-(tt - t0) / tau), rtol=1e-12)
    assert abs(v[-1] - z0[2]) < abs(z0[1] - z0[2])


def test_command_delay_in_periods():
    a, b = ramp(), ramp(**{"actuator.delay": 3})
    ta, _, va = samples(a)
    tb, _, vb = samples(b)
    np.testing.assert_allclose(vb[3:], va[:-3], rtol=1e-12, atol=1e-15)
    assert np.all(vb[:3] == 0.0)


def test_speed_saturation():
    r = ramp(**{"actuator.max_speed": 0.01})
    assert np.max(np.abs(r.xdot)) == pytest.approx(0.01, rel=1e-12)


def test_acceleration_limit():
    r = ramp(**{"trajectory.coefficients": [-10.0, 0.0, 5.0], "actuator.accel_limit": 2.0})
    t, _, v = samples(r)
    dv = np.diff(v) / T
    assert np.max(dv) <= 2.0 * (1 + 1e-12) and np.max(dv) == pytest.approx(2.0, rel=1e-9)


UR10 = [n for n, _ in sd.list_scenarios() if n.startswith("ur10")]


@pytest.mark.parametrize("name", UR10)
def test_ur10_scenarios_run(name):
    scn = sd.load_scenario(name)
    assert scn.actuator.mode == "velocity" and scn.controller.period == 0.01 and scn.controller.mass == 10.0
    assert (scn.controller.kp1, scn.controller.kd, scn.controller.kp2) == (1000.0, 10.0, 10.0)
    assert (scn.initial.position, scn.initial.velocity) == (-0.01, 0.03)
    assert (scn.estimator.k0, scn.estimator.b0, scn.estimator.delta1, scn.estimator.delta2) == (50.0, 0.0, 0.1, 0.5)
    assert scn.notes and "k_e" in scn.notes
    r = sd.simulate(scn)
    m = sd.contact_metrics(r)
    assert m["first_contact_s"] == pytest.approx(1 / 3, abs=0.011)
    if name.startswith("ur10-balloon") and not name.endswith("-real"):
        assert r.success and m["settling_time_s"] is not None    # the ideal balloon cases converge


@pytest.mark.parametrize("key, value, match", [
    ("actuator.mode", "torque", "actuator.mode='torque'"),
    ("actuator.lag", -0.1, "actuator.lag=-0.1"),
    ("actuator.lag", float("nan"), "actuator.lag=nan"),
    ("actuator.delay", -1, "actuator.delay=-1"),
    ("actuator.delay", 1.5, "actuator.delay=1.5"),
    ("actuator.accel_limit", 0.0, "actuator.accel_limit=0.0"),
    ("actuator.max_speed", -1.0, "actuator.max_speed=-1.0"),
    ("sensor.force_cutoff", 80.0, "sensor.force_cutoff=80.0: must be below the Nyquist"),
    ("sensor.force_dropout", 1.0, "sensor.force_dropout=1.0: must be < 1"),
    ("sensor.velocity_source", "guessed", "sensor.velocity_source='guessed'"),
    ("sensor.position_delay", -2, "sensor.position_delay=-2"),
    ("controller.period", 0.0, "actuator.mode='velocity': needs controller.period > 0"),
])
def test_bad_sensor_and_actuator_settings(key, value, match):
    with pytest.raises(ParameterError, match=match.replace("(", r"\(").replace(")", r"\)")):
        sd.load_scenario("ur10-balloon-bf500", {key: value})
