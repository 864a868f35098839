"""Sensing: the simulator's sensor channels, composed from :mod:`semidamp.signals`.

One :class:`Channel` per measured quantity (force, position, velocity) is the chain

    Hold(period) → Bias → Noise → Quantize → Delay → Dropout → LowPass(cutoff)

of the faults a simulation injects on the true value (:mod:`semidamp.signals.faults`:
sampling at the channel's own period, bias, seeded Gaussian noise, quantization, delay
by whole samples, dropouts) and the filter the robot's PC runs on what arrives
(:mod:`semidamp.signals.filters`: the first-order low-pass with its −3 dB point
exactly at the cut-off). The output holds between samples, and a dropped sample keeps
the last output (the "hold last value" policy), counted in :attr:`Channel.dropouts`.

A :class:`SensorSuite` reads the three channels at each control sample, position
first, then velocity, then force: with one shared seeded generator the draws (per
sample: noise, then dropout) come in that order, so runs are reproducible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .signals import Bias, Chain, Delay, Differentiator, Dropout, Hold, LowPass, Noise, Quantize
from .signals.faults import SampleNoise
from .signals.filters import filter_alpha

__all__ = ["Channel", "SensorSuite", "SampleNoise", "filter_alpha", "make_sensors"]


class _Unfiltered:
    """The output stage of a channel without a cut-off: y + (u − y), the α = 1 update
    of the single-class channel this facade replaced. It equals u up to one rounding
    (where u and y differ in size or sign) and is kept so that runs stay bit-identical;
    :class:`~semidamp.signals.filters.LowPass` with cut-off 0 is the exact identity."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.y: float | None = None

    def __call__(self, t: float, u: float, ts: float) -> float:
        y = self.y
        self.y = u if y is None else y + (u - y)
        return self.y


@dataclass
class Channel:
    """One measured quantity: a :class:`~semidamp.signals.chain.Chain` of stages.

    The settings are read when the channel is built and at :meth:`reset`. A setting
    of 0 leaves its stage out; :attr:`ideal` channels return the true value.

    Parameters
    ----------
    period : float
        Sample period [s]; 0 means a sample at every read.
    noise, bias, quantization : float
        σ of Gaussian noise, offset at t = 0, and quantization step (0: none), in the
        quantity's unit.
    drift : float
        Linear drift of the offset (bias + drift·t), in the quantity's unit per second
        (0: a constant offset).
    delay : int
        Samples of delay (>= 0).
    cutoff : float
        −3 dB frequency of the low-pass filter [Hz] (0: none).
    dropout : float
        Probability in [0, 1) that a sample is lost (the output holds).
    rng : numpy.random.Generator
        Seeded generator (default: seed 0), shared by the noise and dropout stages.

    Attributes
    ----------
    chain : Chain
        The stages, in the order above.
    """

    period: float = 0.0
    noise: float = 0.0
    bias: float = 0.0
    quantization: float = 0.0
    delay: int = 0
    drift: float = 0.0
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
                and self.delay == 0 and self.drift == 0 and self.cutoff == 0 and self.dropout == 0)

    def reset(self) -> None:
        """Forget history and counters; build the chain from the current settings."""
        self._ideal = self.ideal
        self._hold = Hold(self.period if self.period > 0 else 0.0)
        self._dropout = Dropout(self.dropout, self.rng) if self.dropout > 0 else None
        stages = [self._hold, Bias(self.bias, self.drift)]   # bias 0 too: today's u + b + 0.0
        if self.noise > 0:
            stages.append(Noise(self.noise, self.rng))
        if self.quantization > 0:
            stages.append(Quantize(self.quantization))
        if self.delay > 0:
            stages.append(Delay(self.delay))
        if self._dropout is not None:
            stages.append(self._dropout)
        stages.append(LowPass(self.cutoff) if self.cutoff > 0 else _Unfiltered())
        self.chain = Chain(*stages)
        self.chain.reset()

    @property
    def samples(self) -> int:
        """Samples taken since the last reset (0 for an ideal channel)."""
        return self._hold.samples

    @property
    def dropouts(self) -> int:
        """Samples lost since the last reset."""
        return 0 if self._dropout is None else self._dropout.dropouts

    def read(self, t: float, value: float, read_period: float) -> float:
        """The measured value at time ``t`` [s] for the true ``value`` (in the quantity's
        unit), held between samples; ``read_period`` [s] is the caller's period, the
        sample period when ``period`` is 0 (see :meth:`~semidamp.signals.chain.Chain.read`)."""
        if self._ideal:
            return value
        return self.chain.read(t, value, read_period)


class SensorSuite:
    """Force, position and velocity channels read together at each control sample.

    Parameters
    ----------
    force, position, velocity : Channel
        The channels [N], [m], [m/s].
    velocity_source : str
        ``"measured"``; or ``"differentiated"``: the velocity channel's input is the
        backward difference (:class:`~semidamp.signals.filters.Differentiator`) of
        the *measured* position, which the velocity channel then filters (the true
        velocity on the first read).
    """

    def __init__(self, force: Channel, position: Channel, velocity: Channel,
                 velocity_source: str = "measured") -> None:
        self.force, self.position, self.velocity = force, position, velocity
        self.velocity_source = velocity_source
        self.differentiator = Differentiator()
        self.reset()

    @property
    def ideal(self) -> bool:
        """True when every channel is ideal (reads return the truth)."""
        return self.force.ideal and self.position.ideal and self.velocity.ideal and \
            self.velocity_source == "measured"

    def reset(self) -> None:
        """Reset every channel and the differentiator."""
        for c in (self.force, self.position, self.velocity):
            c.reset()
        self.differentiator.reset()

    def read(self, t: float, x: float, xdot: float, force: float, period: float) -> tuple[float, float, float]:
        """Measured values from the true ones.

        Parameters
        ----------
        t : float
            Time of the read [s].
        x, xdot, force : float
            True position [m], velocity [m/s] and contact force [N].
        period : float
            The caller's (control) period [s].

        Returns
        -------
        tuple of float
            Measured (x [m], ẋ [m/s], F [N]).
        """
        xm = self.position.read(t, x, period)
        if self.velocity_source == "differentiated":
            vm = self.velocity.read(t, self.differentiator(t, xm, period, xdot), period)
        else:
            vm = self.velocity.read(t, xdot, period)
        return xm, vm, self.force.read(t, force, period)

    @property
    def dropouts(self) -> dict[str, int]:
        """Dropped samples per channel."""
        return {"force": self.force.dropouts, "position": self.position.dropouts,
                "velocity": self.velocity.dropouts}


def make_sensors(p) -> SensorSuite:
    """The sensor suite of a sensor configuration.

    Parameters
    ----------
    p : SensorParams
        The ``sensor`` section (:class:`~semidamp.config.loop.SensorParams`); one
        generator seeded with ``p.seed`` serves every channel.

    Returns
    -------
    SensorSuite
    """
    rng = np.random.default_rng(p.seed)
    chans = []
    for name in ("force", "position", "velocity"):
        chans.append(Channel(period=getattr(p, f"{name}_period"), noise=getattr(p, f"{name}_noise"),
                             bias=getattr(p, f"{name}_bias"), quantization=getattr(p, f"{name}_quantization"),
                             delay=getattr(p, f"{name}_delay"), cutoff=getattr(p, f"{name}_cutoff"),
                             dropout=getattr(p, f"{name}_dropout"), drift=getattr(p, f"{name}_drift"), rng=rng))
    return SensorSuite(*chans, velocity_source=p.velocity_source)
