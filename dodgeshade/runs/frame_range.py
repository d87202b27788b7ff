"""Which frames a run renders: frame k shows the state after k * ticks_per_frame ticks."""

from __future__ import annotations

import re

from dodgeshade.config.keys import MAX_FRAME_SIDE, MIN_FRAME_SIDE
from dodgeshade.errors import UserError

SIZE_RE = re.compile(r"^(\d+)x(\d+)$")


def frame_count(ticks: int, ticks_per_frame: int) -> int:
    return ticks // ticks_per_frame


def parse_frames(text: str | None, count: int, source: str) -> range:
    """START:STOP[:STEP] over the run's frames 0 .. count-1, as a Python slice (STOP exclusive, either
    end may be left out or counted from the end when negative), except that an end beyond the run
    is an error rather than clipped, and STEP must be positive."""
    if text is None:
        frames = range(count)
    else:
        parts = text.split(":")
        if len(parts) not in (2, 3) or not all(re.fullmatch(r"-?\d*", p) and p != "-" for p in parts):
            raise UserError(f"--frames must be START:STOP or START:STOP:STEP with whole numbers, found {text!r}.")
        step = int(parts[2]) if len(parts) == 3 and parts[2] else 1
        if step < 1:
            raise UserError(f"--frames {text}: the step must be at least 1 (frames are rendered in order).")
        start = _frame_end(parts[0], 0, count, text, source)
        stop = _frame_end(parts[1], count, count, text, source)
        frames = range(start, stop, step)
    if len(frames) == 0:
        raise UserError(f"the frame range {text or '(all)'} is empty; the run has {count} frames (from {source}).")
    return frames


def _frame_end(part: str, default: int, count: int, text: str, source: str) -> int:
    """One end of a frame range: empty for `default`, negative counted from the end of the run."""
    if not part:
        return default
    value = int(part)
    resolved = count + value if value < 0 else value
    if not 0 <= resolved <= count:
        raise UserError(
            f"--frames {text}: {value} lies outside the run: the run has {count} frames (0 to {count - 1}, from "
            f"{source}), so the ends go from {-count} to {count}. Change the range or make the run longer."
        )
    return resolved


def parse_size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT, each side in the range render.width and render.height allow."""
    match = SIZE_RE.match(text.strip().lower())
    if not match:
        raise UserError(f"--size must be WIDTHxHEIGHT in pixels (e.g. 640x480), found {text!r}.")
    width, height = int(match.group(1)), int(match.group(2))
    if not (MIN_FRAME_SIDE <= width <= MAX_FRAME_SIDE and MIN_FRAME_SIDE <= height <= MAX_FRAME_SIDE):
        raise UserError(f"--size {text}: each side must be from {MIN_FRAME_SIDE} to {MAX_FRAME_SIDE} pixels.")
    return width, height
