"""Conformance of every signal stage (gymnasium's ``check_env`` habit), and each stage's own law."""

import inspect
import math

import numpy as np
import pytest

from semidamp import signals
from semidamp.params import ParameterError
from semidamp.signals import (Bias, Chain, Delay, Differentiator, Dropout, Hold, LowPass, Noise, Quantize,
                              SampleNoise)

TS = 0.01
N = 300
SEED = 7

#: name: (a stage with a non-neutral setting, the stage with its neutral setting or None), from a generator.
STAGES = {
    "Hold": (lambda rng: Hold(0.03), lambda rng: Hold(0.0)),
    "Bias": (lambda rng: Bias(0.4), lambda rng: Bias(0.0)),
    "Noise": (lambda rng: Noise(0.1, rng), lambda rng: Noise(0.0, rng)),
    "Quantize": (lambda rng: Quantize(0.05), lambda rng: Quantize(0.0)),
    "Delay": (lambda rng: Delay(3), lambda rng: Delay(0)),
    "Dropout": (lambda rng: Dropout(0.3, rng), lambda rng: Dropout(0.0, rng)),
    "LowPass": (lambda rng: LowPass(5.0), lambda rng: LowPass(0.0)),
    "Differentiator": (lambda rng: Differentiator(), None),
    "Chain": (lambda rng: Chain(Hold(0.02), Noise(0.1, rng), Dropout(0.2, rng), LowPass(5.0)), lambda rng: Chain()),
}


def signal():
    """Plain floats with both signs, and times on the grid k·TS."""
    k = np.arange(N)
    return [float(v) for v in k * TS], [float(v) for v in np.sin(2 * np.pi * 1.3 * k * TS) + 0.2 * np.cos(17.0 * k)]


def run(stage):
    t, u = signal()
    return [stage(tk, uk, TS) for tk, uk in zip(t, u)]


def generator_like(rng):
    """A fresh generator in the same state as ``rng``."""
    twin = np.random.default_rng()
    twin.bit_generator.state = rng.bit_generator.state
    return twin


def counters(stage):
    stages = stage.stages if isinstance(stage, Chain) else (stage,)
    return [(getattr(s, "samples", None), getattr(s, "dropouts", None)) for s in stages]


def test_every_stage_is_checked():
    stage_classes = {name for name in signals.__all__
                     if inspect.isclass(getattr(signals, name)) and name not in ("Stage", "SampleNoise")}
    assert set(STAGES) == stage_classes


@pytest.mark.parametrize("name", STAGES)
def test_reset_restores_the_initial_behaviour(name):
    make = STAGES[name][0]
    rng = np.random.default_rng(SEED)
    stage = make(rng)
    run(stage)                                   # history, counters and draws advance
    stage.reset()
    fresh = make(generator_like(rng))            # the generator is shared, not rewound
    assert run(stage) == run(fresh)
    assert counters(stage) == counters(fresh)


@pytest.mark.parametrize("name", [n for n, (_, neutral) in STAGES.items() if neutral is not None])
def test_the_neutral_setting_is_the_identity_and_draws_nothing(name):
    rng = np.random.default_rng(SEED)
    before = rng.bit_generator.state
    stage = STAGES[name][1](rng)
    _, u = signal()
    y = run(stage)
    assert y == u
    assert all(type(v) is float for v in y)
    assert rng.bit_generator.state == before


@pytest.mark.parametrize("name", STAGES)
def test_outputs_are_plain_floats_or_none(name):
    y = run(STAGES[name][0](np.random.default_rng(SEED)))
    assert all(v is None or type(v) is float for v in y)
    assert any(v is not None for v in y)


@pytest.mark.parametrize("make, match", [
    (lambda: Hold(-0.01), r"^period=-0\.01: must be >= 0"),
    (lambda: Bias(math.nan), r"^bias=nan: must be finite"),
    (lambda: Noise(-1.0, None), r"^sigma=-1\.0: must be >= 0"),
    (lambda: Quantize(-0.1), r"^step=-0\.1: must be >= 0"),
    (lambda: Delay(1.5), r"^samples=1\.5: must be a non-negative integer"),
    (lambda: Delay(True), r"^samples=True: must be a non-negative integer"),
    (lambda: Dropout(1.0, None), r"^probability=1\.0: must be in \[0, 1\)"),
    (lambda: LowPass(-1.0), r"^cutoff=-1\.0: must be >= 0"),
])
def test_invalid_settings_name_the_argument(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_hold_samples_on_its_own_grid():
    h = Hold(0.03)
    t, u = signal()
    y = [h(tk, uk, TS) for tk, uk in zip(t, u)]
    taken = [k for k, v in enumerate(y) if v is not None]
    assert taken == list(range(0, N, 3)) and h.samples == len(taken)


def test_delay_line_fills_with_the_first_sample():
    _, u = signal()
    assert run(Delay(3)) == [u[max(k - 3, 0)] for k in range(N)]


def test_dropout_never_loses_the_first_sample_and_counts_the_rest():
    d = Dropout(0.5, np.random.default_rng(SEED))
    y = run(d)
    assert y[0] is not None
    assert y.count(None) == d.dropouts
    assert abs(d.dropouts - 0.5 * (N - 1)) <= 4 * math.sqrt((N - 1) * 0.25)


def test_chain_holds_the_last_output_when_no_sample_comes_through():
    ch = Chain(Hold(0.03), Bias(1.0))
    t, u = signal()
    y = [ch.read(tk, uk, TS) for tk, uk in zip(t, u)]
    assert y == [u[3 * (k // 3)] + 1.0 for k in range(N)]
    assert ch.period == 0.03


def test_lowpass_step_response_is_the_first_order_recursion():
    fc = 5.0
    alpha = signals.filter_alpha(fc, TS)
    lp = LowPass(fc)
    y = [lp(k * TS, 1.0 if k else 0.0, TS) for k in range(50)]
    np.testing.assert_allclose(y[1:], 1.0 - (1.0 - alpha) ** np.arange(1, 50), rtol=1e-12)
    with pytest.raises(ParameterError, match="Nyquist"):
        LowPass(60.0)(0.0, 1.0, TS)


def test_differentiator_is_the_backward_difference():
    d = Differentiator()
    t = [k * TS for k in range(100)]
    v = [d(tk, 0.5 * tk * tk, TS, initial=-1.0) for tk in t]   # x = t²/2: (t_k + t_{k−1}) / 2
    assert v[0] == -1.0
    np.testing.assert_allclose(v[1:], np.array(t[1:]) - TS / 2, rtol=1e-9)
    assert d(t[-1], 123.0, TS) == v[-1]                   # a repeated time keeps the last derivative


def test_sample_noise_is_seeded_and_zero_without_sigma():
    a, b = SampleNoise(0.5, seed=3), SampleNoise(0.5, seed=3)
    draws = [a() for _ in range(1000)]
    assert draws == [b() for _ in range(1000)]
    assert np.std(draws) == pytest.approx(0.5, rel=0.1)
    assert SampleNoise(0.0, seed=3)() == 0.0
