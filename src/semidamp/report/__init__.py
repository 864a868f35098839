"""Figures, claim records and the reproduction report."""
