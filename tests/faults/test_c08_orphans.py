"""Class 8: no orphans: when the coordinator of `render --workers 2` (or of a batch) dies,
by kill -9 included, every process it started exits (at once, by the parent-death signal; the
test waits up to a minute, a bound that only a worker that never exits can reach)."""

from __future__ import annotations

import os
import signal

import pytest
from processes import alive, children, stop_env, wait_gone, wait_stopped

from .helpers import TINY, start_cli


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_workers_exit_when_the_coordinator_dies(tmp_path, how):
    """The coordinator dies mid-run for certain: one worker stops itself after its frame 5 (a
    stop point), so the run cannot have ended. The worker is continued once the coordinator is
    dead, so that either protection alone (the parent-death signal, or the worker's own watch
    of its parent) is enough to end it."""
    process = start_cli(
        "render", TINY, "--out", tmp_path / "out", "--workers", "2", "--size", "64x48", env=stop_env("frame:5")
    )
    try:
        stopped = wait_stopped(process, among_children=True)
        workers = children(process.pid)
        assert stopped in workers and len(workers) >= 2
        process.send_signal(how)
        process.wait()
        if alive(stopped):
            os.kill(stopped, signal.SIGCONT)
        left = wait_gone(workers, timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert not left, f"workers {left} outlived their coordinator"
