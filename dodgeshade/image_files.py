"""The frame file formats and their encoders: PNG (`encode_png`, the project's one PNG
encoder: frames, reference frames, error maps and report pictures all go through it) and raw
.npy arrays (`npy_bytes`). `FORMATS` names the formats a run's frames may be written in.

numpy and ISA-L are imported when something is encoded, not with the module: the command line
reads FORMATS without paying for them."""

from __future__ import annotations

import io
import struct
import threading
import zlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SUB_FILTER = 1
COLOUR_TYPES = {1: 0, 3: 2, 4: 6}  # channels -> PNG colour type: grey, truecolour, truecolour with alpha
_rows = threading.local()  # each writer thread's filtered-rows buffer, reused frame after frame


def _chunk(kind: bytes, data: bytes) -> list[bytes]:
    """A PNG chunk's pieces, to be joined once (each + would copy a frame's IDAT again)."""
    from isal import isal_zlib

    crc = isal_zlib.crc32(data, isal_zlib.crc32(kind))  # zlib's CRC-32, 4x faster on a frame's IDAT
    return [struct.pack(">I", len(data)), kind, data, struct.pack(">I", crc & 0xFFFFFFFF)]


def png_file(header: bytes, idat: bytes) -> bytes:
    """The PNG file of an IHDR payload and deflated, filtered rows."""
    return b"".join([PNG_SIGNATURE, *_chunk(b"IHDR", header), *_chunk(b"IDAT", idat), *_chunk(b"IEND", b"")])


def encode_png(pixels: np.ndarray, level: int = 3) -> bytes:
    """An 8-bit PNG of a uint8 (H, W, 3) RGB, (H, W, 4) RGBA or (H, W) grey array. Every row
    uses the Sub filter (the difference to the pixel on the left, computed with numpy at once),
    then deflate at `level`. Level 1, the frames' default, is ISA-L's fastest level (the `isal`
    package: hashed string matching and Huffman coding in SIMD code): about 4x faster than
    zlib's Huffman-only coding we used before, in files about 15% smaller (docs/speed.md). The
    other levels are zlib's (0: stored; 3, the default, is for pictures with long flat runs:
    error maps, masks, zooms, where string matching makes files a quarter the size). Same
    pixels, level and library versions: same bytes."""
    import numpy as np
    from isal import isal_zlib

    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    height, width, channels = pixels.shape
    if pixels.dtype != np.uint8 or channels not in COLOUR_TYPES:
        raise ValueError(f"encode_png takes uint8 grey, RGB or RGBA pixels, not {pixels.dtype} {pixels.shape}")
    # A frame comes as a bottom-up view of the readback buffer: its rows are contiguous, so this
    # is a view, not a copy; and a fresh 1 MB buffer per frame cost as much as the deflate in page faults.
    flat = pixels.reshape(height, width * channels)
    rows = getattr(_rows, "buffer", None)
    if rows is None or rows.shape != (height, width * channels + 1):
        rows = _rows.buffer = np.empty((height, width * channels + 1), dtype=np.uint8)
    rows[:, 0] = SUB_FILTER
    rows[:, 1 : 1 + channels] = flat[:, :channels]
    np.subtract(flat[:, channels:], flat[:, :-channels], out=rows[:, 1 + channels :])  # uint8 wraps, as PNG wants
    if level == 1:
        data = isal_zlib.compress(rows.data, 1)
    else:
        packer = zlib.compressobj(level, zlib.DEFLATED, 15, 9)
        data = packer.compress(rows.data) + packer.flush()
    header = struct.pack(">IIBBBBB", width, height, 8, COLOUR_TYPES[channels], 0, 0, 0)  # 8-bit, no interlace
    return png_file(header, data)


def npy_bytes(array: np.ndarray) -> bytes:
    """`array` as a .npy file (C order): frames in the npy format (no compression, for speed),
    depth maps, a reference run's unquantised colours."""
    import numpy as np

    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(array))
    return buffer.getvalue()


FORMATS = ("png", "npy")  # the formats a run's frames may be written in (`--format`)


def encoder(image_format: str, level: int):
    """The function turning a frame into file bytes for `image_format`."""
    if image_format == "npy":
        return npy_bytes
    return lambda rgb: encode_png(rgb, level)
