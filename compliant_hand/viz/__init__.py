"""Visualisation: result figures (matplotlib); meshcat viewer to come (viz extra)."""
