"""The environment fingerprint of a diff: where each side was rendered (from its manifest) and
the machine that diffed them. A golden made on another GL stack explains many differences."""

from __future__ import annotations

import platform

from dodgeshade import __version__
from dodgeshade.versions import package_version

_MAX_TEXT = 200
_MAX_PACKAGES = 64


def _text(value) -> str:
    text = str(value)
    return text if len(text) <= _MAX_TEXT else text[: _MAX_TEXT - 3] + "..."


def diffing_machine() -> dict:
    packages = {name: package_version(name) for name in ("numpy", "Pillow", "scipy", "click", "flip-evaluator")}
    return {
        "system": platform.platform(),
        "python": platform.python_version(),
        "dodgeshade": __version__,
        "packages": {name: v for name, v in packages.items() if v is not None},
    }


def render_environment(manifest: dict | None, problem: str | None = None) -> dict | None:
    """What a render folder's manifest says about where it was drawn; tolerates any field missing."""
    if manifest is None:
        return {"problem": problem} if problem else None
    out: dict = {}
    if isinstance(manifest.get("complete"), bool):
        out["complete"] = manifest["complete"]  # false: the render stopped early (explains missing frames)
    if "platform" in manifest:
        out["platform"] = _text(manifest["platform"])
    gl = manifest.get("gl")
    if isinstance(gl, dict):
        out["gl"] = {key: _text(gl[key]) for key in ("vendor", "renderer", "version") if key in gl}
    packages = manifest.get("packages")
    if isinstance(packages, dict):
        items = sorted(packages.items(), key=lambda item: str(item[0]))[:_MAX_PACKAGES]
        out["packages"] = {_text(name): _text(version) for name, version in items}
    return out


def fingerprint(expected: tuple, actual: tuple) -> dict:
    """`expected` and `actual` are (manifest, problem) pairs from folders.read_manifest."""
    return {
        "diffed_on": diffing_machine(),
        "expected": render_environment(*expected),
        "actual": render_environment(*actual),
    }
