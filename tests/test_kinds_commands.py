"""Every ``controller.kind`` works with ``sweep``, ``tune`` and ``twin`` (issue 12, section 1).

``simulate``, ``stability`` and ``run`` are covered per kind by tests/test_baselines_registry.py.
Here each command is checked against ``simulate`` of the same point, so a command that
ignored the kind (and ran the paper's controller) would fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import semidamp as sd
from semidamp.control import KINDS

BASE = "ur10-balloon-semiactive"
SHORT = {"sim.duration": 1.0}


def _peak(kind: str, **over) -> float | None:
    r = sd.simulate(sd.load_scenario(BASE, {**SHORT, "controller.kind": kind, **over}))
    return sd.contact_metrics(r)["peak_force_N"]


def _same(a, b) -> bool:
    if a is None or b is None or (isinstance(a, float) and math.isnan(a)):
        return (a is None or math.isnan(a)) and (b is None or math.isnan(b))
    return a == pytest.approx(b, rel=1e-9)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_sweep_runs_each_kind(kind):
    pytest.importorskip("pandas")
    pytest.importorskip("numba")                       # the default backend, the batched kernel
    df = sd.sweep(BASE, vary={"environment.stiffness": "log:1e3:1e4"}, samples=2, seed=3,
                  overrides={**SHORT, "controller.kind": kind})
    assert len(df) == 2
    for k, peak in zip(df["environment.stiffness"], df["peak_force_N"]):
        assert _same(float(peak), _peak(kind, **{"environment.stiffness": float(k)}))


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_tune_runs_each_kind_and_its_baseline_is_simulate(kind):
    free = {"paper": "controller.bf", "fixed-damping": "fixed_damping.bf", "admittance": "admittance.mass",
            "impedance-tracking": "impedance_tracking.damping", "slow-approach": "slow_approach.speed"}[kind]
    scn = sd.load_scenario(BASE, {**SHORT, "controller.kind": kind})
    own = getattr(getattr(scn, free.split(".")[0]), free.split(".")[1])
    r = sd.tune(BASE, uncertain={"environment.stiffness": "log:1e3:1e4"}, free={free: (0.5 * own, 2.0 * own)},
                overrides={**SHORT, "controller.kind": kind}, budget=1, samples=1, validate=1, seed=2)
    assert r.baseline_gains == {free: own} and r.evaluations == 1
    expect = [_peak(kind, **{"environment.stiffness": float(k)}) for (k,) in r.points]
    if all(p is not None for p in expect):
        assert r.baseline["worst_peak_N"] == pytest.approx(max(expect), rel=1e-9)
    assert np.all(np.isfinite(r.points))


def test_twin_runs_each_kind_with_its_own_controller(capsys):
    pytest.importorskip("mujoco")
    import json

    from semidamp.cli import main
    peaks = {}
    for kind in sorted(KINDS):
        args = ["twin", BASE, "--set", f"controller.kind={kind}", "--set", "sim.duration=0.6", "--json"]
        assert main(args) == 0
        out = json.loads(capsys.readouterr().out)
        model = sd.contact_metrics(sd.simulate(sd.load_scenario(BASE, {"controller.kind": kind,
                                                                       "sim.duration": 0.6})))
        # The twin's 1-DOF "model" run has its metrics from the 100 Hz log (peaks at the
        # samples), simulate refines them between samples: they agree within a period's change.
        if model["peak_force_N"] is None:
            assert out["model"]["peak_force_N"] is None
        else:
            assert out["model"]["peak_force_N"] == pytest.approx(model["peak_force_N"], rel=0.02)
        assert (out["twin"]["first_contact_s"] is None) == (model["first_contact_s"] is None)
        peaks[kind] = (out["twin"]["peak_force_N"], out["model"]["peak_force_N"])
    assert len(set(peaks.values())) == len(peaks), peaks        # each kind ran its own controller
