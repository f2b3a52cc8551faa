"""Runs the graph: scenarios, runner, container, recorder, player, live view."""
