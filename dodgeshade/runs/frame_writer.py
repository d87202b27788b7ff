"""Frame files written while the next frame renders: zlib releases the GIL, so a small pool of
writer threads encodes and writes frame k while frame k+1 renders. The queue is bounded, so a
slow disk slows rendering down instead of filling memory."""

from __future__ import annotations

import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from dodgeshade.image_files import encoder

MAX_PENDING = 4  # frames handed to the writer and not yet done: all a Ctrl-C lets finish


class FrameWriter:
    """Encodes and writes frames on `threads` threads; `done` is called in frame order."""

    def __init__(
        self, write, done, level: int = 1, threads: int = 2, max_pending: int = MAX_PENDING, image_format: str = "png"
    ):
        self.write, self.done = write, done
        self.encode = encoder(image_format, level)
        self.pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="png")
        self.pending: deque[tuple[Future, object]] = deque()
        self.max_pending = max_pending

    def _job(self, index: int, rgb: np.ndarray) -> float:
        started = time.perf_counter()
        self.write(index, self.encode(rgb))
        return (time.perf_counter() - started) * 1e3

    def submit(self, index: int, rgb: np.ndarray, context) -> None:
        self.pending.append((self.pool.submit(self._job, index, rgb), context))
        while len(self.pending) > self.max_pending or (self.pending and self.pending[0][0].done()):
            self._complete_one()

    def _complete_one(self) -> None:
        future, context = self.pending.popleft()
        self.done(context, future.result())

    def close(self) -> None:
        try:
            while self.pending:
                self._complete_one()
        finally:
            self.pool.shutdown(wait=True)

    def abandon(self) -> None:
        for future, _ in self.pending:
            future.cancel()
        self.pool.shutdown(wait=True)
        self.pending.clear()
