"""Scenarios: the YAML schema, its layering and the safe expressions of initial fields."""
