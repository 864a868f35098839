"""Stability analysis: python-control oracle, analytic limits, simulation agreement."""

import json
import math

import control
import numpy as np
import pytest

import semidamp as sd
from semidamp.analysis.stability import mode_matrices
from semidamp.cli import main


@pytest.mark.parametrize("T", [2e-4, 5e-4, 1e-3, 3e-3])
@pytest.mark.parametrize("contact", [False, True])
def test_sampled_force_mode_matches_python_control_c2d(T, contact):
    scn = sd.load_scenario("paper-fig8", {"controller.period": T})
    c, e, p = scn.controller, scn.environment, scn.plant
    ke, be = (e.stiffness, e.damping) if contact else (0.0, 0.0)
    A = np.array([[0.0, 1.0], [-ke / p.mass, -(p.friction + be) / p.mass]])
    B = np.array([[0.0], [1.0 / p.mass]])
    bv = 300.0 if contact else 0.0
    K = np.array([[-c.kp2 * ke, -c.kp2 * be - c.bf - bv]]) if contact else np.array([[-c.kp1, -c.kd]])
    sysd = control.c2d(control.ss(A, B, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    ref = np.sort_complex(np.linalg.eigvals(sysd.A + sysd.B @ K))
    kind, Phi = mode_matrices(scn, contact, bv)
    assert kind == "discrete"
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Phi)), ref, rtol=1e-10, atol=1e-12)


def test_continuous_modes_are_eigenvalues_of_the_closed_loop():
    st = sd.stability(sd.load_scenario("paper-fig5"))
    assert st["kind"] == "continuous" and st["stable"] and st["spectral_radius"] is None
    contact = [m for m in st["modes"] if m["mode"] == "contact"][0]
    # M s² + ((1+k_p2) b_e + b_f) s + (1+k_p2) k_e = 0
    roots = np.sort(np.roots([1.0, 101 * 20 + 900, 101 * 1e4]).real)
    np.testing.assert_allclose(np.sort([z[0] for z in contact["eigenvalues"]]), roots, rtol=1e-10)


@pytest.mark.parametrize("ratio, stable", [(1.9, True), (2.1, False)])
def test_speed_mode_damping_limit(ratio, stable):
    """τ = 0, no delay, negligible stiffness: stable only if T·(total damping)/M < 2."""
    scn = sd.load_scenario("ur10-balloon-bf500", {"environment.stiffness": 1e-6, "environment.damping": 0.0})
    T, M = scn.controller.period, scn.controller.mass
    bf = ratio * M / T
    scn = sd.load_scenario("ur10-balloon-bf500", {"environment.stiffness": 1e-6, "environment.damping": 0.0,
                                                  "controller.bf": bf})
    contact = [m for m in sd.stability(scn)["modes"] if m["mode"] == "contact"][0]
    assert contact["stable"] is stable
    # the velocity recursion's own eigenvalue is 1 − T·B/M
    eig = np.array([complex(*z) for z in contact["eigenvalues"]])
    assert np.min(np.abs(eig - (1 - ratio))) < 1e-6


def test_section_5_1_gains_unstable_at_1_khz():
    assert sd.stability(sd.load_scenario("paper-fig4", {"controller.period": 1e-3}))["stable"] is False
    assert sd.stability(sd.load_scenario("paper-fig4", {"controller.period": 5e-4}))["stable"] is True


@pytest.mark.parametrize("T", [2e-4, 5e-4, 8e-4, 1.2e-3, 2e-3])
@pytest.mark.parametrize("ke", [5e3, 1e4, 2e4])
def test_prediction_agrees_with_simulation(T, ke):
    scn = sd.load_scenario("paper-fig4", {"controller.period": T, "environment.stiffness": ke,
                                          "sim.duration": 2.0})
    st = sd.stability(scn)
    if abs(st["spectral_radius"] - 1.0) < 0.02:
        pytest.skip("too close to the boundary to decide in 1 s of contact")
    r = sd.simulate(scn)
    m = sd.contact_metrics(r)
    settled = r.success and m["settling_time_s"] is not None and m["contact_losses"] == 0
    assert settled is st["stable"], (st["spectral_radius"], m["settling_time_s"], m["contact_losses"])


def test_paper_conditions_reported_with_both_sides():
    pc = sd.stability(sd.load_scenario("paper-fig8"))["paper_conditions"]
    names = {c["condition"] for c in pc}
    assert {"eq. (12)", "eq. (14)", "eq. (42)"} <= names
    assert {c["at"] for c in pc} == {"x = 0", "x = x_fd"}
    eq12 = [c for c in pc if c["condition"] == "eq. (12)" and c["at"] == "x = 0"][0]
    assert eq12["lhs"] == pytest.approx(1 + 1 + 899 - 2) and eq12["holds"]
    assert all("mixes units" in c["note"] for c in pc)


def test_bad_input_gives_clear_errors(capsys):
    with pytest.raises(sd.ParameterError, match="controller.period=-1.0"):
        sd.stability(sd.load_scenario("paper-fig4", {"controller.period": -1.0}))
    code = main(["stability", "paper-fig4", "--set", "controller.kp9=1"])
    err = capsys.readouterr().err
    assert code == 2 and "controller.kp9=1: unknown configuration key" in err and len(err.strip().splitlines()) == 1


