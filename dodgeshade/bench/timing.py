"""Repeated timing with medians and ranges; benchmarks interleave what they compare."""

from __future__ import annotations

import statistics
import time
from contextlib import contextmanager
from dataclasses import dataclass

_listener = None  # while the bench runs: told the name of each case as it starts (its progress line)


@contextmanager
def cases_announced_to(listener):
    global _listener
    _listener, before = listener, _listener
    try:
        yield
    finally:
        _listener = before


def announce(case: str) -> None:
    if _listener is not None:
        _listener(case)


@dataclass
class Timing:
    name: str
    samples: list[float]  # seconds per repetition
    unit_count: int  # work items per repetition (ticks, frames)

    @property
    def median(self) -> float:
        return statistics.median(self.samples)

    def rate(self) -> float:
        """Work items per second at the median."""
        return self.unit_count / self.median

    def rate_range(self) -> tuple[float, float]:
        return self.unit_count / max(self.samples), self.unit_count / min(self.samples)

    def as_dict(self) -> dict:
        lo, hi = self.rate_range()
        return {
            "name": self.name,
            "samples_s": self.samples,
            "units": self.unit_count,
            "median_s": self.median,
            "rate_median": self.rate(),
            "rate_min": lo,
            "rate_max": hi,
        }


def interleaved(cases: dict, repeats: int, unit_count: dict) -> dict[str, Timing]:
    """Time each case `repeats` times, round-robin, so that machine noise hits all alike."""
    samples = {name: [] for name in cases}
    for round_ in range(repeats):
        for name, run in cases.items():
            announce(f"{name}, round {round_ + 1} of {repeats}")
            started = time.perf_counter()
            run()
            samples[name].append(time.perf_counter() - started)
    return {name: Timing(name, s, unit_count[name]) for name, s in samples.items()}


def run_child(module: str, *args: str, timeout: float = 3600) -> dict:
    """Run `python -m module args` (a benchmark that needs a process of its own: a GL platform,
    a fresh heap) and return the JSON its last line printed; {"error": ...} if it failed."""
    import json
    import subprocess
    import sys

    announce(f"{module.rsplit('.', 1)[-1]} {' '.join(args)} (a child process)".replace("  ", " "))
    done = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        return {"error": done.stderr.strip()[-500:] or f"exit status {done.returncode}"}
    return json.loads(done.stdout.strip().splitlines()[-1])
