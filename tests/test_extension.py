"""Extension is one file: a controller defined here alone runs in all three loops, gets
metrics and a stability verdict that python-control confirms (issue 8).

The controller is a position-based admittance law with internal state: a reference
x_r driven by the force error, B_a ẋ_r = F_d − F, tracked by a PD on the plant,
F_c = F + k_p (x_r − x) − k_d ẋ. Nothing in ``semidamp.sim`` or ``semidamp.analysis``
knows about it.
"""

import control
import numpy as np
import pytest

import semidamp as sd
from semidamp.control import FREE, Command, Law, SpeedMode, StateBlock

FD, BA, KP, KD = 10.0, 300.0, 2000.0, 60.0


class AdmittancePD:
    """B_a ẋ_r = F_d − F (continuous, ``period`` 0) or x_r ← x_r + T (F_d − F)/B_a (each
    sample, ``period`` T); F_c = F + k_p (x_r − x) − k_d ẋ."""

    def __init__(self, x0, *, period=0.0, kp=KP, kd=KD, ba=BA, fd=FD):
        self.x0, self.period, self.kp, self.kd, self.ba, self.fd = x0, period, kp, kd, ba, fd
        self.reset()

    def reset(self):
        self.xr = self.x0

    def internal_state(self):
        return (self.xr,)

    def guards(self):
        return ()

    def law(self, signs=()):
        T = self.period
        if T == 0:
            st = StateBlock(A=((0.0,),), B=((0.0, 0.0, -1.0 / self.ba),), C=(self.kp,), e=(self.fd / self.ba,))
        else:
            st = StateBlock(A=((1.0,),), B=((0.0, 0.0, -T / self.ba),), C=(self.kp,), e=(T * self.fd / self.ba,),
                            period=T)
        return Law(offset=(0.0,), kx=-self.kp, kv=-self.kd, kF=1.0, mode=FREE, state=st)

    def step(self, t, m):
        u = m.force + self.kp * (self.xr - m.x) - self.kd * m.xdot
        self.xr += self.period * (self.fd - m.force) / self.ba
        return Command(u, FREE, 0.0)


def _scenario(base, **overrides):
    ov = {"estimator.method": "none", "initial.position": -0.01, "controller.force_desired": FD}
    ov.update(overrides)
    return sd.load_scenario(base, ov)


CASES = {
    "continuous": (lambda: _scenario("paper-fig4", **{"sim.duration": 1.5}), lambda s: AdmittancePD(-0.01)),
    "sampled": (lambda: _scenario("paper-fig4", **{"sim.duration": 1.5, "controller.period": 1e-3}),
                lambda s: AdmittancePD(-0.01, period=1e-3)),
    "speed": (lambda: _scenario("ur10-balloon-bf500", **{"sim.duration": 6.0}),
              lambda s: AdmittancePD(-0.01, period=s.controller.period, kp=1000.0, kd=150.0, ba=1000.0)),
}


def _python_control_poles(scn, ctrl, contact):
    """Closed-loop poles built independently with python-control's ss, c2d, feedback."""
    e, T = scn.environment, scn.controller.period
    ke, be = (e.stiffness, e.damping) if contact else (0.0, 0.0)
    Cy = np.array([[1.0, 0.0], [0.0, 1.0], [ke, be]])
    st = ctrl.law().state
    Ak, Bk, Ck, _ = st.matrices()
    D = np.array([[-ctrl.kp, -ctrl.kd, 1.0]])
    if scn.actuator.mode == "velocity":
        tau = scn.actuator.lag
        assert tau == 0.0
        # x_{k+1} = x_k + T v_r,k, v_{k+1} = v_r,k (the velocity jumps to the reference)
        plant = control.ss(np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[T], [1.0]]), Cy, np.zeros((3, 1)), T)
        inner = control.ss(Ak, Bk, Ck, D - np.array([[0.0, 0.0, 1.0]]), T)          # F_c − F
        g = T / scn.controller.mass
        integ = control.ss([[1.0]], [[g]], [[1.0]], [[g]], T)                       # v_cmd
        K = control.series(inner, integ)
    else:
        M = scn.plant.mass
        plant = control.ss(np.array([[0.0, 1.0], [-ke / M, -be / M]]), np.array([[0.0], [1.0 / M]]), Cy,
                           np.zeros((3, 1)))
        if T > 0:
            plant = control.c2d(plant, T, method="zoh")
        K = control.ss(Ak, Bk, Ck, D, T) if T > 0 else control.ss(Ak, Bk, Ck, D)
    return np.sort_complex(control.poles(control.feedback(plant, K, sign=1)))


