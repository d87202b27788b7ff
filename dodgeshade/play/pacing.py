"""The pacing record of a play session (`play --pacing FILE`): when each tick fell due, when the
loop stepped it, and when each frame was asked for and shown, in nanoseconds from the clock's
start. It judges the loop by its own times, whatever else the machine was doing: no tick
before its time, frames dropped rather than the game held back. The bench's play section
quotes its figures (`pacing_figures`)."""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass, field

from dodgeshade.outputs import FileKind
from dodgeshade.play.clock import NS

# --pacing replaces only an earlier pacing record (as_json's first key).
PACING_FILE = FileKind("a dodgeshade pacing record", lambda head: head.startswith(b'{"tick_rate": '))


@dataclass
class PacingLog:
    tick_rate: int
    ticks: list[tuple[int, int]] = field(default_factory=list)  # (fell due, stepped) of ticks 1, 2, ...
    frames: list[tuple[int, int, int]] = field(default_factory=list)  # (tick, asked for, shown)
    dropped: int = 0  # ticks skipped after stalls

    def as_json(self) -> str:
        return json.dumps(
            {"tick_rate": self.tick_rate, "dropped": self.dropped, "ticks": self.ticks, "frames": self.frames}
        )

    @classmethod
    def from_json(cls, text: str) -> PacingLog:
        data = json.loads(text)
        return cls(
            data["tick_rate"],
            [tuple(t) for t in data["ticks"]],
            [tuple(f) for f in data["frames"]],
            data["dropped"],
        )


def early_ticks(log: PacingLog) -> list[int]:
    """The ticks stepped before real time allowed: tick k (counted from the start) is never
    owed before k / tick_rate seconds, and stalls only make it later. Empty for a right loop;
    computed from the stepping times alone, not from the clock's own idea of when ticks fall due."""
    return [k for k, (_, stepped) in enumerate(log.ticks, 1) if stepped * log.tick_rate < k * NS]


def ticks_in_flight(log: PacingLog) -> int:
    """How many ticks were stepped while a frame was being drawn (asked for, not yet shown):
    the game going on without waiting for the renderer."""
    flights = [(asked, shown) for _, asked, shown in log.frames]
    return sum(1 for _, stepped in log.ticks if any(asked < stepped < shown for asked, shown in flights))


def _quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def pacing_figures(log: PacingLog) -> dict:
    """Per session: how late after falling due the ticks were stepped, and the intervals between
    frames shown (milliseconds: median, 90th percentile, largest), frames shown per second."""
    late = [(stepped - due) / 1e6 for due, stepped in log.ticks]
    shown = [s for _, _, s in log.frames]
    gaps = [(b - a) / 1e6 for a, b in zip(shown, shown[1:])]
    span = (shown[-1] - shown[0]) / NS if len(shown) > 1 else 0.0
    return {
        "ticks": len(log.ticks),
        "dropped": log.dropped,
        "tick_late_ms": {"median": statistics.median(late), "p90": _quantile(late, 0.9), "max": max(late)}
        if late
        else None,
        "frame_interval_ms": {"median": statistics.median(gaps), "p90": _quantile(gaps, 0.9), "max": max(gaps)}
        if gaps
        else None,
        "frames_per_s": (len(shown) - 1) / span if span else None,
    }
