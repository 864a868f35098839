"""Faults only a simulation injects: what a real sensor does to the true signal.

On a robot these effects happen in the sensor and its bus; in the simulator these
stages put them on the true value before the PC's filters
(:mod:`semidamp.signals.filters`) see it. Each is a
:class:`~semidamp.signals.chain.Stage` on plain floats:

- :class:`Hold`: sample-and-hold at the sensor's own period;
- :class:`Bias` (constant or drifting linearly), :class:`Noise` (seeded Gaussian), :class:`Quantize`;
- :class:`Delay`: a delay line of whole samples;
- :class:`Dropout`: a lost sample, after which the channel holds its last output;
- :class:`SampleNoise`: Gaussian noise on its own, for the estimator's samples of a
  continuous-time loop.

Random stages draw from the generator they are given; share one generator to keep one
seeded stream of draws, whose order is then the order in which the stages run.
"""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Hold", "Bias", "Noise", "Quantize", "Delay", "Dropout", "SampleNoise"]


class Hold:
    """Sample-and-hold: let a sample through once per period, nothing in between.

    With ``period`` > 0 the samples fall on the grid n·period (a read at t samples
    when t reaches the next grid point); with 0 the stage samples at every read of the
    caller's period (a read at a repeated time gives no new sample). Between samples
    it returns None, and the chain holds its last output.

    Parameters
    ----------
    period : float
        The sensor's sample period [s], >= 0; 0 samples at the caller's period.

    Attributes
    ----------
    samples : int
        Samples taken since the last reset.
    """

    def __init__(self, period: float = 0.0) -> None:
        if not period >= 0.0:
            raise ValueError(f"period={period!r}: must be >= 0 [s]")
        self.period = float(period)
        self.reset()

    def reset(self) -> None:
        """Forget the sample clock and the count."""
        self.next_t = -math.inf
        self.samples = 0

    def __call__(self, t: float, u: float, ts: float) -> float | None:
        """``u`` when a sample is due at time ``t`` [s], else None; ``ts`` [s] is the
        caller's period (used when :attr:`period` is 0)."""
        scale = abs(t)                              # max(1, |t|), without the call
        if t < self.next_t - 1e-12 * (scale if scale > 1.0 else 1.0):
            return None
        if self.period > 0:
            self.next_t = (math.floor(t / self.period + 1e-9) + 1) * self.period
        else:
            self.next_t = t + ts
        self.samples += 1
        return u


class Bias:
    """An offset, constant or drifting linearly: u + b + r·t.

    Parameters
    ----------
    bias : float
        The offset b at t = 0, in the signal's unit (0: the identity). A −0.0 is
        stored as +0.0.
    rate : float
        Its drift r, in the signal's unit per second (0: a constant offset; the sum is
        then u + b, operation for operation).
    """

    def __init__(self, bias: float = 0.0, rate: float = 0.0) -> None:
        if not math.isfinite(bias):
            raise ValueError(f"bias={bias!r}: must be finite")
        if not math.isfinite(rate):
            raise ValueError(f"rate={rate!r}: must be finite")
        self.bias = float(bias) + 0.0
        self.rate = float(rate) + 0.0

    def reset(self) -> None:
        """Nothing to forget (the drift is a function of t)."""

    def __call__(self, t: float, u: float, ts: float) -> float:
        """u + b + r·t at time ``t`` [s], in the signal's unit (``ts`` [s] unused)."""
        if self.rate:
            return u + (self.bias + self.rate * t)
        return u + self.bias


class Noise:
    """Additive Gaussian noise: u + σ·n, n ~ N(0, 1), one draw per sample.

    Parameters
    ----------
    sigma : float
        Standard deviation σ, in the signal's unit, >= 0 (0: the identity, no draw).
    rng : numpy.random.Generator
        Seeded generator, shared with the other random stages of a run.
    """

    def __init__(self, sigma: float, rng: np.random.Generator) -> None:
        if not sigma >= 0.0:
            raise ValueError(f"sigma={sigma!r}: must be >= 0")
        self.sigma, self.rng = float(sigma), rng

    def reset(self) -> None:
        """Nothing to forget (the shared generator is not rewound)."""

    def __call__(self, t: float, u: float, ts: float) -> float:
        """u plus one draw, in the signal's unit (``t`` [s] and ``ts`` [s] unused)."""
        return u + float(self.rng.normal(0.0, self.sigma)) if self.sigma > 0 else u


class Quantize:
    """Rounding to a step: q·round(u / q) (ties to even).

    Parameters
    ----------
    step : float
        The quantization step q, in the signal's unit, >= 0 (0: the identity).
    """

    def __init__(self, step: float) -> None:
        if not step >= 0.0:
            raise ValueError(f"step={step!r}: must be >= 0")
        self.step = float(step)

    def reset(self) -> None:
        """Nothing to forget."""

    def __call__(self, t: float, u: float, ts: float) -> float:
        """The nearest multiple of the step, in the signal's unit (``t``, ``ts`` [s] unused)."""
        return self.step * round(u / self.step) if self.step > 0 else u


class Delay:
    """A delay line of whole samples: the output is the input of ``samples`` samples ago.

    Before the line has filled, the output is the oldest sample kept (the first one).

    Parameters
    ----------
    samples : int
        Delay [samples], >= 0 (0: the identity).
    """

    def __init__(self, samples: int) -> None:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
            raise ValueError(f"samples={samples!r}: must be a non-negative integer")
        self.samples = samples
        self.reset()

    def reset(self) -> None:
        """Empty the line."""
        self.line: deque[float] = deque()

    def __call__(self, t: float, u: float, ts: float) -> float:
        """The delayed sample, in the signal's unit (``t`` [s] and ``ts`` [s] unused)."""
        line = self.line
        line.append(u)
        if len(line) <= self.samples:
            return line[0]
        return line.popleft()


class Dropout:
    """Lost samples: each sample after the first is lost with probability p.

    A lost sample returns None, so the stages after it are not stepped and the chain
    holds its last output (the "hold last value" policy). The first sample is never
    lost (there is no output to hold yet) and costs no draw.

    Parameters
    ----------
    probability : float
        p in [0, 1) (0: the identity, no draw).
    rng : numpy.random.Generator
        Seeded generator, shared with the other random stages of a run.

    Attributes
    ----------
    dropouts : int
        Samples lost since the last reset.
    """

    def __init__(self, probability: float, rng: np.random.Generator) -> None:
        if not 0.0 <= probability < 1.0:
            raise ValueError(f"probability={probability!r}: must be in [0, 1)")
        self.probability, self.rng = float(probability), rng
        self.reset()

    def reset(self) -> None:
        """Forget the count and that a sample has passed."""
        self.dropouts = 0
        self._primed = False

    def __call__(self, t: float, u: float, ts: float) -> float | None:
        """``u``, or None when the sample is lost (``t`` [s] and ``ts`` [s] unused)."""
        if self._primed and self.probability > 0 and self.rng.random() < self.probability:
            self.dropouts += 1
            return None
        self._primed = True
        return u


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
        import numpy as np

        self.sigma = float(sigma)
        self.rng = np.random.default_rng(seed)

    def __call__(self) -> float:
        """One noise sample [N]."""
        return float(self.rng.normal(0.0, self.sigma)) if self.sigma > 0 else 0.0
