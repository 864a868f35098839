"""Filters that run on the robot's PC: what the controller's computer does to measurements.

These stages see only what a real robot's PC sees, measured samples and their times,
so the same objects filter the simulator's sensor readings and, in a robot loop, the
values a UR reports. Each is a :class:`~semidamp.signals.chain.Stage` on plain floats.

- :func:`filter_alpha`, :class:`LowPass`: the first-order low-pass
  y_k = y_{k−1} + α (u_k − y_{k−1}) with its −3 dB point *exactly* at the cut-off f_c
  for samples every T_s. With β = 1 − α, |H(e^{jθ})|² = α² / (1 − 2β cos θ + β²) = 1/2
  at θ = 2π f_c T_s gives β² − 2 (2 − cos θ) β + 1 = 0, whose root inside the unit
  circle is β = (2 − cos θ) − √((2 − cos θ)² − 1). It needs f_c < 1/(2 T_s), the
  Nyquist rule of :func:`~semidamp.config.validation.check_nyquist`.
- :class:`Differentiator`: the backward difference (u_k − u_{k−1}) / (t_k − t_{k−1}).
"""

from __future__ import annotations

import math

from ..config.validation import check_nyquist

__all__ = ["filter_alpha", "LowPass", "Differentiator"]


def filter_alpha(cutoff: float, period: float) -> float:
    """α of the discrete first-order low-pass with its −3 dB point at ``cutoff``.

    Parameters
    ----------
    cutoff : float
        The −3 dB frequency f_c [Hz]; 0 (or less) means no filtering.
    period : float
        Sample period T_s [s].

    Returns
    -------
    float
        α in (0, 1]; 1 (the output follows the input) when ``cutoff`` is 0.

    Raises
    ------
    ParameterError
        ``cutoff`` is not below the Nyquist frequency 1/(2 T_s).
    """
    if cutoff <= 0.0:
        return 1.0
    check_nyquist("cutoff", cutoff, period)
    theta = 2.0 * math.pi * cutoff * period
    c = 2.0 - math.cos(theta)
    return 1.0 - (c - math.sqrt(c * c - 1.0))


class LowPass:
    """First-order low-pass y_k = y_{k−1} + α (u_k − y_{k−1}), −3 dB at ``cutoff``.

    α comes from :func:`filter_alpha` at the sample period the stage is stepped at (and
    is recomputed if that period changes). The first sample passes unchanged.

    Parameters
    ----------
    cutoff : float
        The −3 dB frequency f_c [Hz], >= 0; 0 is no filter (the identity).

    Attributes
    ----------
    y : float or None
        The filter state, the last output (None before the first sample).
    """

    def __init__(self, cutoff: float) -> None:
        if not cutoff >= 0.0:
            raise ValueError(f"cutoff={cutoff!r}: must be >= 0 [Hz]")
        self.cutoff = float(cutoff)
        self.reset()

    def reset(self) -> None:
        """Forget the filter state."""
        self.y: float | None = None
        self._ts: float | None = None
        self._alpha = 1.0

    def __call__(self, t: float, u: float, ts: float) -> float:
        """Filter one sample.

        Parameters
        ----------
        t : float
            Time of the sample [s] (unused: the filter runs on sample counts).
        u : float
            The input, in the signal's unit.
        ts : float
            Sample period T_s [s].

        Returns
        -------
        float
            y_k, in the signal's unit.

        Raises
        ------
        ParameterError
            ``cutoff`` is not below the Nyquist frequency of ``ts``.
        """
        if self.cutoff == 0.0:
            self.y = u
            return u
        if ts != self._ts:
            self._ts, self._alpha = ts, filter_alpha(self.cutoff, ts)
        y = self.y
        self.y = u if y is None else y + self._alpha * (u - y)
        return self.y


class Differentiator:
    """Backward-difference derivative d_k = (u_k − u_{k−1}) / (t_k − t_{k−1}).

    A read at a time not after the previous one (a repeated time) returns the last
    derivative and keeps the new input as the latest sample.

    Attributes
    ----------
    y : float or None
        The last derivative, in the signal's unit per second (None before the first read).
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the previous sample and derivative."""
        self._t: float | None = None
        self._u = 0.0
        self.y: float | None = None

    def __call__(self, t: float, u: float, ts: float = 0.0, initial: float = 0.0) -> float:
        """The derivative at time ``t``.

        Parameters
        ----------
        t : float
            Time of the sample [s].
        u : float
            The sample, in the signal's unit (for a velocity: a position [m]).
        ts : float
            Sample period [s] (unused: the difference divides by the measured interval).
        initial : float
            The output before a difference exists (the first read), in the signal's unit
            per second: for instance the robot's reported velocity [m/s].

        Returns
        -------
        float
            d_k, in the signal's unit per second.
        """
        if self._t is None:
            d = initial
        elif t <= self._t:
            d = self.y
        else:
            d = (u - self._u) / (t - self._t)
        self._t, self._u, self.y = t, u, d
        return d
