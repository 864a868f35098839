"""Analysis of simulation results: contact metrics (and, later, stability)."""

from .metrics import METRIC_KEYS, SETTLING_BAND, contact_metrics

__all__ = ["contact_metrics", "METRIC_KEYS", "SETTLING_BAND"]
