"""Contact metrics in the spirit of python-control's ``step_info``.

Every figure is computed on the dense solution of a :class:`~semidamp.sim.SimResult`,
not read off its output grid: extrema are refined with a bounded Brent search, band
crossings with Brent's root finder, and integrals use Gauss–Legendre quadrature on
every grid interval (split where an integrand has a kink). Metrics use the physical
contact (x > 0), not the controller's mode.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar
from scipy.signal import find_peaks

from ..sim.result import Segment, SimResult, gauss_legendre

__all__ = ["contact_metrics", "estimator_metrics", "compare_runs", "METRIC_KEYS", "SETTLING_BAND",
           "K_TOL", "B_TOL"]

#: Convergence bands of the learner: |k̂ − k_e| <= 1 % k_e and |b̂ − b_e| <= 5 % b_e.
K_TOL, B_TOL = 0.01, 0.05

#: Keys every metrics dict has (values are float, int or None).
METRIC_KEYS = (
    "first_contact_s", "impact_velocity_mps", "peak_force_N", "post_impact_peak_N",
    "max_penetration_m", "overshoot_pct", "settling_time_s", "contact_losses", "airborne_s",
    "final_force_N", "rms_force_error_N", "energy_J",
    # extra figures used by the claim records
    "peak_time_s", "settled_at_s", "first_release_s", "last_contact_s",
)

#: Settling band, as a fraction of F_d.
SETTLING_BAND = 0.02
#: Extrema less prominent than this fraction of the signal scale are rounding noise.
PROMINENCE = 1e-9


def _num(v) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _refine_max(seg: Segment, key: str, ta: float, tb: float, sign: float = 1.0) -> tuple[float, float]:
    """(t, value) of the extremum of ``key`` inside [ta, tb] of one segment."""
    if tb <= ta:
        val = float(seg.sample(ta)[key][0])
        return ta, val

    def f(t):
        return -sign * float(seg.sample(t)[key][0])
    res = minimize_scalar(f, bounds=(ta, tb), method="bounded",
                          options={"xatol": 1e-12 * max(1.0, abs(tb)), "maxiter": 200})
    cands = [(ta, -f(ta)), (tb, -f(tb)), (float(res.x), -float(res.fun))]
    t, v = max(cands, key=lambda c: c[1])
    return t, sign * v


def _extrema(segs: list[Segment], key: str, scale: float, sign: float = 1.0) -> list[tuple[float, float]]:
    """Refined interior local maxima (sign=+1) or minima (sign=−1) over a run of segments.

    Candidates are grid peaks with a prominence above rounding noise
    (``PROMINENCE · scale``); each is refined on the dense solution of the segment(s)
    around it.
    """
    if not segs:
        return []
    ts = np.concatenate([s.t for s in segs])
    ys = np.concatenate([_grid(s, key) for s in segs])
    owner = np.concatenate([np.full(len(s.t), i) for i, s in enumerate(segs)])
    keep = np.ones(len(ts), bool)
    keep[1:] = np.diff(ts) > 0  # drop the duplicate point at segment joins
    ts, ys, owner = ts[keep], ys[keep], owner[keep]
    if len(ts) < 3:
        return []
    peaks, _ = find_peaks(sign * ys, prominence=PROMINENCE * scale)
    out = []
    for p in peaks:
        cands = []
        for o in sorted({int(owner[p - 1]), int(owner[p]), int(owner[p + 1])}):
            seg = segs[o]
            lo, hi = max(ts[p - 1], seg.t0), min(ts[p + 1], seg.t1)
            if hi >= lo:
                cands.append(_refine_max(seg, key, float(lo), float(hi), sign))
        out.append(max(cands, key=lambda c: sign * c[1]))
    return out


def _grid(seg: Segment, key: str) -> np.ndarray:
    x, v = seg.z[:, 0], seg.z[:, 1]
    held = seg.z[:, 2] if seg.law is None else None
    j = np.arange(len(seg.t)).clip(0, max(len(seg.t) - 2, 0))
    f, c, b = seg.outputs(seg.t, x, v, held, j)
    return {"x": x, "xdot": v, "force": f, "command": c, "damping": np.broadcast_to(b, x.shape)}[key]


def _phases(segs: list[Segment]) -> list[list[Segment]]:
    phases, cur = [], []
    for s in segs:
        if s.contact:
            cur.append(s)
        elif cur:
            phases.append(cur)
            cur = []
    if cur:
        phases.append(cur)
    return phases


def _integral(segs: list[Segment], integrand, t_from: float = -math.inf) -> float:
    """∫ integrand dt over segments (from ``t_from``), Gauss–Legendre per interval,
    with intervals split at the roots of the integrand's sign changes."""
    order = 5
    nodes, weights = gauss_legendre(order)
    total = 0.0
    for seg in segs:
        if seg.t1 <= t_from or len(seg.t) < 2:
            continue
        g = seg.gauss_nodes(order)
        vals, signed = integrand(g)
        sel = g["t"] >= t_from
        n_int = len(seg.t) - 1
        v = vals.reshape(n_int, order)
        w = g["w"].reshape(n_int, order)
        s = signed.reshape(n_int, order)
        ok = sel.reshape(n_int, order).all(axis=1)
        # intervals whose signed integrand changes sign get split at its roots
        gx = _grid_signed(seg, integrand)
        ends = np.column_stack([gx[:-1], s, gx[1:]])
        kink = (np.sign(ends).max(axis=1) > 0) & (np.sign(ends).min(axis=1) < 0)
        plain = ok & ~kink
        total += float((v[plain] * w[plain]).sum())
        for j in np.flatnonzero(~plain):
            ta, tb = max(float(seg.t[j]), t_from), float(seg.t[j + 1])
            if tb <= ta:
                continue
            total += _split_integral(seg, integrand, ta, tb, nodes, weights)
    return total


