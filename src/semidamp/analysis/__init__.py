"""Analysis of simulation results: contact metrics (and, later, stability)."""

from .metrics import B_TOL, K_TOL, METRIC_KEYS, SETTLING_BAND, compare_runs, contact_metrics, estimator_metrics

__all__ = ["contact_metrics", "estimator_metrics", "compare_runs", "METRIC_KEYS", "SETTLING_BAND",
           "K_TOL", "B_TOL"]
