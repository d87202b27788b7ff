"""Hooks that let the test suite force an overlap instead of hoping for one. Each does nothing
unless its environment variable is set, and no user has a reason to set them.

DODGESHADE_TEST_STOP_AT=POINT[,POINT...]
    A process that reaches a named point stops itself (SIGSTOP), so that the test acts while
    it is certainly there: starts a second run while the first holds the folder's lock, kills
    a render mid-run, sends Ctrl-C at a known frame. The test continues it with SIGCONT (or
    kills it). The points:
      lock       the output folder's lock was just taken (runs/output.py)
      frame:N    frame N's record was just logged: its file is in place (runs/shard.py)

DODGESHADE_TEST_RENDER_DELAY_S=SECONDS
    The play window's renderer child waits this long before sending each frame back, so that
    a test sees a renderer slower than the game on any machine (play/render_worker.py).
"""

from __future__ import annotations

import os
import signal

STOP_AT = "DODGESHADE_TEST_STOP_AT"
RENDER_DELAY = "DODGESHADE_TEST_RENDER_DELAY_S"


def stop_at(point: str) -> None:
    """Stop this process here if the test asked for `point`."""
    wanted = os.environ.get(STOP_AT)
    if wanted and point in wanted.split(","):
        os.kill(os.getpid(), signal.SIGSTOP)


def render_delay_s() -> float:
    return float(os.environ.get(RENDER_DELAY) or 0.0)