def _grid_signed(seg: Segment, integrand) -> np.ndarray:
    d = {k: _grid(seg, k) for k in ("x", "xdot", "force", "command")}
    d["t"] = seg.t
    return integrand(d)[1]


def _split_integral(seg: Segment, integrand, ta, tb, nodes, weights) -> float:
    def signed(t):
        d = seg.sample(t)
        return float(integrand(d)[1][0])
    probe = np.linspace(ta, tb, 9)
    sv = [signed(t) for t in probe]
    cuts = [ta]
    for a, b, fa, fb in zip(probe[:-1], probe[1:], sv[:-1], sv[1:]):
        if fa * fb < 0:
            cuts.append(brentq(signed, a, b, xtol=1e-15))
    cuts.append(tb)
    total = 0.0
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b <= a:
            continue
        d = seg.sample(a + nodes * (b - a))
        total += float((integrand(d)[0] * weights).sum() * (b - a))
    return total


def contact_metrics(result: SimResult) -> dict[str, Any]:
    """Named contact figures of a run (None where undefined).

    Parameters
    ----------
    result : SimResult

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
        after first contact) [N], ``energy_J`` (∫|F_c ẋ| dt) [J]; and the extras
        ``peak_time_s``, ``settled_at_s`` (absolute settling instant),
        ``first_release_s`` and ``last_contact_s`` (start of the final contact) [s].
    """
    out: dict[str, Any] = {k: None for k in METRIC_KEYS}
    segs = [s for s in result.segments if len(s.t) >= 1]
    fd = result.force_desired
    if not segs:
        return out
    t_end = segs[-1].t1
    out["final_force_N"] = _num(result.force[-1]) if len(result.force) else None
    out["energy_J"] = _num(_integral(segs, lambda d: (np.abs(d["command"] * d["xdot"]),
                                                       d["command"] * d["xdot"])))
    contacts = [e for e in result.events if e.kind == "contact"]
    releases = [e for e in result.events if e.kind == "release"]
    if segs[0].contact:
        t_fc, v_fc = segs[0].t0, float(segs[0].z[0, 1])
    elif contacts:
        t_fc, v_fc = contacts[0].t, contacts[0].xdot
    else:
        return out
    out["first_contact_s"] = t_fc
    out["impact_velocity_mps"] = v_fc
    after = [e for e in releases if e.t >= t_fc]
    out["contact_losses"] = len(after)
    out["first_release_s"] = after[0].t if after else None
    # start of the final contact phase, when the run ends in contact (None if airborne)
    out["last_contact_s"] = max([e.t for e in contacts], default=t_fc) if segs[-1].contact else None
    out["airborne_s"] = float(sum(s.t1 - s.t0 for s in segs if not s.contact and s.t0 >= t_fc))

    # ---- peaks (refined on the dense solution) ----
    phases = _phases(segs)
    fscale = max(fd, float(np.max(np.abs(result.force))) if len(result.force) else fd)
    best_t, best_f = None, -math.inf
    post: list[float] = []
    xmax = -math.inf
    for k, ph in enumerate(phases):
        fgrid = np.concatenate([_grid(s, "force") for s in ph])
        tgrid = np.concatenate([s.t for s in ph])
        i = int(np.argmax(fgrid))
        if fgrid[i] > best_f:
            best_t, best_f = float(tgrid[i]), float(fgrid[i])
        for t, f in _extrema(ph, "force", fscale):
            if f > best_f:
                best_t, best_f = t, f
            if t > t_fc:
                post.append(f)
        # a later re-contact's jump is a local maximum when F_e falls after it
        if ph[0].t0 > t_fc and len(fgrid) > 1 and fgrid[0] > fgrid[1]:
            post.append(float(fgrid[0]))
        xg = np.concatenate([_grid(s, "x") for s in ph])
        xmax = max(xmax, float(xg.max()))
        for _, xv in _extrema(ph, "x", max(abs(xmax), 1e-300)):
            xmax = max(xmax, xv)
    out["peak_force_N"] = _num(best_f)
    out["peak_time_s"] = best_t
    out["post_impact_peak_N"] = _num(max(post)) if post else None
    out["max_penetration_m"] = _num(xmax)
    out["overshoot_pct"] = _num((best_f - fd) / fd * 100.0)

    # ---- settling: last instant with |F_e − F_d| > band, refined ----
    band = SETTLING_BAND * fd
    later = [s for s in segs if s.t1 > t_fc or (s.t0 >= t_fc)]
    samples: list[tuple[float, float, int]] = []
    for si, s in enumerate(later):
        for t, f in zip(s.t, _grid(s, "force")):
            samples.append((float(t), float(f), si))
        if s.contact:
            for sign in (1.0, -1.0):
                samples += [(t, f, si) for t, f in _extrema([s], "force", fscale, sign)]
    samples.sort(key=lambda r: (r[0], r[2]))
    viol = [i for i, (t, f, _) in enumerate(samples) if t >= t_fc and abs(f - fd) > band]
    if not viol:
        out["settled_at_s"] = t_fc
    elif viol[-1] < len(samples) - 1:
        ta, fa, sa = samples[viol[-1]]
        tb, _, sb = samples[viol[-1] + 1]
        if sa == sb and tb > ta:
            seg = later[sa]
            sgn = 1.0 if fa > fd else -1.0

            def excess(t):
                return sgn * (float(seg.sample(t)["force"][0]) - fd) - band
            try:
                out["settled_at_s"] = brentq(excess, ta, tb, xtol=1e-14)
            except ValueError:
                out["settled_at_s"] = tb
        else:
            out["settled_at_s"] = tb
    if out["settled_at_s"] is not None:
        out["settling_time_s"] = out["settled_at_s"] - t_fc

    # ---- RMS force error after first contact ----
    span = t_end - t_fc
    if span > 0:
        sq = _integral(segs, lambda d: ((d["force"] - fd) ** 2, np.ones_like(d["force"])), t_from=t_fc)
        out["rms_force_error_N"] = _num(math.sqrt(max(sq, 0.0) / span))
    return out


