"""Optimal motion planning: tasks, B-spline transcription, the planner, its outputs and plots."""
