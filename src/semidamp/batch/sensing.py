"""The sensor model of :mod:`semidamp.sensors`, compiled, for the speed-mode kernel.

At each control sample the robot's PC reads position, velocity and force through one
:class:`~semidamp.sensors.Channel` each (in that order): a sample-and-hold at the
channel's period, an offset (constant or drifting), Gaussian noise, and a first-order
low-pass (or the α = 1 update of a channel without one). :func:`measure` is that chain
on floats, operation for operation, so the measurement, and every figure of the run, is
the scalar path's to the bit. The noise draws are the scalar path's too: one generator
seeded with ``sensor.seed`` serves every channel of a run, one standard normal per noisy
sample in the order of the reads, and σ·n is what ``Generator.normal(0, σ)`` returns, so
:func:`noise_table` draws each seed's sequence once, in NumPy, for every run that uses it.

Not here (such a scenario runs on the scalar path, see :func:`unsupported`):
quantization, sample delay, dropout, and the velocity differentiated from the position.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from ._jit import borrowed

__all__ = ["unsupported", "row", "noise_table", "draws_needed", "measure", "new_state", "SN_SIZE"]

#: Slots of a sensor row: ideal (1/0), then per channel (position, velocity, force) its
#: period [s], offset, drift [/s], σ, the low-pass α, low-pass (1/0), the sample period [s]
#: and whether the channel is ideal (1/0: it returns the true value, ``Channel.read``).
SN_SIZE = 1 + 3 * 8
_CHANNELS = ("position", "velocity", "force")


def unsupported(sensor) -> str | None:
    """Why the compiled loop cannot read this ``sensor`` section exactly, or None.

    Parameters
    ----------
    sensor : SensorParams
    """
    if sensor.velocity_source != "measured":
        return f"sensor.velocity_source = {sensor.velocity_source}: not in the batched kernel"
    for name in _CHANNELS:
        for what in ("quantization", "delay", "dropout"):
            if getattr(sensor, f"{name}_{what}"):
                return f"sensor.{name}_{what} = {getattr(sensor, f'{name}_{what}')}: not in the batched kernel"
    return None


def row(sensor, period: float) -> np.ndarray:
    """The kernel's sensor row (:data:`SN_SIZE` values) of a ``sensor`` section read at the
    control ``period`` [s] (the low-pass α of :func:`~semidamp.signals.filters.filter_alpha`
    at each channel's sample period, which also checks its Nyquist limit). A sweep's rows
    share their sensor section: the row is computed once for each section and period, keyed
    by their values to the bit (``float.hex``: −0.0 and 0.0 are two keys)."""
    key = tuple(v.hex() if isinstance(v, float) else v for v in (getattr(sensor, f.name) for f in
                                                                  dataclasses.fields(sensor)))
    key += (float(period).hex(),)
    r = _ROWS.get(key)
    if r is None:
        if len(_ROWS) >= 256:
            _ROWS.clear()
        r = _ROWS[key] = _row(sensor, period)
    return r.copy()


_ROWS: dict = {}


def _row(sensor, period: float) -> np.ndarray:
    """:func:`row`, computed."""
    from ..sensors import make_sensors
    from ..signals.filters import filter_alpha
    suite = make_sensors(sensor)
    r = np.zeros(SN_SIZE)
    r[0] = 1.0 if suite.ideal else 0.0
    for c, name in enumerate(_CHANNELS):
        per, cut = getattr(sensor, f"{name}_period"), getattr(sensor, f"{name}_cutoff")
        ts = per if per > period else period                  # Chain.read: the slower of the two
        ideal = getattr(suite, name).ideal
        r[1 + 8 * c:9 + 8 * c] = (per, getattr(sensor, f"{name}_bias"), getattr(sensor, f"{name}_drift"),
                                  getattr(sensor, f"{name}_noise"), filter_alpha(cut, ts) if cut > 0 else 1.0,
                                  1.0 if cut > 0 else 0.0, ts, 1.0 if ideal else 0.0)
    return r


def noise_table(scenarios, n_periods) -> tuple[np.ndarray, np.ndarray]:
    """The standard normals of every sensor seed the runs use, as the scalar path draws
    them (``np.random.default_rng(seed)``, 3 per period at most), and each run's row.

    Parameters
    ----------
    scenarios : sequence of Scenario
    n_periods : sequence of int
        Periods of each run.

    Returns
    -------
    Z : ndarray, shape (seeds, draws)
    index : ndarray of int, shape (len(scenarios),)
    """
    seeds: dict[int, int] = {}
    need: dict[int, int] = {}
    index = np.zeros(len(scenarios), dtype=np.int64)
    for i, (s, n) in enumerate(zip(scenarios, n_periods)):
        seed = s.sensor.seed
        index[i] = seeds.setdefault(seed, len(seeds))
        need[seed] = max(need.get(seed, 0), _draws(int(n)))
    Z = np.zeros((max(len(seeds), 1), max(need.values(), default=1)))
    for seed, j in seeds.items():
        Z[j, :need[seed]] = np.random.default_rng(seed).standard_normal(need[seed])
    return Z, index


def draws_needed(Q, n_periods) -> np.ndarray:
    """Draws of the noise table each run may read: 3 a period at most (0 without noise),
    for sensor rows Q (shape (runs, :data:`SN_SIZE`)) and their periods."""
    noisy = (Q[:, 0] == 0.0) & ((Q[:, 1 + 3::8][:, :3] > 0).any(axis=1))
    return np.where(noisy, _draws(np.asarray(n_periods, dtype=np.int64)), 0)


def _draws(n):
    """Draws a run of n periods may read: one per channel and period, and a period's worth
    more (the read at t_end's period)."""
    return 3 * n + 3


@njit(cache=True)
def new_state():
    """Per channel: the next sample time [s], the filter state, and whether it is set."""
    st = np.zeros((3, 3))
    st[:, 0] = -math.inf
    return st


@borrowed
def _read(q, c, t, value, Z, zi, st):
    """``Channel.read`` of channel c (0 position, 1 velocity, 2 force) at time t [s] of the
    true ``value``: (the measurement, the next index into the draws Z)."""
    o = 1 + 8 * c
    if q[o + 7] == 1.0:                              # an ideal channel: the true value
        return value, zi
    period, bias, drift, sigma, alpha, lowpass, ts = q[o], q[o + 1], q[o + 2], q[o + 3], q[o + 4], q[o + 5], q[o + 6]
    scale = abs(t)                                   # Hold: max(1, |t|), no new sample before next_t
    if t < st[c, 0] - 1e-12 * (scale if scale > 1.0 else 1.0):
        return (st[c, 1] if st[c, 2] == 1.0 else value), zi
    if period > 0:
        st[c, 0] = (math.floor(t / period + 1e-9) + 1) * period
    else:
        st[c, 0] = t + ts
    u = value + (bias + drift * t) if drift else value + bias         # Bias
    if sigma > 0:                                                     # Noise: u + Generator.normal(0, σ)
        u = u + (0.0 + sigma * Z[zi])
        zi += 1
    if st[c, 2] == 1.0:                              # LowPass, or the α = 1 update without one
        y = st[c, 1]
        u = y + alpha * (u - y) if lowpass == 1.0 else y + (u - y)
    st[c, 1], st[c, 2] = u, 1.0
    return u, zi


@borrowed
def measure(q, t, x, v, F, Z, zi, st):
    """``SensorSuite.read`` at time t [s] of the true x [m], ẋ [m/s] and F [N], for the
    sensor row q (:func:`row`): (x_m, ẋ_m, F_m, the next index into the draws Z)."""
    xm, zi = _read(q, 0, t, x, Z, zi, st)
    vm, zi = _read(q, 1, t, v, Z, zi, st)
    fm, zi = _read(q, 2, t, F, Z, zi, st)
    return xm, vm, fm, zi
