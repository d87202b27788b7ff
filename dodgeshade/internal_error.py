"""An internal error (a bug, not the user's input): one line on the terminal, exit 3, and the
traceback in a file whose path the line gives, so that a CI log stays readable and the bug
can still be reported whole."""

from __future__ import annotations

import os
import sys
import tempfile
import time
import traceback


def save_internal_error(exc: BaseException, debug: bool = False) -> tuple[str, str | None]:
    """The line to print and the file holding the traceback (None: it could not be saved); with
    `debug` the traceback goes to stderr instead of a file."""
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    summary = f"{type(exc).__name__}: {exc}".splitlines()[0][:200] if str(exc) else type(exc).__name__
    if debug:
        sys.stderr.write(text)
        return f"internal error (a bug in dodgeshade, exit 3): {summary}", None
    try:
        stamp = time.strftime("%Y%m%dT%H%M%S")
        fd, path = tempfile.mkstemp(prefix=f"dodgeshade-internal-error-{stamp}-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(f"command: {' '.join(sys.argv)}\n\n{text}")
        where = f"the traceback is in {path}"
    except OSError:
        path, where = None, "the traceback could not be saved; run again with --debug to see it"
    return f"internal error (a bug in dodgeshade, exit 3): {summary}; {where} (please report it).", path