@pytest.mark.parametrize("case", list(CASES))
def test_new_controller_runs_gets_metrics_and_a_confirmed_stability_verdict(case):
    make_scn, make_ctrl = CASES[case]
    scn = make_scn()
    ctrl = make_ctrl(scn)
    if case == "speed":
        ctrl = SpeedMode(ctrl, scn.controller.mass, scn.controller.period)
    st = sd.stability(scn, controller=ctrl)
    inner = ctrl.inner if case == "speed" else ctrl
    discrete = scn.controller.period > 0
    for mode in st["modes"]:
        ours = np.sort_complex(np.array([complex(*z) for z in mode["eigenvalues"]]))
        ref = _python_control_poles(scn, inner, mode["mode"] == "contact")
        np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-12)
        ref_margin = 1.0 - np.max(np.abs(ref)) if discrete else -np.max(ref.real)
        if abs(ref_margin) > 1e-9:
            assert mode["stable"] is bool(ref_margin > 0)
    contact = [m for m in st["modes"] if m["mode"] == "contact"]
    assert contact and all(m["stable"] for m in contact)
    # free motion: the reference integrator (x_r ramps at F_d/B_a) is marginal, the rest stable
    free = [m for m in st["modes"] if m["mode"] == "free"][0]
    assert free["margin"] == pytest.approx(0.0, abs=1e-12) and st["stable"] is False
    res = sd.simulate(scn, controller=ctrl)
    assert res.success, res.message
    m = sd.contact_metrics(res)
    assert m["first_contact_s"] is not None and m["contact_losses"] == 0
    # stable, so the admittance brings the force to F_d
    assert m["settling_time_s"] is not None
    assert m["final_force_N"] == pytest.approx(FD, rel=0.02)
    assert m["energy_J"] > 0


def test_unstable_gains_are_predicted_and_seen():
    scn = _scenario("paper-fig4", **{"sim.duration": 1.0, "controller.period": 1e-3})
    ctrl = AdmittancePD(-0.01, period=1e-3, kd=2500.0)             # T·k_d/M = 2.5 > 2: the PD diverges
    st = sd.stability(scn, controller=ctrl)
    assert st["spectral_radius"] > 1
    assert not any(m["stable"] for m in st["modes"] if m["mode"] == "contact")
    res = sd.simulate(scn, controller=ctrl)
    assert not res.success and "diverged" in res.message


def test_continuous_internal_state_matches_a_fine_sampled_run():
    """The continuous loop integrates x_r from the description; a sampled run of the
    controller's own step() at T = 1e-5 s converges to it (Euler, O(T))."""
    scn = _scenario("paper-fig4", **{"sim.duration": 0.6})
    rc = sd.simulate(scn, controller=AdmittancePD(-0.01))
    rs = sd.simulate(_scenario("paper-fig4", **{"sim.duration": 0.6, "controller.period": 1e-5}),
                     controller=AdmittancePD(-0.01, period=1e-5))
    t = np.linspace(0.05, 0.6, 12)
    np.testing.assert_allclose(rc.sample(t)["x"], rs.sample(t)["x"], rtol=0, atol=2e-6)
    np.testing.assert_allclose(rc.sample(t)["force"], rs.sample(t)["force"], rtol=0, atol=0.02)
    np.testing.assert_allclose(rc.sample(t)["command"], rs.sample(t)["command"], rtol=0, atol=0.05)
    # the energy integral reads the same command (with its C ξ part)
    e_c, e_s = sd.contact_metrics(rc)["energy_J"], sd.contact_metrics(rs)["energy_J"]
    assert e_c == pytest.approx(e_s, rel=1e-3)


class _StepOnly:
    """A controller that only steps (no description of its law)."""

    def reset(self):
        pass

    def step(self, t, m):
        return Command(10.0 - m.force, FREE, 0.0)


def test_a_controller_without_a_description_runs_sampled_and_says_what_it_cannot_do():
    ctrl = _StepOnly()
    res = sd.simulate(_scenario("paper-fig4", **{"sim.duration": 0.3, "controller.period": 1e-3}), controller=ctrl)
    assert res.success and len(res.t) > 300
    with pytest.raises(TypeError, match="does not describe its law"):
        sd.simulate(_scenario("paper-fig4", **{"sim.duration": 0.3}), controller=ctrl)
    with pytest.raises(TypeError, match="its stability cannot be analysed"):
        sd.stability(_scenario("paper-fig4", **{"controller.period": 1e-3}), controller=ctrl)


def test_speed_mode_rejects_bad_settings_by_name():
    for kwargs, key in (({"mass": 0.0, "period": 0.01}, "mass"), ({"mass": 1.0, "period": -1.0}, "period"),
                        ({"mass": 1.0, "period": 0.01, "max_speed": 0.0}, "max_speed")):
        with pytest.raises(ValueError, match=key):
            SpeedMode(_StepOnly(), **kwargs)


class _ConstantDamping:
    """F_c = F_d + k_p2 (F_d − F) − (b_f + b_0) ẋ with a constant b_0 (no guards)."""

    def __init__(self, b0):
        from semidamp.control import ForceController
        self.inner, self.b0 = ForceController(FD, 100.0, 1.0), b0

    def reset(self):
        pass

    def guards(self):
        return ()

    def law(self, signs=()):
        return self.inner.law()._replace(bv0=self.b0)

    def step(self, t, m):
        return Command(self.law().evaluate(t, m.x, m.xdot, m.force), FREE, self.b0)


@pytest.mark.parametrize("b0, stable", [(-2e4, False), (50.0, True)])
def test_a_constant_damping_is_analysed_at_its_value(b0, stable):
    scn = _scenario("paper-fig4", **{"sim.duration": 1.0})
    st = sd.stability(scn, controller=_ConstantDamping(b0))
    contact = [m for m in st["modes"] if m["mode"] == "contact"]
    assert [m["b_v"] for m in contact] == [b0]
    e, M = scn.environment, scn.plant.mass
    # M s² + (101 b_e + b_f + b_0) s + 101 k_e = 0
    roots = np.roots([M, 101 * e.damping + 1.0 + b0, 101 * e.stiffness])
    assert contact[0]["stable"] is bool(np.max(roots.real) < 0) is stable
