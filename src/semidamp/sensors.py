"""Sensing: sampling, noise, bias, quantization, delay, low-pass filtering and dropouts.

One :class:`Channel` per measured quantity (force, position, velocity). A channel
samples the true signal at its own period (0: at every control sample), adds bias and
seeded Gaussian noise, quantizes, delays by whole samples, low-pass filters, and holds
its output between samples. A dropped sample (probability ``dropout``) keeps the last
output (the "hold last value" policy) and is counted in :attr:`Channel.dropouts`.

The first-order filter is the discrete y_k = y_{k−1} + α (u_k − y_{k−1}) with α chosen
so that its −3 dB point is *exactly* the cut-off f_c at the channel's sample rate:
β = 1 − α = (2 − cos θ) − √((2 − cos θ)² − 1), θ = 2π f_c T_s (needs f_c < 1/(2 T_s)).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from .config.validation import check_nyquist

__all__ = ["Channel", "SensorSuite", "SampleNoise", "filter_alpha", "make_sensors"]


def filter_alpha(cutoff: float, period: float) -> float:
    """α of the discrete first-order low-pass with its −3 dB point at ``cutoff`` [Hz]
    for samples every ``period`` [s]; 1 (no filtering) when ``cutoff`` is 0."""
    if cutoff <= 0.0:
        return 1.0
    check_nyquist("cutoff", cutoff, period)
    theta = 2.0 * math.pi * cutoff * period
    c = 2.0 - math.cos(theta)
    return 1.0 - (c - math.sqrt(c * c - 1.0))


@dataclass
class Channel:
    """One measured quantity.

    Parameters
    ----------
    period : float
        Sample period [s]; 0 means a sample at every read.
    noise, bias, quantization : float
        σ of Gaussian noise, constant offset, and quantization step (0: none), in the
        quantity's unit.
    delay : int
        Samples of delay (>= 0).
    cutoff : float
        −3 dB frequency of the low-pass filter [Hz] (0: none).
    dropout : float
        Probability in [0, 1) that a sample is lost (the output holds).
    rng : numpy.random.Generator
        Seeded generator.
    """

    period: float = 0.0
    noise: float = 0.0
    bias: float = 0.0
    quantization: float = 0.0
    delay: int = 0
    cutoff: float = 0.0
    dropout: float = 0.0
    rng: np.random.Generator | None = None

    def __post_init__(self) -> None:
        self.rng = self.rng if self.rng is not None else np.random.default_rng(0)
        self.reset()

    @property
    def ideal(self) -> bool:
        """True when the channel returns the true value at every read."""
        return (self.period == 0 and self.noise == 0 and self.bias == 0 and self.quantization == 0
                and self.delay == 0 and self.cutoff == 0 and self.dropout == 0)

    def reset(self) -> None:
        """Forget history and counters."""
        self.next_t = -math.inf
        self.line: deque = deque()
        self.y: float | None = None
        self.dropouts = 0
        self.samples = 0
        self._alpha_for: float | None = None
        self._alpha = 1.0

    def read(self, t: float, value: float, read_period: float) -> float:
        """The channel's output at time t given the true value; ``read_period`` is the
        caller's period (the sample rate when ``period`` is 0)."""
        if self.ideal:
            return value
        ts = self.period if self.period > 0 else read_period
        if t >= self.next_t - 1e-12 * max(1.0, abs(t)):
            n = math.floor(t / ts + 1e-9) if self.period > 0 else None
            self.next_t = (n + 1) * ts if n is not None else t + ts
            self._sample(value, ts)
        return value if self.y is None else self.y

    def _sample(self, value: float, ts: float) -> None:
        self.samples += 1
        raw = value + self.bias + (float(self.rng.normal(0.0, self.noise)) if self.noise > 0 else 0.0)
        if self.quantization > 0:
            raw = self.quantization * round(raw / self.quantization)
        self.line.append(raw)
        if len(self.line) <= self.delay:
            delayed = self.line[0]                 # before the line fills: the oldest sample
        else:
            delayed = self.line.popleft()
        if self.dropout > 0 and self.y is not None and self.rng.random() < self.dropout:
            self.dropouts += 1                     # lost: hold the last output
            return
        if self._alpha_for != ts:
            self._alpha_for, self._alpha = ts, filter_alpha(self.cutoff, ts)
        self.y = delayed if self.y is None else self.y + self._alpha * (delayed - self.y)


class SensorSuite:
    """Force, position and velocity channels read together at each control sample.

    ``velocity_source = "differentiated"`` replaces the velocity channel's input by the
    backward difference of the *measured* position, which the velocity channel then
    filters.
    """

    def __init__(self, force: Channel, position: Channel, velocity: Channel,
                 velocity_source: str = "measured") -> None:
        self.force, self.position, self.velocity = force, position, velocity
        self.velocity_source = velocity_source
        self.reset()

    @property
    def ideal(self) -> bool:
        """True when every channel is ideal (reads return the truth)."""
        return self.force.ideal and self.position.ideal and self.velocity.ideal and \
            self.velocity_source == "measured"

    def reset(self) -> None:
        """Reset every channel."""
        for c in (self.force, self.position, self.velocity):
            c.reset()
        self._last = None

    def read(self, t: float, x: float, xdot: float, force: float, period: float) -> tuple[float, float, float]:
        """Measured (x, ẋ, F) at time t from the true values."""
        xm = self.position.read(t, x, period)
        if self.velocity_source == "differentiated":
            if self._last is None or t <= self._last[0]:
                d = xdot if self._last is None else self._last[2]
            else:
                d = (xm - self._last[1]) / (t - self._last[0])
            self._last = (t, xm, d)
            vm = self.velocity.read(t, d, period)
        else:
            vm = self.velocity.read(t, xdot, period)
        return xm, vm, self.force.read(t, force, period)

    @property
    def dropouts(self) -> dict[str, int]:
        """Dropped samples per channel."""
        return {"force": self.force.dropouts, "position": self.position.dropouts,
                "velocity": self.velocity.dropouts}


def make_sensors(p) -> SensorSuite:
    """The sensor suite of a :class:`~semidamp.params.SensorParams`."""
    rng = np.random.default_rng(p.seed)
    chans = []
    for name in ("force", "position", "velocity"):
        chans.append(Channel(period=getattr(p, f"{name}_period"), noise=getattr(p, f"{name}_noise"),
                             bias=getattr(p, f"{name}_bias"), quantization=getattr(p, f"{name}_quantization"),
                             delay=getattr(p, f"{name}_delay"), cutoff=getattr(p, f"{name}_cutoff"),
                             dropout=getattr(p, f"{name}_dropout"), rng=rng))
    return SensorSuite(*chans, velocity_source=p.velocity_source)


class SampleNoise:
    """Seeded Gaussian force noise [N] added to the estimator's samples in a
    continuous-time loop (a simulation-only injection; "1 % noise" is σ = 0.01·F_d).

    Parameters
    ----------
    sigma : float
        Standard deviation [N], >= 0 (0: no noise).
    seed : int
        Seed of the generator.
    """

    def __init__(self, sigma: float, seed: int) -> None:
        self.sigma = float(sigma)
        self.rng = np.random.default_rng(seed)

    def __call__(self) -> float:
        """One noise sample [N]."""
        return float(self.rng.normal(0.0, self.sigma)) if self.sigma > 0 else 0.0
