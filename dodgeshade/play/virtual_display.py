"""A virtual X display (Xvfb) for playing without a desktop: the bench's play section and the
play window's tests. Xvfb picks the display number itself (-displayfd: the first number no
other X server holds, taken under its lock file) and writes it to a pipe once it accepts
connections, so two of these started at once never collide and nothing is probed or waited
for by the clock."""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import subprocess
import time

START_TIMEOUT_S = 120  # only a hang: Xvfb starts in well under a second


def xvfb_path() -> str | None:
    return shutil.which("Xvfb")


@contextlib.contextmanager
def virtual_display(size: str = "640x480x24"):
    """Yield the DISPLAY string (":N") of a fresh Xvfb, stopped on exit."""
    read_end, write_end = os.pipe()
    proc = subprocess.Popen(
        [xvfb_path() or "Xvfb", "-displayfd", str(write_end), "-screen", "0", size, "-nolisten", "tcp"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    number = b""
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not number.endswith(b"\n") and time.monotonic() < deadline:
            if select.select([read_end], [], [], 0.5)[0]:
                chunk = os.read(read_end, 16)
                if not chunk:
                    break
                number += chunk
    finally:
        os.close(read_end)
    if not number.strip().isdigit():
        proc.kill()
        proc.wait()
        raise RuntimeError(f"Xvfb did not start (it said {number!r}, exit status {proc.poll()})")
    try:
        yield f":{number.decode().strip()}"
    finally:
        proc.terminate()
        try:
            proc.wait(START_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
