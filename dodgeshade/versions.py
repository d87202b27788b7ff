"""Which versions of Python and of the packages a run, a bench or a diff was made with: the
manifest's `packages`, the bench's figures and a diff's machine all name them this way."""

from __future__ import annotations

import platform
from importlib import metadata

from dodgeshade import __version__

# The packages a render's manifest names (the rendering stack and what writes its files).
RENDER_PACKAGES = ("pyrender-maintained", "PyOpenGL", "numpy", "Pillow", "trimesh", "click", "scipy", "isal")


def package_version(distribution: str) -> str | None:
    """The installed version of `distribution`, None when it is not installed."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def package_versions(names: tuple[str, ...] = RENDER_PACKAGES) -> dict:
    """Python's and dodgeshade's versions, then each of `names` (None: not installed)."""
    return {
        "python": platform.python_version(),
        "dodgeshade": __version__,
        **{name: package_version(name) for name in names},
    }
