"""Class 8: no orphans: when the coordinator of `render --workers 2` (or of a batch) dies,
by kill -9 included, every process it started exits within seconds."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from .helpers import TINY, start_cli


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


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def workers_of(process, count: int, timeout: float = 120) -> set[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, process.stderr.read()
        found = children(process.pid)
        if len(found) >= count:
            return found
        time.sleep(0.2)
    pytest.fail("the workers did not start")


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_workers_exit_when_the_coordinator_dies(tmp_path, how):
    process = start_cli("render", TINY, "--out", tmp_path / "out", "--workers", "2", "--size", "64x48")
    workers = workers_of(process, 2)
    time.sleep(1.0)  # the workers are rendering now
    process.send_signal(how)
    process.wait()
    deadline = time.monotonic() + 10
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [pid for pid in workers if alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"workers {left} outlived their coordinator"
