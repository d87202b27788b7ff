"""Names a package offers from its modules, imported on first use (PEP 562): `dodgeshade
--help` imports the packages whose commands it lists, and must not pull in numpy or the GL
renderer for them."""

from __future__ import annotations

import importlib


def lazy_exports(package: str, homes: dict[str, str]):
    """A module `__getattr__` for `package` that finds each name of `homes` (name -> the
    package's module that defines it) when it is first asked for."""

    def __getattr__(name: str):
        if name in homes:
            return getattr(importlib.import_module(f"{package}.{homes[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
