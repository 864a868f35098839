"""Simulator tests: analytic oracles, the ZOH discretisation, grazes, and solve_ivp."""

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

import semidamp as sd
from reference.ivp import reference_run
from semidamp.sim.events import find_first_crossing
from semidamp.control.base import SURFACE


def test_free_motion_reaches_surface_at_t1_with_2mps(paper_runs):
    """Matched initial conditions: x = x_d = t² − 1 exactly, so contact at t = 1 s, ẋ = 2 m/s."""
    for r in paper_runs.values():
        first = r.contact_events[0]
        assert first.kind == "contact"
        assert first.t == pytest.approx(1.0, abs=1e-12)
        assert first.xdot == pytest.approx(2.0, rel=1e-12)
        assert abs(first.residual) <= 1e-12
        free = r.segments[0]
        t = free.t
        np.testing.assert_allclose(free.z[:, 0], t ** 2 - 1, atol=1e-12)
        np.testing.assert_allclose(free.z[:, 1], 2 * t, atol=1e-11)


def test_every_located_surface_event_is_on_the_surface():
    r = sd.simulate(sd.load_scenario("paper-fig4", {"environment.damping": 0.0}))  # bounces
    assert len(r.contact_events) > 5
    for e in r.contact_events:
        assert abs(e.residual) <= 1e-12 and e.x == 0.0


def test_force_at_first_touch_is_be_times_v(paper_runs):
    for r in paper_runs.values():
        seg = next(s for s in r.segments if s.contact)
        f0 = seg.sample(seg.t0)["force"][0]
        assert f0 == pytest.approx(20.0 * 2.0, rel=1e-12)     # b_e · v


