"""Nonlinear and quadratic programming solvers; they know nothing of robots."""
