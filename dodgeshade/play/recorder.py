"""Writing the input script of a session live, so that a crash loses at most the last half
second and leaves a file every reader accepts.

The file is the format `dodgeshade.inputs.script` reads (the same bytes `ScriptWriter`
writes for the same run; a test checks this). It appears under its name at the first flush
(the header and tick 0's checkpoint, renamed into place), so it is never seen empty or
half-written, and a previous file of that name stays until then. Lines are kept in memory
and written only at a flush, as whole lines in one write, so the file never ends in half a
line. A flush happens every `flush_every` ticks (half a second of play by default) and at
the end; each flush ends with a checkpoint at its tick, so what is on disk is always a
complete recording of the first T ticks. The header's zero-padded tick count is rewritten in place before the lines
are appended (each step fsynced): if the process dies between the two, the header covers a
few ticks the body has no events for, which still reads and replays (keys held as they
were, no checkpoint there); the other order would leave events past the header's count,
which the reader rejects.
"""

from __future__ import annotations

import os
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.inputs.script import TICKS_DIGITS, checkpoint_line, event_line, header_text
from dodgeshade.outputs.atomic import partial_name
from dodgeshade.sim.state import GameState, state_hash


class LiveRecorder:
    def __init__(
        self,
        path: str | Path,
        *,
        config_sha256: str,
        seed: int,
        checkpoint_every: int,
        flush_every: int,
        config_path: str | None = None,
        source: str | None = "play",
        config_json: str | None = None,
    ):
        if checkpoint_every < 1 or flush_every < 1:
            raise ValueError("checkpoint_every and flush_every must be at least 1")
        self.path = Path(path)
        self.checkpoint_every = checkpoint_every
        self.flush_every = flush_every
        self._header = dict(
            config_sha256=config_sha256,
            seed=seed,
            checkpoint_every=checkpoint_every,
            config_path=config_path,
            source=source,
            config_json=config_json,
        )
        # Byte offset of the tick count's digits (the header is ASCII up to there).
        self._ticks_offset = len(header_text(**self._header, ticks=0).split("\nticks ")[0]) + len("\nticks ")
        self._lines: list[str] = []
        self._on_disk = False  # the header has been written
        self._last_check = -1  # tick of the last checkpoint line
        self.flushed_ticks = None  # the tick count on disk after the last flush
        # Written under a temporary name until the first flush, so that the file never
        # appears empty or half-headed (and a previous take stays until the new one starts).
        self._partial = partial_name(self.path)
        try:
            self._fd = os.open(self._partial, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as exc:
            raise UserError(f"cannot write the recording: {exc.strerror}.", path=self.path) from None
        self.closed = False

    def start(self, state: GameState) -> None:
        """The initial state's checkpoint, written at once: from here on the file is valid."""
        self._checkpoint(state)
        self.flush(state.tick)

    def events(self, tick: int, press: int, release: int, taps: int) -> None:
        line = event_line(tick, press, release, taps)
        if line:
            self._lines.append(line)

    def stepped(self, state: GameState) -> None:
        """After each step: a checkpoint every `checkpoint_every` ticks, a flush every `flush_every`."""
        tick = state.tick
        if tick % self.checkpoint_every == 0:
            self._checkpoint(state)
        if tick % self.flush_every == 0:
            self._checkpoint(state)
            self.flush(tick)

    def close(self, state: GameState) -> None:
        """The final checkpoint and flush. Safe to call twice."""
        if self.closed:
            return
        try:
            self._checkpoint(state)
            self.flush(state.tick)
        finally:
            self.closed = True
            os.close(self._fd)

    def _checkpoint(self, state: GameState) -> None:
        if state.tick != self._last_check:
            self._lines.append(checkpoint_line(state.tick, state_hash(state)))
            self._last_check = state.tick

    def flush(self, ticks: int) -> None:
        """Put everything recorded so far on disk, the header saying `ticks`."""
        if self.flushed_ticks == ticks and not self._lines:
            return
        try:
            if self._on_disk:
                os.pwrite(self._fd, f"{ticks:0{TICKS_DIGITS}d}".encode("ascii"), self._ticks_offset)
                os.fsync(self._fd)
                data = "".join(self._lines)
            else:
                data = header_text(**self._header, ticks=ticks) + "".join(self._lines)
            _write_all(self._fd, data.encode("utf-8"))
            os.fsync(self._fd)
            if not self._on_disk:
                os.replace(self._partial, self.path)  # the fd keeps writing to it under its name
                _fsync_folder(self.path.parent)
        except OSError as exc:
            raise UserError(f"cannot write the recording: {exc.strerror}.", path=self.path) from None
        self._on_disk = True
        self._lines.clear()
        self.flushed_ticks = ticks


def _fsync_folder(folder: Path) -> None:
    """Make a rename in `folder` durable."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        written = os.write(fd, view)
        view = view[written:]
