"""The GPR survey: plan a survey scenario, its traces, their formats, geodesy."""
