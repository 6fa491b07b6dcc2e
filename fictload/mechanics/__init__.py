"""Mechanics on a model: external loads, inverse dynamics, constraint loads, statics, checks."""
