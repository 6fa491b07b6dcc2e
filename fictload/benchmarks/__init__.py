"""Benchmarks behind ``scripts/bench_*.py`` and the records they write (an app layer)."""
