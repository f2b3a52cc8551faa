"""Bags in, results out: series, summary, metrics, report, figures, offline replay."""
