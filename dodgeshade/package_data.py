"""Finding the files that ship with dodgeshade: shaders, assets and the bundled configs.

From an installed wheel they are `dodgeshade/_data/...` (pyproject.toml maps the top-level
folders onto them); from a source checkout (the package's parent holds pyproject.toml) they are
the top-level folders `shaders/`, `assets/` and `configs/`. Nothing else is looked in, so a
folder called `assets` that another package put into site-packages is never picked up.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

from dodgeshade.errors import UserError

_PACKAGE = Path(__file__).resolve().parent
_CHECKOUT = _PACKAGE.parent

SHADER_DIR_VARIABLE = "DODGESHADE_SHADERS"


def _candidates(name: str) -> list[Path]:
    out = [_PACKAGE / "_data" / name]
    if (_CHECKOUT / "pyproject.toml").is_file():
        out.append(_CHECKOUT / name)
    return out


@cache
def data_dir(name: str) -> Path:
    """The folder `name` (shaders, assets or configs), from an installed wheel or a checkout.
    DODGESHADE_SHADERS=DIR takes the GLSL from DIR instead (for shader development)."""
    override = os.environ.get(SHADER_DIR_VARIABLE)
    if name == "shaders" and override:
        return Path(override)
    for candidate in _candidates(name):
        if candidate.is_dir():
            return candidate
    looked = ", ".join(str(c) for c in _candidates(name))
    raise UserError(f"dodgeshade's {name}/ folder is missing (looked in {looked}); reinstall dodgeshade.")


def bundled_config_names() -> list[str]:
    """The names of the configs that ship with dodgeshade ("default", "tiny", ...)."""
    return sorted(p.stem for p in data_dir("configs").glob("*.toml"))


def bundled_config(name: str) -> Path:
    """A config that ships with dodgeshade, by name ("default") or file name ("default.toml")."""
    if not name.endswith(".toml"):
        name += ".toml"
    return data_dir("configs") / name


def is_config_name(text: str) -> bool:
    """Whether `text` can name a bundled config: no folder separator and no .toml suffix."""
    return bool(text) and "/" not in text and os.sep not in text and not text.endswith(".toml")


def resolve_config_path(text: str) -> str:
    """A config argument as the commands take it: a file path, or, when no such file exists and
    the text has no folder separator and no .toml suffix, the name of a bundled config."""
    if not is_config_name(text):
        return text
    if os.path.lexists(text):  # the user's entry wins (a dangling link too): a name never hides a file
        if not os.path.isfile(text) and bundled_config(text).is_file():
            what = "a folder" if os.path.isdir(text) else "not a regular file (a dangling link, a pipe, ...)"
            raise UserError(
                f"{text!r} names the bundled config {text!r}, but ./{text} exists here and is {what}, which is "
                f"read first; give the path of a .toml file, or run from another folder to use the bundled one."
            )
        return text
    path = bundled_config(text)
    if path.is_file():
        return str(path)
    names = ", ".join(bundled_config_names())
    raise UserError(
        f"{text!r} is neither a file nor the name of a bundled config; the bundled configs are {names} "
        "(or give the path of a .toml file)."
    )
