"""The box a sweep runs over: ranges of configuration keys, and the points in it.

A *range* is written as on the command line:

- ``lo:hi`` — uniform in [lo, hi] (``--vary``); ``log:lo:hi`` — log-uniform (lo > 0);
- ``lo:hi:n`` — n evenly spaced values (``--grid``); ``log:lo:hi:n`` — n values evenly
  spaced in log; ``a,b,c`` — these values (a grid axis).

:func:`sample_points` draws ``samples`` points of a box from one seeded generator and
:func:`grid_points` takes the Cartesian product of grid axes; both return one array
of shape (n_points, n_keys), so a sweep's rows depend only on the box and the seed,
never on how the work is split.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from ..params import SECTIONS, ParameterError

__all__ = ["Range", "parse_range", "parse_axis", "axis_scale", "check_key", "sample_points", "grid_points",
           "is_integer_key"]


@dataclass(frozen=True)
class Range:
    """A range of one configuration key.

    Parameters
    ----------
    key : str
        Dotted configuration key, e.g. ``"environment.stiffness"``.
    lo, hi : float
        Bounds (in the key's unit), lo < hi.
    log : bool
        Log-uniform (lo > 0) instead of uniform.
    """

    key: str
    lo: float
    hi: float
    log: bool = False

    def spread(self, u: np.ndarray) -> np.ndarray:
        """Map u in [0, 1) onto the range (uniformly, or uniformly in log).

        Parameters
        ----------
        u : ndarray
            Unit-interval values.

        Returns
        -------
        ndarray
            Values in [lo, hi].
        """
        if self.log:
            a, b = math.log(self.lo), math.log(self.hi)
            return np.exp(a + (b - a) * u)
        return self.lo + (self.hi - self.lo) * u

    def value(self, u: float) -> float:
        """One value: :meth:`spread` of a scalar u, clipped to [0, 1], on floats."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)

    def unit(self, v: float) -> float:
        """The point of [0, 1] of the value ``v`` (clipped into [lo, hi]): inverse of :meth:`value`."""
        v = min(max(float(v), self.lo), self.hi)
        if self.log:
            return (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (v - self.lo) / (self.hi - self.lo)


def check_key(key: str) -> str:
    """The key, if it names a numeric configuration field; else a ParameterError.

    Parameters
    ----------
    key : str
        Dotted key, ``section.name``.

    Returns
    -------
    str
        ``key`` stripped.
    """
    key = key.strip()
    section, _, name = key.partition(".")
    cls = SECTIONS.get(section)
    field = {f.name: f for f in fields(cls)}.get(name) if cls is not None else None
    if field is None:
        raise ParameterError(key, None, "unknown configuration key")
    default = getattr(cls(), name) if section != "controller" or name != "mass" else 1.0
    if isinstance(default, bool) or not isinstance(default, (int, float)):
        raise ParameterError(key, default, "not a numeric key: it cannot take a range")
    return key


def is_integer_key(key: str) -> bool:
    """True for keys whose values are whole numbers (``actuator.delay``, ``sim.max_events``, …)."""
    section, _, name = key.partition(".")
    value = getattr(SECTIONS[section](), name)
    return isinstance(value, int) and not isinstance(value, bool)


def _number(key: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(key, text, "not a number in the range") from None
    if not math.isfinite(value):
        raise ParameterError(key, text, "range bounds must be finite")
    return value


def _split(spec: str) -> tuple[str, str]:
    key, sep, rng = spec.partition("=")
    if not sep or not key.strip() or not rng.strip():
        raise ParameterError(spec, None, "must look like key=range (e.g. environment.damping=0:40)")
    return check_key(key), rng.strip()


def parse_range(spec: str) -> Range:
    """Parse ``key=lo:hi`` or ``key=log:lo:hi`` (a ``--vary`` argument).

    Parameters
    ----------
    spec : str
        The argument.

    Returns
    -------
    Range
    """
    key, text = _split(spec)
    return make_range(key, text)


def make_range(key: str, text) -> Range:
    """A :class:`Range` of ``key`` from ``"lo:hi"``, ``"log:lo:hi"``, a (lo, hi) pair or a Range."""
    if isinstance(text, Range):
        return Range(check_key(key), text.lo, text.hi, text.log)
    if not isinstance(text, str):
        lo, hi = (float(v) for v in text)
        parts, log = [repr(lo), repr(hi)], False
    else:
        parts = text.split(":")
        log = parts[0].strip().lower() == "log"
        parts = parts[1:] if log else parts
    if len(parts) != 2:
        raise ParameterError(key, text, "malformed range: use lo:hi or log:lo:hi")
    lo, hi = (_number(key, p) for p in parts)
    if not lo < hi:
        raise ParameterError(key, text, "empty range: need lo < hi")
    if log and lo <= 0:
        raise ParameterError(key, text, "a log range needs lo > 0")
    return Range(key, lo, hi, log)


def parse_axis(spec: str) -> tuple[str, np.ndarray]:
    """Parse a ``--grid`` argument: ``key=lo:hi:n``, ``key=log:lo:hi:n`` or ``key=a,b,c``.

    Parameters
    ----------
    spec : str
        The argument.

    Returns
    -------
    key : str
    values : ndarray
        The axis's values, in order.
    """
    key, text = _split(spec)
    return key, make_axis(key, text)


def axis_scale(text) -> bool | None:
    """How a grid axis is spaced by its spec: True for ``log:lo:hi:n``, False for
    ``lo:hi:n``, None when given by its values (``a,b,c`` or a sequence)."""
    if not isinstance(text, str) or "," in text or ":" not in text:
        return None
    return text.split(":")[0].strip().lower() == "log"


def make_axis(key: str, text) -> np.ndarray:
    """The values of one grid axis from its text (see :func:`parse_axis`) or a sequence."""
    log = axis_scale(text)
    if log is None and not isinstance(text, str):
        values = np.asarray([float(v) for v in text], dtype=float)
    elif log is None:
        values = np.array([_number(key, p) for p in text.split(",")], dtype=float)
    else:
        parts = text.split(":")
        parts = parts[1:] if log else parts
        if len(parts) != 3:
            raise ParameterError(key, text, "malformed grid: use lo:hi:n, log:lo:hi:n or a,b,c")
        lo, hi = (_number(key, p) for p in parts[:2])
        try:
            n = int(parts[2])
        except ValueError:
            raise ParameterError(key, text, "the grid's point count n must be an integer") from None
        if n < 1 or (n > 1 and not lo < hi) or (n == 1 and lo != hi):
            raise ParameterError(key, text, "empty grid: need n >= 2 and lo < hi (or n = 1 and lo = hi)")
        if log and lo <= 0:
            raise ParameterError(key, text, "a log grid needs lo > 0")
        values = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
    if len(values) == 0 or not np.isfinite(values).all():
        raise ParameterError(key, text, "a grid axis needs finite values")
    if is_integer_key(key):
        values = np.unique(np.round(values))
    return values


def check_seed(seed) -> int:
    """``seed`` as an int, or a :class:`ParameterError` naming it (a whole number >= 0, as
    :func:`numpy.random.default_rng` and :class:`numpy.random.SeedSequence` take)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError("seed", seed, "must be a whole number >= 0")
    return int(seed)


def sample_points(ranges: list[Range], samples: int, seed: int) -> np.ndarray:
    """``samples`` points of the box, uniform (or log-uniform) per key.

    Parameters
    ----------
    ranges : list of Range
        One per varied key.
    samples : int
        Number of points, >= 1.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (samples, len(ranges))
        Integer keys are rounded to whole numbers.
    """
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ParameterError("samples", samples, "must be a whole number >= 1")
    u = np.random.default_rng(seed).random((int(samples), len(ranges)))
    out = np.empty_like(u)
    for j, r in enumerate(ranges):
        out[:, j] = r.spread(u[:, j])
        if is_integer_key(r.key):
            out[:, j] = np.round(out[:, j])
    return out


def grid_points(axes: Mapping[str, np.ndarray]) -> np.ndarray:
    """Cartesian product of grid axes, the last key varying fastest.

    Parameters
    ----------
    axes : mapping of str to ndarray
        Key → values.

    Returns
    -------
    ndarray, shape (prod of lengths, len(axes))
    """
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    return np.column_stack([m.ravel() for m in mesh]) if mesh else np.zeros((1, 0))
