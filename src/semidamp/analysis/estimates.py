"""The learner's figures: final estimates and when they converged, for a run or a log."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..results import as_log

__all__ = ["estimator_metrics", "K_TOL", "B_TOL"]

#: Convergence bands of the learner: |k̂ − k_e| <= 1 % k_e and |b̂ − b_e| <= 5 % b_e.
K_TOL, B_TOL = 0.01, 0.05


def _num(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _converged_after(t: np.ndarray, ok: np.ndarray) -> float | None:
    """First sample time after which ``ok`` holds to the end (None if it fails last)."""
    if len(t) == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])


def estimator_metrics(result, *, stiffness: float | None = None, damping: float | None = None) -> dict[str, Any]:
    """The learner's figures: final ``k``, ``b``, and ``converged_s``.

    Parameters
    ----------
    result : SimResult or log
        A simulation (its scenario gives the true k_e, b_e and the method), or
        anything :func:`~semidamp.results.as_log` accepts; a log without the columns
        ``k_hat, b_hat`` gives None for every figure.
    stiffness, damping : float, optional
        True k_e [N/m] and b_e [N·s/m] for a log (a simulation knows its own).

    Returns
    -------
    dict
        ``converged_s`` [s] is measured from first contact: the time after which
        |k̂ − k_e| <= 1 % k_e and |b̂ − b_e| <= 5 % b_e hold to the end (None if
        never). ``x_fd_converged_s`` is the same for |x_fd − F_d/k_e| <= 1 %. Absolute
        instants are ``converged_at_s`` and ``x_fd_converged_at_s``. For a known
        environment (``estimator.method = none``) k and b are the true values and the
        times are 0.
    """
    scn = getattr(result, "scenario", None)
    if scn is None or not hasattr(result, "est_t"):
        return _log_estimates(as_log(result), stiffness, damping)
    ke, be = scn.environment.stiffness, scn.environment.damping
    method = scn.estimator.method
    fc = [e.t for e in result.events if e.kind == "contact"]
    t_fc = result.segments[0].t0 if result.segments and result.segments[0].contact else (fc[0] if fc else None)
    if result.known_environment:
        return {"method": method, "k": ke, "b": be, "converged_s": 0.0, "converged_at_s": t_fc,
                "x_fd_converged_s": 0.0, "x_fd_converged_at_s": t_fc, "samples": 0}
    return _convergence(method, result.est_t, result.est_k, result.est_b, result.est_x_fd, ke, be,
                        result.force_desired, t_fc)


def _convergence(method, t, k, b, x_fd, ke, be, fd, t_fc) -> dict[str, Any]:
    out = {"method": method, "k": None, "b": None, "converged_s": None, "converged_at_s": None,
           "x_fd_converged_s": None, "x_fd_converged_at_s": None, "samples": int(len(t))}
    if len(t) == 0:
        return out
    out["k"], out["b"] = _num(k[-1]), _num(b[-1])
    if ke is None or be is None:
        return out
    ok = (np.abs(k - ke) <= K_TOL * ke) & (np.abs(b - be) <= B_TOL * be)
    flags = [("converged", ok)]
    if fd is not None and x_fd is not None:
        xfd = fd / ke
        flags.append(("x_fd_converged", np.abs(x_fd - xfd) <= K_TOL * xfd))
    for key, f in flags:
        at = _converged_after(t, f)
        out[f"{key}_at_s"] = at
        out[f"{key}_s"] = None if at is None or t_fc is None else at - t_fc
    return out


def _log_estimates(log, ke, be) -> dict[str, Any]:
    """estimator_metrics of a log: on its held k_hat, b_hat (and x_fd) columns."""
    contacts = [e.t for e in log.events if e.kind == "contact"]
    t_fc = float(log.t[0]) if len(log.t) and log.in_contact[0] else (contacts[0] if contacts else None)
    if not log.has_estimates:
        out = _convergence(None, np.zeros(0), None, None, None, ke, be, None, t_fc)
        out["samples"] = None
        return out
    return _convergence(None, log.t, log.k_hat, log.b_hat, log.x_fd, ke, be, log.force_desired, t_fc)
