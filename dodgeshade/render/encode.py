"""PNG encoding, overlapped with rendering: zlib releases the GIL, so a small pool of writer
threads encodes and writes frame k while frame k+1 renders. The queue is bounded, so a slow
disk slows rendering down instead of filling memory. `encode_png` is the project's one PNG
encoder: frames, reference frames, error maps and report pictures all go through it."""

from __future__ import annotations

import io
import struct
import threading
import time
import zlib
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from isal import isal_zlib

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SUB_FILTER = 1
COLOUR_TYPES = {1: 0, 3: 2, 4: 6}  # channels -> PNG colour type: grey, truecolour, truecolour with alpha
_rows = threading.local()  # each writer thread's filtered-rows buffer, reused frame after frame
MAX_PENDING = 4  # frames handed to the writer and not yet done: all a Ctrl-C lets finish


def _chunk(kind: bytes, data: bytes) -> list[bytes]:
    """A PNG chunk's pieces, to be joined once (each + would copy a frame's IDAT again)."""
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


def encode_npy(rgb: np.ndarray) -> bytes:
    """The raw (H, W, 3) uint8 array as a .npy file: no compression, for speed."""
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(rgb))
    return buffer.getvalue()


FORMATS = ("png", "npy")


def encoder(image_format: str, level: int):
    """The function turning a frame into file bytes for `image_format`."""
    if image_format == "npy":
        return encode_npy
    return lambda rgb: encode_png(rgb, level)


class FrameWriter:
    """Encodes and writes frames on `threads` threads; `done` is called in frame order."""

    def __init__(
        self, write, done, level: int = 1, threads: int = 2, max_pending: int = MAX_PENDING, image_format: str = "png"
    ):
        self.write, self.done = write, done
        self.encode = encoder(image_format, level)
        self.pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="png")
        self.pending: deque[tuple[Future, object]] = deque()
        self.max_pending = max_pending

    def _job(self, index: int, rgb: np.ndarray) -> float:
        started = time.perf_counter()
        self.write(index, self.encode(rgb))
        return (time.perf_counter() - started) * 1e3

    def submit(self, index: int, rgb: np.ndarray, context) -> None:
        self.pending.append((self.pool.submit(self._job, index, rgb), context))
        while len(self.pending) > self.max_pending or (self.pending and self.pending[0][0].done()):
            self._complete_one()

    def _complete_one(self) -> None:
        future, context = self.pending.popleft()
        self.done(context, future.result())

    def close(self) -> None:
        try:
            while self.pending:
                self._complete_one()
        finally:
            self.pool.shutdown(wait=True)

    def abandon(self) -> None:
        for future, _ in self.pending:
            future.cancel()
        self.pool.shutdown(wait=True)
        self.pending.clear()
