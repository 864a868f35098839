"""The batched kernel against the scalar simulator + contact_metrics, scenario by scenario.

A seeded random set of sampled force-loop scenarios around the paper's cases: every
period from 5e-5 to 2e-3 s (so stable, unstable and chattering loops), b_e down to 0
(bouncing), λ and b_v,max on and off, some runs that start in contact or stop at a
small ``sim.max_events``. ``make test`` checks the first ``BATCH_N`` (default 60);
``make batch-check`` runs all 1,000 (``BATCH_N=1000``).
"""

import math
import os

import numpy as np
import pytest

import semidamp as sd
from semidamp.analysis.metrics import METRIC_KEYS, RESOLUTION_KEYS

pytest.importorskip("numba")
from semidamp import batch  # noqa: E402

N = int(os.environ.get("BATCH_N", "60"))
#: Every figure agrees to this relative error.
REL = 1e-9


def random_scenarios(n: int, seed: int = 11):
    """n seeded scenarios of the sampled force loop (the kernel's shape)."""
    rng = np.random.default_rng(seed)
    out = [sd.load_scenario("paper-fig4", {"controller.period": 1e-3, "environment.damping": 0.0,
                                           "sim.max_events": 12}),          # bounces until max_events
           sd.load_scenario("paper-fig8", {"controller.period": 1.6125e-3, "environment.stiffness": 10491.66,
                                           "environment.damping": 6.7238, "controller.bf": 105.08,
                                           "controller.kp2": 82.128, "sim.duration": 1.2281})]  # diverges
    for _ in range(n - len(out)):
        base = rng.choice(["paper-fig4", "paper-fig5", "paper-fig8"])
        o = {"controller.period": float(np.exp(rng.uniform(np.log(5e-5), np.log(2e-3)))),
             "environment.stiffness": float(np.exp(rng.uniform(np.log(2e3), np.log(5e4)))),
             "environment.damping": float(rng.choice([0.0, rng.uniform(0, 40)])),
             "controller.bf": float(rng.uniform(0, 900)),
             "controller.kp2": float(rng.uniform(5, 150)),
             "sim.duration": float(rng.uniform(1.02, 1.3))}
        if base == "paper-fig8" and rng.random() < 0.5:
            o["controller.lam"] = float(np.exp(rng.uniform(np.log(1e4), np.log(2e6))))
            if rng.random() < 0.5:
                o["controller.bv_max"] = float(rng.uniform(20, 800))
        r = rng.random()
        if r < 0.1:                                   # starts in contact, at rest or moving
            o["initial.position"] = float(rng.uniform(0, 2e-3))
            o["initial.velocity"] = float(rng.uniform(-0.05, 0.05))
            o["trajectory.kind"] = "constant_velocity"
            o["trajectory.start"] = 0.0
            o["trajectory.velocity"] = 0.0
        elif r < 0.2:
            o["sim.max_events"] = int(rng.integers(3, 40))
        out.append(sd.load_scenario(base, o))
    return out


def _close(key, got, ref) -> bool:
    if ref is None or got is None or isinstance(ref, bool):
        return got == ref
    return math.isclose(got, ref, rel_tol=REL, abs_tol=0.0)


@pytest.fixture(scope="module")
def compared():
    scns = random_scenarios(N)
    got = batch.run(scns, fallback=False)
    rows = []
    for scn, (m, ok, msg, path) in zip(scns, got):
        res = sd.simulate(scn)
        rows.append((scn, m, ok, msg, path, sd.contact_metrics(res), res.success, res.message))
    return rows


def test_the_set_has_every_kind_of_run(compared):
    kinds = {"unstable": 0, "diverged": 0, "bouncing": 0, "max events": 0}
    for scn, *_, ref, success, message in compared:
        kinds["unstable"] += not sd.stability(scn)["stable"]
        kinds["diverged"] += message.startswith("diverged")
        kinds["max events"] += "max_events" in message
        kinds["bouncing"] += (ref["contact_losses"] or 0) > 0 and success
    assert all(kinds.values()), kinds


def test_every_metric_equals_the_scalar_path(compared):
    bad = []
    for scn, m, ok, msg, path, ref, success, message in compared:
        assert path == "batch"
        assert (ok, msg) == (success, message), scn
        for k in METRIC_KEYS + RESOLUTION_KEYS:
            if not _close(k, m[k], ref[k]):
                bad.append((scn.name, k, m[k], ref[k]))
    assert not bad, bad[:10]


