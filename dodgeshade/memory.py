"""The memory this process may still take, read from the system, and the refusal of a run
that would need more: made before the run creates anything, since a run that runs out ends
in a MemoryError or in the kernel's out-of-memory kill after writing part of its output."""

from __future__ import annotations

import os
import resource
from pathlib import Path

from dodgeshade.errors import UserError


def _kib_field(path: str, name: str) -> int | None:
    try:
        for line in Path(path).read_text().splitlines():
            if line.startswith(name + ":"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _number(path: Path) -> int | None:
    try:
        text = path.read_text().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _cgroup_room() -> int | None:
    """What this process's cgroup (v2, or v1's memory controller) still allows, or None."""
    try:
        lines = Path("/proc/self/cgroup").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        _, controllers, path = line.split(":", 2)
        if controllers == "":  # v2
            base = Path("/sys/fs/cgroup") / path.lstrip("/")
            limit, used = _number(base / "memory.max"), _number(base / "memory.current")
        elif "memory" in controllers.split(","):
            base = Path("/sys/fs/cgroup/memory") / path.lstrip("/")
            limit, used = _number(base / "memory.limit_in_bytes"), _number(base / "memory.usage_in_bytes")
        else:
            continue
        if limit is not None and used is not None and limit < 1 << 60:
            return max(limit - used, 0)
    return None


def available(mapped: int = 0) -> tuple[int, str]:
    """(bytes, what limits them): the least of the address-space limit (less what is mapped
    now and the `mapped` bytes of address space the work will map beyond what it uses), the
    cgroup's limit (less its usage) and the system's available memory."""
    found = []
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        now = _kib_field("/proc/self/status", "VmSize") or 0
        found.append((max(soft - now - mapped, 0), "this process's address-space limit (ulimit -v)"))
    room = _cgroup_room()
    if room is not None:
        found.append((room, "its control group's memory limit"))
    free = _kib_field("/proc/meminfo", "MemAvailable")
    if free is not None:
        found.append((free, "the memory this machine has available"))
    if not found:
        return (os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"), "this machine's memory")
    return min(found)


def gib(n: int) -> str:
    return f"{n / (1 << 30):.1f} GiB" if n >= 1 << 29 else f"{n / (1 << 20):.0f} MiB"


def check_fits(need: int, what: str, hint: str, mapped: int = 0) -> None:
    """Refuse `what` (a sentence's subject) if it needs more than the `need` bytes that can be
    had here (`mapped`: as for `available`)."""
    have, limit = available(mapped)
    if need > have:
        raise UserError(f"{what} would need about {gib(need)} of memory; {limit} leaves {gib(have)}. {hint}")
