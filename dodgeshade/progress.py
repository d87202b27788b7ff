"""Progress of long commands, always on stderr (stdout carries results only).

In a terminal: a tqdm bar with the count, the rate and the time left. Elsewhere (a CI log, a
pipe, a file) a bar would be one endless line of carriage returns, so instead one plain line
every PLAIN_EVERY seconds and one at the end. `quiet` silences both.

tqdm rather than rich: it installs in 0.7 MB with no dependencies against rich's 14 MB (with
pygments and markdown-it), imports a little faster, and a bar is all these commands need
(measurements in docs/watching.md). It is imported only when a line or bar is drawn."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable

PLAIN_EVERY = 5.0  # seconds between plain lines
BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} {unit} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


def is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class Progress:
    """`done` of `total` things (`unit`, e.g. "frames") under `label`. `initial` are done
    before this command started (a resumed render): they count in the total, not in the rate.
    `note` is what is being done now (a bench case, a batch job's folder). With `heartbeat`,
    plain lines keep coming while nothing is counted (steps that last minutes)."""

    def __init__(
        self,
        label: str,
        total: int,
        *,
        unit: str = "frames",
        quiet: bool = False,
        stream=None,
        initial: int = 0,
        every: float = PLAIN_EVERY,
        clock=time.monotonic,
        heartbeat: bool = False,
    ):
        self.label, self.total, self.initial = label, total, initial
        self.unit = unit.strip() or "items"
        self.stream = stream if stream is not None else sys.stderr
        self.mode = "off" if quiet else ("bar" if is_terminal(self.stream) else "plain")
        self.every, self.clock = every, clock
        self.done = initial
        self.note = ""
        self.started = clock()
        self.last_line = self.started
        self.last_shown = None  # (done, note) of the last plain line
        self.closed = False
        self._lock = threading.Lock()
        self._bar = None
        self._stop = None
        if self.mode == "bar":
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                initial=initial,
                desc=label,
                unit=self.unit,
                file=self.stream,
                bar_format=BAR_FORMAT,
                dynamic_ncols=True,
                leave=True,
            )
        elif self.mode == "plain" and heartbeat:
            self._stop = threading.Event()
            threading.Thread(target=self._beat, daemon=True).start()

    def line(self) -> str:
        """The plain line for where things stand now: count, share, rate, elapsed, time left."""
        from tqdm import tqdm

        elapsed = self.clock() - self.started
        counted = self.done - self.initial
        rate = counted / elapsed if elapsed > 0 and counted > 0 else None
        if rate is None:
            speed, left = f"? {self.unit}/s", "?"
        else:
            one = self.unit[:-1] if self.unit.endswith("s") else self.unit
            speed = f"{rate:.1f} {self.unit}/s" if rate >= 1 else f"{1 / rate:.1f} s per {one}"
            left = tqdm.format_interval((self.total - self.done) / rate)
        share = f"{100 * self.done / self.total:.0f}%" if self.total else "100%"
        text = (
            f"{self.label}: {self.done}/{self.total} {self.unit} ({share}), {speed}, "
            f"{tqdm.format_interval(elapsed)} elapsed, {left} to go"
        )
        return text + (f"; {self.note}" if self.note else "")

    def update(self, done: int) -> None:
        """`done` things are finished (a count, not an increment)."""
        with self._lock:
            self.done = min(done, self.total)
            if self.mode == "bar":
                self._bar.n = self.done
                self._bar.refresh()
            elif self.mode == "plain" and self.clock() - self.last_line >= self.every:
                self._emit()

    def advance(self, count: int = 1) -> None:
        self.update(self.done + count)

    def describe(self, note: str) -> None:
        """What is being done now; shown beside the count."""
        with self._lock:
            self.note = note
            if self.mode == "bar":
                self._bar.set_postfix_str(note)
            elif self.mode == "plain" and self.clock() - self.last_line >= self.every:
                self._emit()

    def close(self, failed: bool = False) -> None:
        """The last line (plain), or the finished bar. Safe to call twice. A run that `failed`
        gets no last plain line: its error message is what follows."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
            if self._stop is not None:
                self._stop.set()
            if self.mode == "bar":
                self._bar.n = self.done
                self._bar.close()
            elif self.mode == "plain" and not failed and self.last_shown != (self.done, self.note):
                self._emit()

    def _emit(self) -> None:
        self.last_line = self.clock()
        self.last_shown = (self.done, self.note)
        print(self.line(), file=self.stream, flush=True)

    def _beat(self) -> None:
        while not self._stop.wait(self.every):
            with self._lock:
                if not self.closed and self.clock() - self.last_line >= self.every:
                    self._emit()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        self.close(failed=kind is not None)


MakeProgress = Callable[..., "Progress"]  # (total, initial=0) -> a Progress: what reporter() returns


def reporter(label: str, quiet: bool = False, unit: str = "frames", **options) -> MakeProgress:
    """A `make_progress(total, initial=0)` for library functions that make their own Progress
    once they know how much there is to do (their `make_progress` parameter)."""

    def make(total: int, initial: int = 0) -> Progress:
        return Progress(label, total, unit=unit, quiet=quiet, initial=initial, **options)

    return make
