"""The goal line and the winner of each case.

Goal line (issue 12), per case and controller: 0 contact losses, peak <= max(1.1·F_d,
1.05·b_e·v_c), and a settling time (from first contact) <= ½ of the best fixed-damping
baseline "with the same peak": the shortest settling among the case's fixed-damping
reference runs (b_f scanned over :data:`REFERENCE_BF`, k_p2 as tuned) that have 0 losses,
settle, and meet the same peak bound. Where no reference run meets the bound the
settling clause has no reference; such cases are listed (``reference`` None) and the
clause is then taken as met by any run that settles.

Winner of a case: the lowest (goal not met, run failed, losses, peak over the bound,
settling time, RMS force error) — a controller that meets the goal beats one that does
not, then fewer losses, a lower peak excess and a shorter settling decide; where no run
settles (e.g. k_e = 1e2 N/m at 0.03 m/s, whose force cannot reach F_d in the window) the
RMS force error [N] decides. Runs equal in all of these (e.g. every controller of the
``-real`` class riding the 0.25 m/s² acceleration limit the same way) are a tie, written
``tie: a+b+…`` (in :data:`~semidamp.bench.cases.CONTESTANTS` order), and no one wins the case.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["REFERENCE_BF", "references", "goal_met", "score", "winners"]

#: b_f [N·s/m] of the fixed-damping reference scan of every case.
REFERENCE_BF = tuple(float(v) for v in np.logspace(0, 4, 9))


def _meets_peak_and_losses(row) -> bool:
    return bool(row.get("success")) and row.get("first_contact_s") is not None and row["contact_losses"] == 0 \
        and row["peak_force_N"] <= row["peak_bound_N"] * (1 + 1e-12)


def references(ref_rows) -> dict[str, float | None]:
    """Case id → the best settling time [s] of its qualifying fixed-damping reference runs (None if none)."""
    out: dict[str, float | None] = {}
    for r in ref_rows:
        best = out.get(r["case"])
        ok = _meets_peak_and_losses(r) and r.get("settling_time_s") is not None
        if ok and (best is None or r["settling_time_s"] < best):
            out[r["case"]] = r["settling_time_s"]
        else:
            out.setdefault(r["case"], None)
    return out


def goal_met(row, reference: float | None) -> bool:
    """The goal line for one run (see the module)."""
    if not _meets_peak_and_losses(row) or row.get("settling_time_s") is None:
        return False
    return reference is None or row["settling_time_s"] <= 0.5 * reference


def score(row) -> tuple:
    """The ordering key of a run within its case (lower wins)."""
    failed = not row.get("success") or row.get("first_contact_s") is None
    peak = row.get("peak_force_N")
    over = max(0.0, peak / row["peak_bound_N"] - 1.0) if peak is not None and math.isfinite(peak) else math.inf
    settle, rms = row.get("settling_time_s"), row.get("rms_force_error_N")
    return (not row.get("goal"), failed, row.get("contact_losses") or 0, round(over, 6),
            math.inf if settle is None else settle, math.inf if rms is None or not math.isfinite(rms) else rms)


def winners(rows, order) -> dict[str, str]:
    """Case id → the winning contestant, or ``tie: a+b`` (see the module)."""
    by_case: dict[str, list] = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    rank = {n: i for i, n in enumerate(order)}
    out = {}
    for case, rs in by_case.items():
        best = min(score(r) for r in rs)
        top = sorted((r["contestant"] for r in rs if score(r) == best), key=rank.__getitem__)
        out[case] = top[0] if len(top) == 1 else "tie: " + "+".join(top)
    return out
