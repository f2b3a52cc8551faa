"""Fractional operators, IO/FO PID controllers, SMC, mixer, trajectory, PSO tuner."""
