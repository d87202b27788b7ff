"""A Ctrl-C that is never lost in a loop that calls into GL.

Python raises KeyboardInterrupt wherever the main thread is running Python code when SIGINT
arrives, and two such places are inside ctypes, which PyOpenGL calls GL through:

- a callback: PyOpenGL 4 checks GL errors through a debug callback that Mesa calls during GL
  calls; an exception raised there is printed ("Exception ignored on calling ctypes callback
  function") and dropped, the signal is gone, and a render went on to its last frame (2 of 11
  interrupted 2-worker renders in `bench --only interrupt` wrote 440 more frames);
- an argument's conversion (a numpy array's pointer): ctypes turns the exception into
  `ctypes.ArgumentError("argument 4: KeyboardInterrupt")`, which ended a render as an
  internal error, exit 3 (1 of 25 interrupted serial renders).

Inside `InterruptGuard` the signal is also recorded and a dropped KeyboardInterrupt is not
printed; `check()` raises it again. Called between frames, the loop stops after the frame in
flight at the latest; called where an exception is handled, it says what that exception was.
"""

from __future__ import annotations

import signal
import sys
import threading


class _Caught:
    """What the installed handler saw, shared by nested guards (the command's, a loop's)."""

    signal = False
    previous = None  # (handler, unraisablehook) the outermost guard replaced


def _on_signal(signum, frame):
    _Caught.signal = True
    raise KeyboardInterrupt


def _on_unraisable(unraisable) -> None:
    if not (_Caught.signal and isinstance(unraisable.exc_value, KeyboardInterrupt)):
        _Caught.previous[1](unraisable)


class InterruptGuard:
    """`start()` before a command or a loop in the main thread, `check()` in it, `stop()`
    after; guards nest (the command line's holds every command, render_shard's its loop).
    Elsewhere, or where SIGINT is not Python's default handler (ignored, or someone else's),
    it leaves the signal alone and never reports one."""

    def __init__(self):
        self.active = self.outermost = False

    def start(self) -> InterruptGuard:
        if threading.current_thread() is threading.main_thread():
            handler = signal.getsignal(signal.SIGINT)
            if handler is signal.default_int_handler:
                _Caught.signal, _Caught.previous = False, (handler, sys.unraisablehook)
                signal.signal(signal.SIGINT, _on_signal)
                sys.unraisablehook = _on_unraisable
                self.active = self.outermost = True
            elif handler is _on_signal:
                self.active = True
        return self

    @property
    def interrupted(self) -> bool:
        return self.active and _Caught.signal

    def check(self) -> None:
        """Raise the interrupt that ctypes hid, if there was one."""
        if self.interrupted:
            raise KeyboardInterrupt

    def stop(self) -> None:
        if self.outermost:
            signal.signal(signal.SIGINT, _Caught.previous[0])
            sys.unraisablehook = _Caught.previous[1]
            _Caught.previous = None
        self.active = self.outermost = False
