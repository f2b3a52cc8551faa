"""Studies over many runs: tuning, comparison, plant studies, sweeps, robustness."""
