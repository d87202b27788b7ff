"""Finding the files that ship with dodgeshade: shaders, assets and the bundled configs.

From a source checkout they are the top-level folders `shaders/`, `assets/` and `configs/`;
from an installed wheel they are `dodgeshade/_data/...` (pyproject.toml maps one onto the other).
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


SHADER_DIR_VARIABLE = "DODGESHADE_SHADERS"


@cache
def data_dir(name: str) -> Path:
    """The folder `name` (shaders, assets or configs), from a checkout or an installed wheel.
    DODGESHADE_SHADERS=DIR takes the GLSL from DIR instead (for shader development)."""
    override = os.environ.get(SHADER_DIR_VARIABLE)
    if name == "shaders" and override:
        return Path(override)
    for candidate in (_PACKAGE.parent / name, _PACKAGE / "_data" / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"dodgeshade's {name}/ folder is missing from {_PACKAGE.parent}; reinstall dodgeshade")


def bundled_config(name: str) -> Path:
    """A config that ships with dodgeshade, by name ("default") or file name ("default.toml")."""
    if not name.endswith(".toml"):
        name += ".toml"
    return data_dir("configs") / name
