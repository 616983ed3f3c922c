"""Timing scripts (not tests): ``python -m benchmarks.bench`` (``make bench``) and ``benchmarks.compare_runs``."""
