"""Scenarios, the slung CLI, graph runner, recorder, player and report."""