def test_linear_contact_mode_matches_closed_form(paper_runs):
    """fig. 5 in contact: M ẍ + c ẋ + K x = (1+k_p2) F_d from the located touch (x = 0)."""
    r = paper_runs["paper-fig5"]
    M, ke, be, kp2, bf, fd = 1.0, 1e4, 20.0, 100.0, 900.0, 10.0
    c, K = (1 + kp2) * be + bf, (1 + kp2) * ke
    r1, r2 = np.roots([M, c, K])
    xfd = fd / ke
    touch = r.contact_events[0]
    # x = x_fd + A e^{r1 τ} + B e^{r2 τ}, τ = t − t_touch
    A, B = np.linalg.solve([[1, 1], [r1, r2]], [-xfd, touch.xdot])
    seg = next(s for s in r.segments if s.contact)
    tau = np.linspace(0, 0.05, 400)
    got = seg.sample(touch.t + tau)
    want_x = xfd + A * np.exp(r1 * tau) + B * np.exp(r2 * tau)
    want_v = A * r1 * np.exp(r1 * tau) + B * r2 * np.exp(r2 * tau)
    np.testing.assert_allclose(got["x"], want_x, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(got["xdot"], want_v, rtol=1e-9, atol=1e-12)
    # and the grid values in the result arrays are the same solution
    sel = (r.t > touch.t) & (r.t < 1.05)
    tt = r.t[sel] - touch.t
    np.testing.assert_allclose(r.x[sel], xfd + A * np.exp(r1 * tt) + B * np.exp(r2 * tt), rtol=1e-10, atol=1e-15)


@pytest.mark.parametrize("region", ["contact", "free"])
def test_sampled_period_equals_zoh_discretisation(region):
    """Between events one period is exactly the ZOH discretisation (cont2discrete)."""
    scn = sd.load_scenario("paper-fig4", {"controller.period": 5e-4})
    r = sd.simulate(scn)
    M, ke, be = 1.0, 1e4, 20.0
    k, b = (ke, be) if region == "contact" else (0.0, 0.0)
    A = np.array([[0.0, 1.0], [-k / M, -b / M]])
    Bm = np.array([[0.0], [1.0 / M]])
    Ad, Bd, *_ = cont2discrete((A, Bm, np.eye(2), np.zeros((2, 1))), 5e-4, method="zoh")
    seg = next(s for s in r.segments if s.contact == (region == "contact") and len(s.t) > 50)
    T = 5e-4
    samples = [i for i, t in enumerate(seg.t) if abs(t / T - round(t / T)) < 1e-9]
    checked = 0
    for i, j in zip(samples[:-1], samples[1:]):
        if j != i + 1 or abs(seg.t[j] - seg.t[i] - T) > 1e-12:
            continue
        s0, u = seg.z[i, :2], seg.z[i, 2]
        pred = Ad @ s0 + Bd[:, 0] * u
        scale = np.abs(Ad) @ np.abs(s0) + np.abs(Bd[:, 0] * u)
        np.testing.assert_array_less(np.abs(seg.z[j, :2] - pred), 1e-12 * scale + 1e-300)
        checked += 1
    assert checked > 40


def test_graze_shorter_than_any_fixed_step_is_found():
    """x_d peaks 1 nm above the surface between two 12.3 ms grid points; the contact
    (a 31 µs touch on a 1e10 N/m surface) is still located, in and out."""
    eps = 1e-9
    scn = sd.load_scenario("paper-fig4", {
        "trajectory.kind": "polynomial", "trajectory.coefficients": [-0.25 + eps, 1.0, -1.0],
        "initial.position": -0.25 + eps, "initial.velocity": 1.0,
        "controller.kp1": 1.0, "controller.kd": 2.0, "controller.kp2": 0.0, "controller.bf": 0.0,
        "controller.force_desired": 1e-12, "environment.stiffness": 1e10, "environment.damping": 0.0,
        "sim.output_step": 0.0123, "sim.duration": 0.6})
    r = sd.simulate(scn)
    ev = r.contact_events
    assert [e.kind for e in ev[:2]] == ["contact", "release"]
    t_in = 0.5 - math.sqrt(eps)
    assert ev[0].t == pytest.approx(t_in, abs=1e-9)
    duration = ev[1].t - ev[0].t
    assert 0 < duration < 1e-4 < scn.sim.output_step
    # a fixed-step sampling of the same motion never sees x > 0
    free = r.segments[0]
    assert (free.z[:-1, 0] < 0).all() and len(free.t) > 30
    grid = np.arange(0, 0.6, scn.sim.output_step)
    assert ((-0.25 + eps + grid - grid ** 2) < 0).all()
    m = sd.contact_metrics(r)
    assert m["max_penetration_m"] > 0 and m["contact_losses"] >= 1


def test_event_locator_finds_a_dip_between_grid_points():
    """Unit test of the locator: x(t) = 1e-12 − (t − 0.5)² has no positive grid value."""
    f = lambda t: (1e-12 - (t - 0.5) ** 2, -2 * (t - 0.5), -2.0)
    ts = np.array([0.0, 0.3, 0.7, 1.0])
    X, V, Acc = (np.array([f(t)[i] for t in ts]) for i in range(3))
    hit = find_first_crossing(ts, X, V, Acc, [SURFACE], [-1], f)
    assert hit is not None and hit[0] == pytest.approx(0.5 - 1e-6, abs=1e-12)


SCENARIOS = [("paper-fig4", {}), ("paper-fig5", {}), ("paper-fig8", {}),
             ("paper-fig4", {"environment.damping": 0.0, "sim.duration": 1.1}),
             ("paper-fig8", {"controller.bv_max": 300.0}),
             ("paper-fig4", {"environment.unilateral": True, "environment.damping": 200.0})]


@pytest.mark.parametrize("name, ov", SCENARIOS)
def test_cross_check_against_solve_ivp(name, ov):
    scn = sd.load_scenario(name, ov)
    r = sd.simulate(scn)
    m = sd.contact_metrics(r)
    ref = reference_run(scn)
    got_ev = [(e.t, e.kind) for e in r.contact_events]
    assert [k for _, k in got_ev] == [k for _, k in ref.events]
    np.testing.assert_allclose([t for t, _ in got_ev], [t for t, _ in ref.events], atol=1e-10)
    assert m["peak_force_N"] == pytest.approx(ref.peak_force(), rel=1e-9)
    settled = ref.settled_at()
    if settled is None or settled > scn.sim.duration - 1e-9:
        assert m["settled_at_s"] is None
    else:
        assert m["settled_at_s"] == pytest.approx(settled, abs=1e-9)


def test_start_on_the_surface_moving_away_is_not_a_contact():
    r = sd.simulate(sd.load_scenario("paper-fig4", {"initial.position": 0.0, "initial.velocity": -1.0}))
    assert not r.segments[0].contact and r.force[0] == 0.0
    m = sd.contact_metrics(r)
    assert m["first_contact_s"] == pytest.approx(1.0, abs=1e-9) and m["contact_losses"] == 0
    r = sd.simulate(sd.load_scenario("paper-fig4", {"initial.position": 0.0, "initial.velocity": 0.0,
                                                    "sim.duration": 0.2}))
    assert r.segments[0].contact                  # at rest on the surface: in contact (x >= 0)


def test_unstable_sampled_loop_fails_cleanly():
    r = sd.simulate(sd.load_scenario("paper-fig4", {"controller.period": 5e-3, "sim.duration": 5.0,
                                                       "sim.divergence_limit": 2.0}))
    assert not r.success and "diverged" in r.message
    m = sd.contact_metrics(r)       # metrics cover the part that ran
    assert m["first_contact_s"] is not None


def test_result_arrays_are_consistent(paper_runs):
    r = paper_runs["paper-fig8"]
    n = len(r.t)
    for a in (r.x, r.xdot, r.force, r.command, r.mode, r.in_contact, r.damping):
        assert len(a) == n
    assert np.all(np.diff(r.t) >= 0)
    assert r.success and r.message == "completed"
    assert np.all(r.force[~r.in_contact] == 0.0)
    assert r.damping.max() == pytest.approx(8.99e5 * 1e-3, rel=1e-9)     # b_v at first touch
