"""Child processes seen through /proc, and the stop points of dodgeshade/test_hooks.py: a test
starts a run with `stop_env(point)`, waits until the run (or one of its workers) has stopped
itself there, and acts while it certainly is there. No sleeping and hoping."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from dodgeshade.test_hooks import STOP_AT

HANG = 120  # seconds: only a hang ends a wait this long


def default_sigint() -> None:
    """Popen's preexec_fn for a child that a test will Ctrl-C: SIGINT's default action, as in
    a process started from a terminal. A suite started in the background (`cmd &` in a
    script) hands its children SIGINT ignored, and Python then never raises KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop_env(*points: str) -> dict[str, str]:
    return {**os.environ, STOP_AT: ",".join(points)}


def state(pid: int) -> str | None:
    """The process's state letter (R, S, T for stopped, Z ...), None when it is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


def alive(pid: int) -> bool:
    return state(pid) not in (None, "Z")


def children(pid: int) -> set[int]:
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.add(int(entry.name))
    return found


def wait_stopped(process, *, among_children: bool = False) -> int:
    """The pid of `process` (or of one of its children) once it has stopped itself at its
    stop point; fails if `process` ends first."""
    deadline = time.monotonic() + HANG
    while True:
        if process.poll() is not None:
            pytest.fail(f"the run ended (exit {process.returncode}) before its stop point: {process.stderr.read()}")
        candidates = children(process.pid) if among_children else {process.pid}
        for pid in sorted(candidates):
            if state(pid) == "T":
                return pid
        if time.monotonic() > deadline:
            pytest.fail(f"no process stopped at its stop point within {HANG} s")
        time.sleep(0.05)


def wait_gone(pids, timeout: float = HANG) -> list[int]:
    """Wait until none of `pids` is alive; those still alive after `timeout` (killed, then listed)."""
    deadline = time.monotonic() + timeout
    while any(alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [pid for pid in pids if alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    return left


def kill_group(process) -> None:
    """End a run started with start_new_session, stopped or not (a test's cleanup)."""
    if process.poll() is None:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        process.wait()
