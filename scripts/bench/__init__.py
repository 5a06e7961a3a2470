"""Benchmarks: each writes its section of BENCHMARKS.md (``--write``)."""
