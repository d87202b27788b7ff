"""Small pictures of a failing check's frames for the session page (the full pictures are in
each check's own diff report)."""

from __future__ import annotations

import base64
import io
from pathlib import Path

from dodgeshade.diff.paths import FrameVerdict, shown

MAX_SIZE = (160, 120)
MAX_FRAMES = 2  # failing frames shown per check


def thumbnail(path: Path, caption: str) -> dict | None:
    from PIL import Image

    try:
        with Image.open(path) as image:
            image = image.convert("RGB")
            image.thumbnail(MAX_SIZE)
            buffer = io.BytesIO()
            image.save(buffer, "PNG")
    except (OSError, ValueError):
        return None  # an unreadable frame is already named in the failure text
    return {"caption": caption, "png_base64": base64.b64encode(buffer.getvalue()).decode("ascii")}


def failing_thumbnails(verdicts: list[FrameVerdict]) -> list[dict]:
    """Golden and actual of the first few failing frames."""
    out = []
    for verdict in [v for v in verdicts if not v.ok][:MAX_FRAMES]:
        name = shown(verdict.name)
        if verdict.golden is not None:
            out.append(thumbnail(verdict.golden, f"{name}: golden"))
        if verdict.actual is not None:
            out.append(thumbnail(verdict.actual, f"{name}: actual"))
    return [t for t in out if t is not None]


def frame_thumbnails(frames_dir: Path, names: list[str]) -> list[dict]:
    """The first rendered frames of a check that has no goldens yet."""
    out = [thumbnail(frames_dir / f"{name}.png", f"{shown(name)}: rendered, no golden") for name in names[:MAX_FRAMES]]
    return [t for t in out if t is not None]
