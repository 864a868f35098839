"""Claim records (``claims.toml``) and their computed verdicts."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

__all__ = ["Claim", "load_claims", "verdict", "COMPARATORS"]

COMPARATORS = ("approx", "eq", "le", "ge", "lt", "gt")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper.

    Parameters
    ----------
    id, figure, text : str
        Identifier, the figure it concerns, and the paper's words.
    scenario, metric : str
        Scenario to run and metric of :func:`semidamp.contact_metrics` to read.
    comparator : str
        One of :data:`COMPARATORS`.
    value : float or None
        Target value (when no ``reference``).
    tolerance : float
        Absolute tolerance in the metric's unit.
    reference : dict or None
        ``{"scenario", "metric", "factor"}``: the target is factor × that metric.
    per_method : bool
        Evaluate once per learning method (``estimator.method``) of the scenario.
    rtol : float
        Tolerance relative to the target, added to ``tolerance``.
    variants : list of str
        Scenario-name suffixes to evaluate the claim on as well (e.g. ``["-real"]``);
        the suffix applies to the claim's and the reference's scenario.
    """

    id: str
    figure: str
    text: str
    scenario: str
    metric: str
    comparator: str
    value: float | None = None
    tolerance: float = 0.0
    reference: dict | None = None
    per_method: bool = False
    rtol: float = 0.0
    variants: tuple = ()

    def __post_init__(self) -> None:
        if self.comparator not in COMPARATORS:
            raise ValueError(f"claim {self.id}: comparator={self.comparator!r} must be one of {COMPARATORS}")
        if (self.value is None) == (self.reference is None):
            raise ValueError(f"claim {self.id}: give exactly one of value and reference")
        if not self.tolerance >= 0:
            raise ValueError(f"claim {self.id}: tolerance={self.tolerance!r} must be >= 0")

    def scenarios(self) -> set[str]:
        """Every scenario the verdict needs."""
        return {self.scenario} | ({self.reference["scenario"]} if self.reference else set())

    def target(self, metrics: dict[str, dict[str, Any]]) -> float | None:
        """The number the metric is compared with."""
        if self.reference is None:
            return float(self.value)
        ref = metrics[self.reference["scenario"]].get(self.reference["metric"])
        return None if ref is None else float(self.reference.get("factor", 1.0)) * float(ref)

    def holds_for(self, measured: float | None, target: float | None) -> bool:
        """Whether a measured value satisfies the claim against a target."""
        if measured is None or target is None or not math.isfinite(measured):
            return False
        tol = self.tolerance + self.rtol * abs(target)
        return {
            "approx": abs(measured - target) <= tol,
            "eq": abs(measured - target) <= tol,
            "le": measured <= target + tol,
            "ge": measured >= target - tol,
            "lt": measured < target - tol,
            "gt": measured > target + tol,
        }[self.comparator]

    def distance(self, measured: float | None, target: float | None) -> float:
        """How far a measured value is from satisfying the claim (0 when it holds)."""
        if measured is None or target is None:
            return math.inf
        if self.holds_for(measured, target):
            return 0.0
        return abs(measured - target)


def load_claims() -> list[Claim]:
    """The claim records shipped with semidamp (variants expanded into their own records)."""
    text = resources.files(__package__).joinpath("claims.toml").read_text()
    out = []
    for rec in tomllib.loads(text)["claim"]:
        variants = tuple(rec.pop("variants", ()))
        out.append(Claim(**rec))
        for suf in variants:
            r = dict(rec, id=rec["id"] + suf, scenario=rec["scenario"] + suf)
            if r.get("reference"):
                r["reference"] = dict(r["reference"], scenario=r["reference"]["scenario"] + suf)
            out.append(Claim(**r))
    return out


def verdict(claim: Claim, metrics: dict[str, dict[str, Any]], *, method: str | None = None) -> dict[str, Any]:
    """Evaluate one claim on computed metrics (``{scenario: metrics}``); ``method``
    labels a per-method verdict."""
    measured = metrics[claim.scenario].get(claim.metric)
    target = claim.target(metrics)
    holds = claim.holds_for(measured, target)
    return {"id": claim.id if method is None else f"{claim.id} [{method}]", "method": method,
            "figure": claim.figure, "text": claim.text, "scenario": claim.scenario,
            "metric": claim.metric, "comparator": claim.comparator, "target": target,
            "tolerance": claim.tolerance, "measured": measured,
            "verdict": "holds" if holds else "fails"}
