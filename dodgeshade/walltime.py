"""How long this process has been running, for summaries that report the wall time a user
waited (interpreter start-up and imports included), not only the part a command timed itself."""

from __future__ import annotations

import os
import time
from pathlib import Path

_IMPORTED = time.monotonic()  # the fallback origin, where /proc is not there


def process_age() -> tuple[float, bool]:
    """Seconds since this process started, and whether that is measured from the process's
    real start (Linux's /proc) rather than from this module's import."""
    try:
        # /proc/self/stat field 22 is the start time in clock ticks since boot; /proc/uptime has
        # 10 ms resolution, unlike the whole seconds of the boot time in /proc/stat.
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        if uptime >= started:
            return uptime - started, True
    except (OSError, ValueError, IndexError):
        pass
    return time.monotonic() - _IMPORTED, False
