"""PNG files as the arrays the gates compare: 8-bit, rows x columns x channels (RGB or RGBA)."""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
from PIL import Image

from dodgeshade.errors import UserError
from dodgeshade.userfiles import read_user_file

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# A frame larger than this is refused before decoding (a hostile or mistaken file).
MAX_PIXELS = 64 * 1024 * 1024


MAX_PNG_BYTES = 512 << 20


def read_bytes(path: Path) -> bytes:
    return read_user_file(str(path), MAX_PNG_BYTES, UserError, "a PNG file")


def png_size(path: Path, data: bytes) -> tuple[int, int]:
    """(width, height) from the PNG header, without decoding: the size check costs nothing."""
    if not data.startswith(PNG_SIGNATURE):
        found = data[:8]
        raise UserError(
            f"is not a PNG file: a PNG starts with the signature 89 50 4E 47 0D 0A 1A 0A, this file starts "
            f"with {found.hex(' ').upper() or 'nothing (it is empty)'}.",
            path=path,
        )
    if len(data) < 24 or data[12:16] != b"IHDR":
        raise UserError("is not a readable PNG: its first chunk is not the IHDR header (a truncated file?).", path=path)
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    if width == 0 or height == 0:
        raise UserError(f"is not a readable PNG: its header says {width} x {height} pixels.", path=path)
    return width, height


def decode_png(path: Path, data: bytes | None = None) -> np.ndarray:
    """The PNG's pixels as uint8 RGB or RGBA (grey, palette and 16-bit PNGs are converted)."""
    if data is None:
        data = read_bytes(path)
    width, height = png_size(path, data)
    if width * height > MAX_PIXELS:
        raise UserError(
            f"is {width} x {height} pixels; frames of more than {MAX_PIXELS:,} pixels are refused.", path=path
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # our own limit applies
            image = Image.open(io.BytesIO(data), formats=["PNG"])
            image.load()
    except Exception as exc:  # Pillow raises many types (OSError, SyntaxError, ValueError, zlib.error)
        raise UserError(f"cannot be decoded as a PNG ({exc}); is it truncated or corrupt?", path=path) from None
    return _to_rgb8(image)


def _to_rgb8(image: Image.Image) -> np.ndarray:
    mode = image.mode
    if mode in ("RGB", "RGBA"):
        return np.asarray(image)
    if mode.startswith("I"):  # 16-bit grey: scale to 8 bits rather than clip
        grey = np.asarray(image).astype(np.uint32)
        grey = ((grey + 128) // 257).clip(0, 255).astype(np.uint8)
        return np.repeat(grey[:, :, None], 3, axis=2)
    has_alpha = mode in ("LA", "La", "PA") or "A" in image.getbands() or "transparency" in image.info
    return np.asarray(image.convert("RGBA" if has_alpha else "RGB"))


def align_channels(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both as RGBA when one has alpha (the other counts as opaque), else both RGB."""
    if a.shape[2] == b.shape[2]:
        return a, b
    return _with_alpha(a), _with_alpha(b)


def _with_alpha(x: np.ndarray) -> np.ndarray:
    if x.shape[2] == 4:
        return x
    return np.concatenate([x, np.full(x.shape[:2] + (1,), 255, np.uint8)], axis=2)
