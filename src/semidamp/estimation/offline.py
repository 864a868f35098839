"""A learner run offline over a recorded log, beside a whole-log fit and its identifiability.

``semidamp estimate`` replays a log's contact rows into an online learner and reports
its final state. Because an online state at the end of a log can disagree with what the
whole log says, it also reports the least-squares fit of F = k x + b ẋ over the same
rows, with per-parameter standard errors from the residuals, the condition number of
the (column-scaled) regressor, and warnings when a parameter is not identifiable on
the log (for instance b when ẋ carries no information).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["estimate_log", "whole_log_fit", "IDENTIFIABLE_CONDITION", "IDENTIFIABLE_RELATIVE_SE"]

#: A regressor whose scaled condition number is above this identifies k and b only together.
IDENTIFIABLE_CONDITION = 1e6
#: A parameter whose standard error is above this fraction of its value is not identified.
IDENTIFIABLE_RELATIVE_SE = 0.5


def whole_log_fit(x: np.ndarray, xdot: np.ndarray, force: np.ndarray) -> dict:
    """Least squares of F = k x + b ẋ over all given rows.

    Returns
    -------
    dict
        ``k`` [N/m], ``b`` [N·s/m], their standard errors ``k_se``, ``b_se`` (None with
        fewer than three rows), ``condition_number`` of the column-scaled regressor
        (inf when a column is zero) and ``residual_rms_N``; all None without rows.
    """
    n = len(x)
    out = {"k": None, "b": None, "k_se": None, "b_se": None, "condition_number": None, "residual_rms_N": None,
           "rows": n}
    if n == 0:
        return out
    X = np.column_stack([x, xdot])
    norms = np.linalg.norm(X, axis=0)
    if not (norms > 0).all():
        out["condition_number"] = math.inf
        j = int(np.argmax(norms))                       # fit the one informative column alone
        if norms[j] > 0:
            coef = float(X[:, j] @ force / (norms[j] ** 2))
            out["k" if j == 0 else "b"] = coef
        return out
    sv = np.linalg.svd(X / norms, compute_uv=False)
    out["condition_number"] = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    theta, *_ = np.linalg.lstsq(X, force, rcond=None)
    res = force - X @ theta
    out["k"], out["b"] = float(theta[0]), float(theta[1])
    out["residual_rms_N"] = float(np.sqrt(np.mean(res * res)))
    if n > 2 and math.isfinite(out["condition_number"]):
        s2 = float(res @ res) / (n - 2)
        cov = s2 * np.linalg.inv(X.T @ X)
        out["k_se"], out["b_se"] = float(math.sqrt(max(cov[0, 0], 0.0))), float(math.sqrt(max(cov[1, 1], 0.0)))
    return out


def _warnings(fit: dict, online: dict, constraints: dict | None = None) -> list[str]:
    w = []
    if constraints is not None and (constraints["k_active"] or constraints["b_active"]):
        held = " and ".join(n for n, on in ((f"k ≥ k_min = {constraints['k_min']:g} N/m", constraints["k_active"]),
                                            ("b ≥ 0", constraints["b_active"])) if on)
        w.append(f"the learner's final estimate is held by its bound {held} (the data pull it outside the "
                 f"physical set; {constraints['projected_updates']} updates were projected)")
    if fit["rows"] < 3:
        w.append(f"only {fit['rows']} contact rows: k and b are not identifiable")
        return w
    cond = fit["condition_number"]
    if cond is None or not math.isfinite(cond) or cond > IDENTIFIABLE_CONDITION:
        w.append(f"regressor condition number {cond:.3g}: x and ẋ are (nearly) proportional on this log, so k "
                 "and b are not separately identifiable")
    for p, unit in (("k", "N/m"), ("b", "N·s/m")):
        v, se = fit[p], fit[f"{p}_se"]
        if v is None or se is None:
            continue
        if se > IDENTIFIABLE_RELATIVE_SE * max(abs(v), 1e-300):
            w.append(f"{p} is not identifiable on this log: {p} = {v:.4g} ± {se:.2g} {unit}")
    k_on, k_fit = online.get("k"), fit["k"]
    if k_on is not None and k_fit is not None and fit["k_se"] is not None:
        if abs(k_on - k_fit) > max(3 * fit["k_se"], 0.15 * abs(k_fit)):
            w.append(f"the online state at the end of the log (k = {k_on:.4g} N/m) disagrees with the whole-log "
                     f"fit (k = {k_fit:.4g} ± {fit['k_se']:.2g} N/m)")
    return w


def estimate_log(log, method: str, *, contact_force: float | None = None, all_rows: bool = False,
                 k_min: float | None = None) -> dict:
    """Replay a log's contact rows into the learner ``method`` and fit the whole log.

    Parameters
    ----------
    log : Log
    method : str
        One of :data:`~semidamp.estimation.LEARNING_METHODS`.
    contact_force : float or None
        Rows with force > this [N] are contact; default: rows with x > 0.
    all_rows : bool
        Use every row (a bilateral spring bench without contact gating).
    k_min : float or None
        The learner's lower bound of k [N/m]; None: the default ``estimator.k_min``.

    Returns
    -------
    dict
        ``method``, the learner's final ``k``, ``b``, ``converged_s`` (from the first
        contact row to the first update the learner reported converged, None if never),
        ``samples_used`` (rows it accepted), ``rows_rejected`` (contact rows it refused:
        non-finite or |value| ≥ 1e100), ``fit`` (:func:`whole_log_fit` over the same
        rows), ``constraints`` (the learner's bounds and their activity: ``k_min``,
        ``k_active``, ``b_active`` at the end, ``projected_updates``), ``warnings`` and
        ``history`` [(t, k, b)].
    """
    from . import make_estimator
    if contact_force is not None and not math.isfinite(contact_force):
        raise ValueError(f"--contact-force={contact_force!r}: must be a finite force [N]")
    t, x, v, f = log.t, log.x, log.xdot, log.force
    if all_rows:
        rows = np.ones(len(t), dtype=bool)
    else:
        rows = f > contact_force if contact_force is not None else x > 0.0
    est = make_estimator(method) if k_min is None else make_estimator(method, k_min=k_min)
    hist, converged_at = [], None
    for ti, xi, vi, fi in zip(t[rows].tolist(), x[rows].tolist(), v[rows].tolist(), f[rows].tolist()):
        e = est.update(xi, vi, fi)
        hist.append((ti, e.k, e.b))
        if e.converged and converged_at is None:
            converged_at = ti
    e = est.estimate
    used = e.n_updates
    first = float(t[rows][0]) if rows.any() else None
    online = {"k": e.k if used else None, "b": e.b if used else None}
    ok = rows & (np.abs(x) < 1e100) & (np.abs(v) < 1e100) & (np.abs(f) < 1e100)
    fit = whole_log_fit(x[ok], v[ok], f[ok])
    return {"method": method, **online,
            "converged_s": None if converged_at is None else converged_at - first,
            "samples_used": used, "rows_rejected": int(rows.sum()) - used, "fit": fit,
            "constraints": est.constraints, "warnings": _warnings(fit, online, est.constraints), "history": hist}
