"""Signal stages: filters that run on the robot's PC, faults only a simulation injects.

A measured channel is a :class:`Chain` of small stages on plain floats, composed like
gymnasium's wrappers (see :mod:`semidamp.signals.chain` for the stage contract):

``filters``  what runs on the robot's PC on measured values: :class:`LowPass`
             (with :func:`filter_alpha`), :class:`Differentiator`
``faults``   what only a simulation puts on the true signal: :class:`Hold`,
             :class:`Bias`, :class:`Noise`, :class:`Quantize`, :class:`Delay`,
             :class:`Dropout`, :class:`SampleNoise`

:mod:`semidamp.sensors` composes them into the simulator's sensor channels.
"""

from .chain import Chain, Stage
from .faults import Bias, Delay, Dropout, Hold, Noise, Quantize, SampleNoise
from .filters import Differentiator, LowPass, filter_alpha

__all__ = ["Stage", "Chain", "LowPass", "Differentiator", "filter_alpha", "Hold", "Bias", "Noise",
           "Quantize", "Delay", "Dropout", "SampleNoise"]