@pytest.mark.parametrize("base, overrides, why", [
    ("ur10-balloon-semiactive-real", {"sim.duration": 0.5, "sensor.position_dropout": 0.1},
     "speed mode with this sensor model: sensor.position_dropout"),
    ("paper-fig4", {"controller.kind": "admittance"}, "baseline"),
    ("paper-fig4", {"controller.surface": "unknown"}, "detects"),
    ("paper-fig4", {"controller.surface": 0.002}, "believes elsewhere"),
])
def test_unsupported_shapes_run_on_the_scalar_path(base, overrides, why):
    o = {"controller.period": 1e-3, "sim.duration": 1.1} if base == "paper-fig4" else {}
    scn = sd.load_scenario(base, {**o, **overrides})
    assert why in batch.unsupported(scn)
    (m, ok, msg, path), = batch.run([scn])
    assert path == "scalar" and m == sd.contact_metrics(sd.simulate(scn))


def test_the_lanes_give_the_per_run_loops_figures_to_the_bit():
    """``batch.lanes.run_lanes`` (the kernel ``batch.run`` uses: the approaches of many runs
    side by side, one vectorised pass per period) does the per-run loop's operations in
    its order: the same figures and status, bit for bit, on every scenario of the set
    (and so the scalar path's, by the test above), with lanes refilled as runs end, runs
    that start in contact, a p(t) of 5 terms (run alone), a batch of fewer runs than lanes
    and one too small for them (run on the per-run loop); the lanes take most periods."""
    from semidamp.batch.accum import N_OUT
    from semidamp.batch.lanes import LANES, run_lanes
    from semidamp.batch.sampled import ST_SIZE, run_serial
    quartic = {"controller.period": 2e-4, "sim.duration": 1.05, "trajectory.kind": "polynomial",
               "trajectory.coefficients": [-0.01, 0.05, 0.0, 0.0, 0.02]}
    scns = random_scenarios(N) + [sd.load_scenario("paper-fig4", quartic)]
    P = np.stack([batch.parameters(s) for s in scns])
    assert len(P) > 2 * LANES and P[-1, 17] == 5 and (P[:, 11] >= 0).any()
    periods = np.ceil(P[:, 10] / P[:, 9] - 1e-9)
    for rows, share in ((P, 0.5), (P[-11:], 0.3), (P[-3:], 0.0)):
        OUT, ST = np.full((len(rows), N_OUT), np.pi), np.full((len(rows), ST_SIZE), np.pi)
        REF, RST = np.empty_like(OUT), np.empty_like(ST)
        taken = run_lanes(rows, OUT, ST)
        run_serial(rows, REF, RST)
        assert (OUT.view(np.int64) == REF.view(np.int64)).all() and (ST.view(np.int64) == RST.view(np.int64)).all()
        assert taken >= share * periods[-len(rows):].sum()


@pytest.mark.parametrize("overrides", [
    {"controller.lam": 0.0},                                              # λ = 0: eq. (7) alone
    {},                                                                   # paper-fig8's λ, b_v unbounded
    {"controller.lam": 3e5},                                              # eq. (9), another λ
    {"controller.lam": 3e5, "controller.bv_max": 250.0},                  # eq. (9) with its ramp's ends
])
def test_the_batched_law_is_the_compiled_kernel_to_the_bit(overrides):
    """The batched law with x_fd and b_v's ramp computed once a run (batch.tight.surface)
    gives the commands of the scalar controller's compiled kernel, bit for bit, on both
    sides of the surface and across the ramp's ends, and again after a learner changes
    the believed stiffness (the row's k_e, the controller's set_stiffness)."""
    from semidamp.batch.tight import law, surface
    from semidamp.control import make_controller
    from semidamp.control.base import law_function
    rng = np.random.default_rng(7)
    scn = sd.load_scenario("paper-fig8", overrides)
    ctrl = make_controller(scn)
    f, p = law_function(ctrl), batch.parameters(scn).copy()
    for k_learned in (None, 0.7 * scn.environment.stiffness, 1.9 * scn.environment.stiffness):
        if k_learned is not None:
            ctrl.set_stiffness(k_learned)
            p[2] = k_learned
        sf = surface(p)
        x_fd = scn.controller.force_desired / p[2]
        for _ in range(300):
            t = float(rng.uniform(0.0, scn.sim.duration))
            x = float(rng.choice([rng.uniform(-0.02, 0.0), x_fd * rng.uniform(0.0, 2.0), x_fd, 0.0]))
            v, F = float(rng.normal(0.0, 0.1)), float(rng.normal(20.0, 30.0))
            assert law(p, sf, t, x, v, F) == f(t, x, v, F)[0]
