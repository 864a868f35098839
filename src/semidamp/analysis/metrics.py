"""Contact metrics in the spirit of python-control's ``step_info``, for any log.

:func:`contact_metrics` takes a :class:`~semidamp.sim.SimResult`, the CSV that
``semidamp simulate --log`` writes, or arrays, and turns each into a
:class:`~semidamp.results.Log`; the figures are defined once, on the log. Where the
log carries a dense solution (a simulation) they are refined on it: extrema and band
crossings are located exactly between the samples and integrals use Gauss–Legendre
quadrature on every grid interval, split where the integrand has a kink (see
:mod:`semidamp.analysis.refine`). Without one they are read off the samples, and the
dict states the resolution. Metrics use the physical contact (x > 0), not the
controller's mode.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..results import as_log
from .estimates import B_TOL, K_TOL, estimator_metrics
from .refine import make_refiner
from .peaks import prominent_peaks

__all__ = ["contact_metrics", "estimator_metrics", "compare_runs", "METRIC_KEYS", "RESOLUTION_KEYS",
           "SETTLING_BAND", "K_TOL", "B_TOL"]

#: Keys every metrics dict has (values are float, int or None).
METRIC_KEYS = (
    "first_contact_s", "impact_velocity_mps", "peak_force_N", "post_impact_peak_N",
    "max_penetration_m", "overshoot_pct", "settling_time_s", "contact_losses", "airborne_s",
    "final_force_N", "rms_force_error_N", "energy_J",
    # extra figures used by the claim records
    "peak_time_s", "settled_at_s", "first_release_s", "last_contact_s",
)
#: Keys stating how the figures were obtained, after :data:`METRIC_KEYS`: ``refined``
#: (True when refined on a dense solution), ``resolution_s`` (largest sample spacing
#: [s]) and ``force_resolution_N`` (largest change of F_e over one sample step [N]).
#: Without refinement, instants are good to about one sample step and forces to one
#: step's change.
RESOLUTION_KEYS = ("refined", "resolution_s", "force_resolution_N")

#: Settling band, as a fraction of F_d.
SETTLING_BAND = 0.02
#: Extrema less prominent than this fraction of the signal scale are rounding noise.
PROMINENCE = 1e-9

_EMPTY = np.zeros(0, dtype=int)


def _num(v) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of the runs of True in mask."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def _grid_peaks(log, lo: int, hi: int, key: str, sign: float, scale: float):
    """Rows (previous, peak, next) of the prominent peaks of sign·key in rows [lo, hi),
    on the grid with repeated times dropped (the first of each kept)."""
    t = log.t[lo:hi]
    rows = np.arange(lo, hi)
    if len(rows) > 1:
        keep = np.ones(len(rows), dtype=bool)
        keep[1:] = np.diff(t) > 0
        rows = rows[keep]
    if len(rows) < 3:
        return _EMPTY, _EMPTY, _EMPTY
    p = prominent_peaks(sign * getattr(log, key)[rows], PROMINENCE * scale)
    return rows[p - 1], rows[p], rows[p + 1]


class _Extrema:
    """Refined local extrema of row ranges, found in one batch.

    ``want(lo, hi, key, sign, scale)`` registers the maxima (sign=+1) or minima
    (sign=−1) of ``key`` in rows [lo, hi) with prominence above ``PROMINENCE · scale``;
    ``get`` returns them as a list of (t, value) once :meth:`solve` has refined all
    of them with one call to the refiner.
    """

    def __init__(self, log, ref) -> None:
        self.log, self.ref = log, ref
        self.specs: dict[tuple, int] = {}
        self.found: list = []
        self.result: list[list[tuple[float, float]]] = []

    def want(self, lo: int, hi: int, key: str, sign: float, scale: float) -> tuple:
        spec = (lo, hi, key, sign, scale)
        if spec not in self.specs:
            self.specs[spec] = len(self.found)
            self.found.append(_grid_peaks(self.log, lo, hi, key, sign, scale))
        return spec

    def solve(self) -> None:
        counts = [len(f[1]) for f in self.found]
        self.result = [[] for _ in self.found]
        if not sum(counts):
            return
        prev, peak, nxt = (np.concatenate([f[i] for f in self.found]) for i in range(3))
        keys = np.repeat([spec[2] for spec in self.specs], counts)
        signs = np.repeat([spec[3] for spec in self.specs], counts)
        t, v = self.ref.extrema(prev, peak, nxt, keys, signs)
        k = 0
        for n, c in enumerate(counts):
            self.result[n] = list(zip(t[k:k + c].tolist(), v[k:k + c].tolist()))
            k += c

    def get(self, spec: tuple) -> list[tuple[float, float]]:
        return self.result[self.specs[spec]]


def contact_metrics(log, *, force_desired: float | None = None) -> dict[str, Any]:
    """Named contact figures of a run (None where undefined).

    Parameters
    ----------
    log : SimResult, Log, str, os.PathLike or mapping
        A simulation result; a :class:`~semidamp.results.Log`; the path of a log CSV
        (columns by name: ``t, x, xdot, force`` and optionally ``command, mode,
        in_contact``, SI units; a repeated time holds an event's left and right
        limits); or a mapping of such arrays.
    force_desired : float, optional
        F_d [N], required where the log does not carry it (a CSV, arrays).

    Returns
    -------
    dict
        ``first_contact_s`` [s], ``impact_velocity_mps`` [m/s], ``peak_force_N`` (the
        highest contact force, including the jump b_e·v at first touch) [N],
        ``post_impact_peak_N`` (highest local maximum of F_e strictly after first
        touch, counting the jump of a later re-contact when F_e falls after it; None
        if F_e only falls) [N], ``max_penetration_m`` [m], ``overshoot_pct``
        ((peak − F_d)/F_d·100), ``settling_time_s`` (from first contact until
        |F_e − F_d| <= 2 % F_d holds to the end) [s], ``contact_losses`` (releases
        after first contact), ``airborne_s`` (time out of contact after first
        contact) [s], ``final_force_N`` [N], ``rms_force_error_N`` (RMS of F_e − F_d
        after first contact) [N], ``energy_J`` (∫|F_c ẋ| dt; None without a command
        column) [J]; the extras ``peak_time_s``, ``settled_at_s`` (absolute settling
        instant), ``first_release_s`` and ``last_contact_s`` (start of the final
        contact) [s]; and :data:`RESOLUTION_KEYS`.

    Raises
    ------
    ValueError
        F_d is neither in the log nor given.
    """
    log = as_log(log, force_desired=force_desired)
    fd = log.force_desired
    if fd is None:
        raise ValueError("force_desired: the log does not carry F_d; pass force_desired=...")
    t, force, n = log.t, log.force, len(log.t)
    ref = make_refiner(log)
    out: dict[str, Any] = {k: None for k in METRIC_KEYS}
    same = log.piece[1:] == log.piece[:-1]
    out.update(refined=ref.refined, resolution_s=log.sample_spacing,
               force_resolution_N=float(np.max(np.abs(np.diff(force)[same]), initial=0.0)))
    if n == 0:
        return out
    t_end = float(t[-1])
    out["final_force_N"] = _num(force[-1])
    contacts = [e for e in log.events if e.kind == "contact"]
    releases = [e for e in log.events if e.kind == "release"]
    if log.in_contact[0]:
        t_fc, v_fc = float(t[0]), float(log.xdot[0])
    elif contacts:
        t_fc, v_fc = contacts[0].t, contacts[0].xdot
    else:
        t_fc = None
    span = t_end - t_fc if t_fc is not None else 0.0
    energy, sq = ref.integrals(fd, t_fc if span > 0 else None)
    out["energy_J"] = _num(energy)
    if t_fc is None:
        return out
    out["first_contact_s"] = t_fc
    out["impact_velocity_mps"] = v_fc
    after = [e for e in releases if e.t >= t_fc]
    out["contact_losses"] = len(after)
    out["first_release_s"] = after[0].t if after else None
    # start of the final contact phase, when the run ends in contact (None if airborne)
    out["last_contact_s"] = max([e.t for e in contacts], default=t_fc) if log.in_contact[-1] else None
    out["airborne_s"] = _airborne(log.events, t_fc, t_end)

    # ---- peaks (refined where there is a dense solution), all in one batch ----
    phases = _runs(log.in_contact)
    fscale = max(fd, float(np.max(np.abs(force))))
    ext = _Extrema(log, ref)
    # the prominence floor of x uses the grid maxima so far (refinement moves them by
    # far less than the noise the floor is there to drop)
    xgrid = np.maximum.accumulate([float(log.x[lo:hi].max()) for lo, hi in phases])
    wanted = [(ext.want(lo, hi, "force", 1.0, fscale), ext.want(lo, hi, "x", 1.0, max(abs(xg), 1e-300)))
              for (lo, hi), xg in zip(phases, xgrid)]
    settle = _settle_extrema(log, ext, t_fc, fscale)
    ext.solve()
    best_t, best_f = None, -math.inf
    post: list[float] = []
    xmax = -math.inf
    left = _left_limits(log, ref, force)
    grid = np.fmax(force, left)               # the grid maximum counts the left limits
    for (lo, hi), (fspec, xspec) in zip(phases, wanted):
        i = lo + int(np.argmax(grid[lo:hi]))
        if grid[i] > best_f:
            best_t, best_f = float(t[i]), float(grid[i])
        for tp, f in ext.get(fspec):
            if f > best_f:
                best_t, best_f = tp, f
            if tp > t_fc:
                post.append(f)
        # a later re-contact's jump is a local maximum when F_e falls after it
        if t[lo] > t_fc and hi - lo > 1 and force[lo] > force[lo + 1]:
            post.append(float(force[lo]))
        xmax = max(xmax, float(log.x[lo:hi].max()), *(xv for _, xv in ext.get(xspec)))
    out["peak_force_N"] = _num(best_f)
    out["peak_time_s"] = best_t
    out["post_impact_peak_N"] = _num(max(post)) if post else None
    out["max_penetration_m"] = _num(xmax)
    out["overshoot_pct"] = _num((best_f - fd) / fd * 100.0)

    out["settled_at_s"] = _settled_at(log, ref, ext, settle, t_fc, fd, left)
    if out["settled_at_s"] is not None:
        out["settling_time_s"] = out["settled_at_s"] - t_fc

    if sq is not None:                          # RMS of F_e − F_d after first contact
        out["rms_force_error_N"] = _num(math.sqrt(max(sq, 0.0) / span))
    return out


def _airborne(events, t_fc: float, t_end: float) -> float:
    """Time out of contact after first contact [s]: releases to the next contact (or end)."""
    total, t_rel = 0.0, None
    for e in events:
        if e.t < t_fc:
            continue
        if e.kind == "release" and t_rel is None:
            t_rel = e.t
        elif e.kind == "contact" and t_rel is not None:
            total += e.t - t_rel
            t_rel = None
    if t_rel is not None:
        total += t_end - t_rel
    return float(total)


def _pieces(log) -> tuple[np.ndarray, np.ndarray]:
    """(start, stop) rows of each piece."""
    piece = log.piece
    starts = np.flatnonzero(np.concatenate(([True], piece[1:] != piece[:-1])))
    return starts, np.append(starts[1:], len(piece))


def _left_limits(log, ref, force: np.ndarray) -> np.ndarray:
    """Per row, F_e's left limit where F_e jumps there (the end of the contact interval
    before it: the ideal speed-mode follower's velocity jumps at every sample), NaN at
    every other row. With it the grid maximum of a phase is its supremum, and the instant
    just before a jump into the settling band counts as out of it."""
    t, piece = log.t, log.piece
    out = np.full(len(t), np.nan)
    rows = np.flatnonzero((t[1:] > t[:-1]) & (piece[1:] == piece[:-1]) & log.in_contact[1:]) + 1
    if ref.refined and len(rows):
        fl = ref.left_limits(rows)
        hit = jumps(fl, force[rows])
        out[rows[hit]] = fl[hit]
    return out


def jumps(fl, f) -> np.ndarray:
    """Does F jump at a row: its left limit fl [N] and the row's F = f [N] differ by more
    than rounding (1e-12 relative; the batched kernel's rule, ``accum.jumps``)?"""
    return np.abs(fl - f) > 1e-12 * np.maximum(np.abs(fl), np.abs(f))


def _settle_extrema(log, ext: _Extrema, t_fc: float, fscale: float) -> list[tuple]:
    """Register the force maxima and minima of every contact piece from first contact on
    (refined samples of the settling search); returns their specs."""
    if not ext.ref.refined:
        return []
    t = log.t
    starts, stops = _pieces(log)
    later = (t[stops - 1] > t_fc) | (t[starts] >= t_fc)
    specs = []
    for sign in (1.0, -1.0):
        for lo, hi in zip(starts[later].tolist(), stops[later].tolist()):
            if log.in_contact[lo]:
                specs.append(ext.want(lo, hi, "force", sign, fscale))
    return specs


def _settled_at(log, ref, ext: _Extrema, settle: list[tuple], t_fc: float, fd: float,
                left: np.ndarray) -> float | None:
    """Last instant with |F_e − F_d| > band, located between the last violating sample
    (grid rows, the left limits ``left`` of :func:`_left_limits` and, when refined, the
    force extrema of each contact piece) and the next."""
    t, force, piece = log.t, log.force, log.piece
    band = SETTLING_BAND * fd
    starts, stops = _pieces(log)
    later = np.flatnonzero((t[stops - 1] > t_fc) | (t[starts] >= t_fc))
    first = int(starts[later[0]]) if len(later) else len(t)
    rows = np.arange(first, len(t))
    bad = rows[(t[rows] >= t_fc) & (np.abs(force[rows] - fd) > band)]
    # extrema: (position among the grid rows, t, insertion order, F, piece)
    extra = []
    for spec in settle:
        lo, hi = spec[0], spec[1]
        for te, fe in ext.get(spec):
            pos = lo + int(np.searchsorted(t[lo:hi], te, side="right"))
            extra.append((pos, te, len(extra), fe, int(piece[lo])))
    # left limits out of the band at a row inside it: F jumped into the band there (the ideal
    # speed-mode follower's velocity jumps at every sample), an instant out of it just before
    for k in rows[(np.abs(left[rows] - fd) > band) & (np.abs(force[rows] - fd) <= band)].tolist():
        extra.append((k, float(t[k]), len(extra), float(left[k]), int(piece[k])))
    extra.sort(key=lambda e: e[:3])
    ext_bad = [e for e in extra if e[1] >= t_fc and abs(e[3] - fd) > band]
    g = int(bad[-1]) if len(bad) else None
    if g is None and not ext_bad:
        return t_fc
    if ext_bad and (g is None or ext_bad[-1][0] > g):
        last = ext_bad[-1]
        nxt = [e for e in extra if e[0] == last[0] and e[1:3] > last[1:3]]
        succ_row = last[0]
        a = (last[1], last[3], last[4])
    else:
        nxt = [e for e in extra if e[0] == g + 1]
        succ_row = g + 1
        a = (float(t[g]), float(force[g]), int(piece[g]))
    if nxt:
        b = (nxt[0][1], nxt[0][3], nxt[0][4])
    elif succ_row < len(t):
        b = (float(t[succ_row]), float(force[succ_row]), int(piece[succ_row]))
    else:
        return None
    (ta, fa, sa), (tb, fb, sb) = a, b
    if sa == sb and tb > ta:
        sgn = 1.0 if fa > fd else -1.0
        return ref.crossing(sa, ta, tb, fa, fb, sgn, sgn * fd + band)
    return tb


def compare_runs(a, b, *, key: str = "force", t_from: float | None = None,
                 window: float | None = None, n: int = 20001) -> dict[str, float]:
    """RMS and largest difference of one output of two runs on a common dense grid.

    Parameters
    ----------
    a, b : SimResult
    key : str
        ``"x"``, ``"xdot"``, ``"force"``, ``"command"`` or ``"damping"``.
    t_from : float, optional
        Start of the comparison [s] (default: a's first contact, else 0).
    window : float, optional
        Length of the comparison [s] (default: to the end of the shorter run).
    n : int
        Grid points.

    Returns
    -------
    dict
        ``rms`` and ``max`` of the difference (units of ``key``).
    """
    if t_from is None:
        fc = [e.t for e in a.events if e.kind == "contact"]
        t_from = fc[0] if fc else 0.0
    t_to = min(a.t[-1], b.t[-1])
    if window is not None:
        t_to = min(t_to, t_from + window)
    t = np.linspace(t_from, t_to, n)[1:]
    d = a.sample(t)[key] - b.sample(t)[key]
    return {"rms": float(np.sqrt(np.mean(d * d))), "max": float(np.max(np.abs(d)))}
