"""Optional features and the extras that install them: a command that needs one says which."""

from __future__ import annotations

import importlib.util

from dodgeshade.errors import UserError


def require_extra(module: str, extra: str, what: str) -> None:
    """Refuse `what` with a one-paragraph message unless `module` can be imported."""
    try:
        found = importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise UserError(
            f"{what} needs the Python package {module!r}, which dodgeshade's base install leaves out; "
            f"install the [{extra}] extra: pip install 'dodgeshade[{extra}]'."
        )
