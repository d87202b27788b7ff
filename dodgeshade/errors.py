"""Errors a user can cause, and how they are worded.

Every error a user can fix (a config, an input script, an asset, an argument) is a
`UserError`: one paragraph naming the file, the place in it, what was expected and what was
found. The command line prints it without a traceback and exits with `exit_code`.
"""

from __future__ import annotations

from pathlib import Path

EXIT_OK = 0
EXIT_MISMATCH = 1  # a replay diverged, images differ
EXIT_BAD_INPUT = 2  # config, script, asset or argument the user must fix
EXIT_INTERRUPTED = 130  # as for SIGINT
EXIT_INTERNAL = 3  # a bug in dodgeshade (never 1, which CI reads as "differences")


class UserError(Exception):
    """A problem in something the user gave us, worded for the user."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, path: str | Path | None = None, where: str | None = None):
        self.path = str(path) if path is not None else None
        self.where = where
        self.detail = message
        prefix = ""
        if self.path is not None:
            prefix = f"{self.path}"
            if where:
                prefix += f", {where}"
            prefix += ": "
        super().__init__(prefix + message)


class ConfigError(UserError):
    """A scene config that cannot be used."""


class ScriptError(UserError):
    """An input script that cannot be read."""


class AssetError(UserError):
    """A mesh, texture or shader file that cannot be used."""


def describe(value: object) -> str:
    """A short, readable rendering of a found value for an error message."""
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})"


def plural(count: int, word: str, many: str | None = None) -> str:
    """ "1 enemy", "2 enemies", "0 walls": a count and its noun, agreeing."""
    if count == 1:
        return f"{count} {word}"
    if many is None:
        many = word[:-1] + "ies" if word.endswith("y") and word[-2:-1] not in "aeiou" else word + "s"
    return f"{count} {many}"