def test_stable_intervals_and_ranges():
    from semidamp.analysis.stability import largest_stable_period, stable_intervals, stable_ke_range
    s = sd.load_scenario("ur10-balloon-bf500")
    iv = stable_intervals(s, "bf", [0.0, 100.0, 1000.0, 3000.0])
    assert len(iv) == 1 and iv[0][0] == 0.0
    # speed-mode limit with τ = 0: T·((1 + k_p2) b_e + b_f)/M < 2 bounds b_f from above
    T, M, be, kp2 = 0.01, 10.0, 1.0, 10.0
    assert iv[0][1] < 2 * M / T - (1 + kp2) * be + 1e-6
    assert stable_ke_range(sd.load_scenario("ur10-plate-bf1800")) == []     # T·B/M = 2.13 > 2
    assert stable_intervals(s, "bf", [1e4, 2e4]) == []                      # empty interval
    assert math.isinf(stable_intervals(sd.load_scenario("paper-fig5"), "kp2", [0.0, 1e3, 1e6])[0][1])
    t = largest_stable_period(sd.load_scenario("paper-fig4"))
    assert sd.stability(sd.load_scenario("paper-fig4", {"controller.period": 0.99 * t}))["stable"]
    assert not sd.stability(sd.load_scenario("paper-fig4", {"controller.period": 1.01 * t}))["stable"]


def test_stability_cli(capsys):
    code = main(["stability", "paper-fig4", "--set", "controller.period=1e-3", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["stable"] is False and data["spectral_radius"] > 1
    assert {"stable", "spectral_radius", "modes", "paper_conditions"} <= set(data)
    code = main(["stability", "nope"])
    assert code == 2 and "no such built-in scenario" in capsys.readouterr().err
    code = main(["simulate", "paper-fig4", "--json", "--set", "controller.period=1e-3", "--set", "sim.duration=1.01"])
    assert "predicted unstable" in capsys.readouterr().err


@pytest.mark.parametrize("name, overrides", [
    ("paper-fig4", {}), ("paper-fig5", {}), ("paper-fig8", {"controller.period": 1e-3}),
    ("ur10-plate-semiactive", {}), ("ur10-balloon-bf500-real", {}),
    ("ur10-plate-semiactive", {"environment.stiffness": 3e5, "environment.damping": 0.0}),
])
def test_the_verdict_is_the_summary_of_stability(name, overrides):
    """``stability_verdict`` (what sweeps and tuning read) gives ``stability``'s verdict,
    largest spectral radius and worst mode's margin, and each mode's eigenvalues are those
    of its own matrix (the modes' matrices go to LAPACK in one stacked call)."""
    from semidamp.analysis.stability import stability_verdict
    scn = sd.load_scenario(name, overrides)
    st = sd.stability(scn)
    assert stability_verdict(scn) == (st["stable"], st["spectral_radius"], min(m["margin"] for m in st["modes"]))
    for m in st["modes"]:
        _, Phi = mode_matrices(scn, m["mode"] == "contact", m["b_v"] or 0.0)
        own = np.linalg.eigvals(Phi)
        assert [[float(z.real), float(z.imag)] for z in own.astype(complex)] == m["eigenvalues"]


def test_the_contact_modes_built_as_one_stack_equal_each_mode_alone():
    """``stability`` builds the contact modes at every frozen b_v in one stacked pass
    (``speed_matrix``/``sampled_matrix`` with ``bv=``); each matrix of the stack equals the
    one ``mode_matrices`` builds alone, bit for bit, over every built-in scenario and random
    variants of k_e, b_e, λ, the robot's delay and lag, and the controller kind."""
    import importlib
    stab = importlib.import_module("semidamp.analysis.stability")
    rng = np.random.default_rng(7)
    kinds = ("paper", "fixed-damping", "admittance", "impedance-tracking", "slow-approach")
    checked = 0
    for name, _ in sd.list_scenarios():
        base = sd.load_scenario(name)
        for r in range(6):
            over = {} if r == 0 else {"environment__stiffness": float(10 ** rng.uniform(2, 6)),
                                      "environment__damping": float(rng.uniform(0, 50)),
                                      "controller__lam": float(10 ** rng.uniform(3, 7)),
                                      "controller__kind": kinds[r % len(kinds)]}
            if r % 2 and base.actuator.mode == "velocity":
                over.update(actuator__delay=int(rng.integers(1, 4)), actuator__lag=float(rng.uniform(0, 0.05)))
            scn = stab._with(base, **over)
            loop = stab._Loop(scn)
            lo, hi = loop.bv_range
            bvs = np.linspace(lo, hi, stab.BV_POINTS) if hi > lo else np.array([lo])
            _, stack = stab._matrix(scn, True, bvs, loop)
            assert stack.shape[0] == len(bvs)
            for bv, m in zip(bvs, stack):
                _, alone = mode_matrices(scn, True, float(bv))
                assert alone.shape == m.shape and np.array_equal(alone, m), (name, over, bv)
                checked += 1
    assert checked > 700            # 764 matrices with this seed
