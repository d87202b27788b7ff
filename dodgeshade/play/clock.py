"""Fixed simulation ticks against wall time.

The simulation advances in whole ticks at `tick_rate` per second of wall time: the caller
asks how many ticks are due now and steps exactly that many. Time is kept in integer
nanoseconds and ticks are counted from an origin (tick k is due at origin + k / tick_rate),
so no rounding accumulates however long a session runs. When more ticks are due than
`max_catch_up` (the window stalled: a slow frame, a dragged window, a suspended process),
the excess is dropped and the origin moves forward, so a stall costs game time once instead
of making the loop spiral trying to catch up.
"""

from __future__ import annotations

NS = 1_000_000_000


class FixedStepClock:
    def __init__(self, tick_rate: int, max_catch_up: int | None = None):
        if tick_rate < 1:
            raise ValueError("tick_rate must be at least 1")
        self.tick_rate = tick_rate
        # A quarter of a second of ticks by default: enough to ride out a slow frame.
        self.max_catch_up = max_catch_up if max_catch_up is not None else max(1, tick_rate // 4)
        self.origin_ns: int | None = None
        self.ticks = 0  # ticks handed out since the origin
        self.dropped = 0  # ticks skipped because of stalls (never simulated)
        self.due_log: list[int] | None = None  # a list to get the instant each tick handed out fell due

    def start(self, now_ns: int) -> None:
        self.origin_ns = now_ns
        self.ticks = 0

    def due(self, now_ns: int) -> int:
        """How many ticks to step now (0 or more, at most `max_catch_up`)."""
        if self.origin_ns is None:
            raise RuntimeError("the clock has not been started")
        owed = (now_ns - self.origin_ns) * self.tick_rate // NS - self.ticks
        if owed <= 0:
            return 0
        if owed > self.max_catch_up:
            self.dropped += owed - self.max_catch_up
            self._log_due(self.max_catch_up)
            # Restart the count so that the last tick handed out is due exactly now-ish.
            self.origin_ns = now_ns
            self.ticks = 0
            return self.max_catch_up
        self._log_due(owed)
        self.ticks += owed
        return owed

    def _log_due(self, count: int) -> None:
        if self.due_log is not None:
            self.due_log += [self.origin_ns + -(-(self.ticks + k) * NS // self.tick_rate) for k in range(1, count + 1)]

    def next_due_ns(self) -> int:
        """When the next tick falls due (for sleeping until then)."""
        if self.origin_ns is None:
            raise RuntimeError("the clock has not been started")
        # Smallest t with (t - origin) * rate // NS >= ticks + 1.
        return self.origin_ns + -(-(self.ticks + 1) * NS // self.tick_rate)
