"""A Ctrl-C that is never lost in a loop that calls into GL.

Python raises KeyboardInterrupt wherever the main thread is running Python code when SIGINT
arrives. That includes a ctypes callback: PyOpenGL 4 checks GL errors through a debug callback
that Mesa calls during GL calls, and an exception raised inside a callback is printed
("Exception ignored on calling ctypes callback function") and dropped. The signal is then
gone: a render goes on to its last frame (seen in `bench --only interrupt`: 2 of 19
interrupted 2-worker renders wrote 440 more frames). Inside `InterruptGuard` the signal is
also recorded, the dropped exception is not printed, and `check()`, called between frames,
raises it again: the loop stops after the frame in flight at the latest.
"""

from __future__ import annotations

import signal
import sys
import threading


class InterruptGuard:
    """`start()` before a loop in the main thread, `check()` in it, `stop()` after. Elsewhere,
    or where SIGINT is not Python's default handler (ignored, or someone else's), it leaves
    the signal alone and `check()` never raises."""

    def __init__(self):
        self.interrupted = False
        self._previous_handler = None
        self._previous_hook = None

    def start(self) -> InterruptGuard:
        owned = threading.current_thread() is threading.main_thread()
        if owned and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous_handler = signal.signal(signal.SIGINT, self._on_signal)
            self._previous_hook = sys.unraisablehook
            sys.unraisablehook = self._on_unraisable
        return self

    def _on_signal(self, signum, frame):
        self.interrupted = True
        raise KeyboardInterrupt

    def _on_unraisable(self, unraisable) -> None:
        if not (self.interrupted and isinstance(unraisable.exc_value, KeyboardInterrupt)):
            self._previous_hook(unraisable)

    def check(self) -> None:
        """Raise the interrupt that a callback swallowed, if there was one."""
        if self.interrupted:
            raise KeyboardInterrupt

    def stop(self) -> None:
        if self._previous_handler is not None:
            signal.signal(signal.SIGINT, self._previous_handler)
            sys.unraisablehook = self._previous_hook
            self._previous_handler = self._previous_hook = None
