"""Benchmarks: the project's own bench command measures speed; tests never time anything."""
