"""Worker processes end with their coordinator: a worker blocked on its task queue would
otherwise outlive a coordinator killed with -9 forever. On Linux the kernel sends the worker
SIGKILL when its parent dies (prctl PR_SET_PDEATHSIG); everywhere a thread also watches the
parent's process id and exits when it changes."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
POLL_SECONDS = 0.5


def exit_with_parent(parent_pid: int) -> None:
    """Run in the worker as it starts (a ProcessPoolExecutor initializer)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass  # the watching thread still covers it
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)
    threading.Thread(target=_watch, args=(parent_pid,), name="parent-watch", daemon=True).start()


def _watch(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)
        time.sleep(POLL_SECONDS)