def _converged_after(t: np.ndarray, ok: np.ndarray) -> float | None:
    """First sample time after which ``ok`` holds to the end (None if it fails last)."""
    if len(t) == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])


def estimator_metrics(result: SimResult) -> dict[str, Any]:
    """The learner's figures: final ``k``, ``b``, and ``converged_s``.

    ``converged_s`` [s] is measured from first contact: the time after which
    |k̂ − k_e| <= 1 % k_e and |b̂ − b_e| <= 5 % b_e hold to the end (None if never).
    ``x_fd_converged_s`` is the same for |x_fd − F_d/k_e| <= 1 %. Absolute instants
    are ``converged_at_s`` and ``x_fd_converged_at_s``. For a known environment
    (``estimator.method = none``) k and b are the true values and the times are 0.
    """
    scn = result.scenario
    ke, be = scn.environment.stiffness, scn.environment.damping
    method = scn.estimator.method
    fc = [e.t for e in result.events if e.kind == "contact"]
    t_fc = result.segments[0].t0 if result.segments and result.segments[0].contact else (fc[0] if fc else None)
    if result.known_environment:
        return {"method": method, "k": ke, "b": be, "converged_s": 0.0, "converged_at_s": t_fc,
                "x_fd_converged_s": 0.0, "x_fd_converged_at_s": t_fc, "samples": 0}
    out = {"method": method, "k": None, "b": None, "converged_s": None, "converged_at_s": None,
           "x_fd_converged_s": None, "x_fd_converged_at_s": None, "samples": int(len(result.est_t))}
    if len(result.est_t) == 0:
        return out
    out["k"], out["b"] = _num(result.est_k[-1]), _num(result.est_b[-1])
    ok = (np.abs(result.est_k - ke) <= K_TOL * ke) & (np.abs(result.est_b - be) <= B_TOL * be)
    xfd = result.force_desired / ke
    okx = np.abs(result.est_x_fd - xfd) <= K_TOL * xfd
    for key, flags in (("converged", ok), ("x_fd_converged", okx)):
        at = _converged_after(result.est_t, flags)
        out[f"{key}_at_s"] = at
        out[f"{key}_s"] = None if at is None or t_fc is None else at - t_fc
    return out


def compare_runs(a: SimResult, b: SimResult, *, key: str = "force", t_from: float | None = None,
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
