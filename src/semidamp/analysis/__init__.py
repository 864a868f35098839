"""Analysis: contact and learner metrics of results, and stability of scenarios."""

from .metrics import B_TOL, K_TOL, METRIC_KEYS, SETTLING_BAND, compare_runs, contact_metrics, estimator_metrics
from .stability import paper_conditions, stability

__all__ = ["contact_metrics", "estimator_metrics", "compare_runs", "stability", "paper_conditions",
           "METRIC_KEYS", "SETTLING_BAND", "K_TOL", "B_TOL"]
