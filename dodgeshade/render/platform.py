"""Choosing the GL platform (OSMesa or EGL) before PyOpenGL is imported.

PyOpenGL picks its platform once per process, from PYOPENGL_PLATFORM at import time, so a
process renders on one platform only; `info` probes each platform in a child process.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

from dodgeshade.errors import UserError

PLATFORMS = ("osmesa", "egl")
PLATFORM_CHOICES = ("auto",) + PLATFORMS

INSTALL_HINTS = {
    "osmesa": "install Debian's libosmesa6 (apt-get install libosmesa6; scripts/bootstrap.sh does this), or use "
    "--platform egl",
    "egl": "install Mesa's EGL (apt-get install libegl1 libegl-mesa0), or use --platform osmesa",
}
LIBRARIES = {"osmesa": ("OSMesa", "libOSMesa.so.8"), "egl": ("EGL", "libEGL.so.1")}


class PlatformError(UserError):
    """A GL platform that cannot start here."""


def library_loads(platform: str) -> str | None:
    """None if the platform's shared library loads, else why not."""
    name, soname = LIBRARIES[platform]
    path = ctypes.util.find_library(name) or soname
    try:
        ctypes.CDLL(path)
        return None
    except OSError as exc:
        return f"{soname} could not be loaded ({exc})"


def active_platform() -> str | None:
    """The platform PyOpenGL was (or will be) imported with in this process."""
    return os.environ.get("PYOPENGL_PLATFORM") if "OpenGL" in sys.modules else None


def select_platform(requested: str) -> str:
    """Fix the platform for this process: "auto" takes OSMesa when its library loads, else EGL."""
    if requested not in PLATFORM_CHOICES:
        raise UserError(f"--platform must be one of {', '.join(PLATFORM_CHOICES)}, found {requested!r}.")
    current = active_platform()
    if requested == "auto":
        if current in PLATFORMS:
            return current
        candidates = list(PLATFORMS)
    else:
        if current is not None and current != requested:
            raise PlatformError(
                f"this process already uses the {current} platform; PyOpenGL cannot switch to {requested} "
                "in the same process (run a separate process)."
            )
        candidates = [requested]
    reasons = []
    for platform in candidates:
        problem = library_loads(platform)
        if problem is None:
            os.environ["PYOPENGL_PLATFORM"] = platform
            return platform
        reasons.append(f"{platform}: {problem}; {INSTALL_HINTS[platform]}")
    raise PlatformError("no GL platform can start here. " + " ".join(reasons) + ".")
