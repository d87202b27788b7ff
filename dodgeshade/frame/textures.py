"""Texture levels shared by both renderers: the mip chain is built here once, in float64 strips, and
stored as the GL renderer uploads it, so that the reference samples the very texels GL samples.

Why not glGenerateMipmap: its filter and rounding are the driver's; a chain of our own is
the same on every driver and the reference can read it. Two storage precisions:

- "fast": 8-bit texels. llvmpipe filters them in 8-bit fixed point (8-bit weights, 8-bit
  results), up to about 1.3 counts from the exact bilinear value.
- "exact": 16-bit texels holding the same values (level 0 is k/255 exactly, as k * 257 /
  65535). llvmpipe filters them in float, within 1e-4 counts of the float64 reference,
  at about 10-20% more time per normal-mapped frame.

Levels are in GL's row order: row 0 is v = 0, the bottom row of the image.
"""

from __future__ import annotations

import hashlib

import numpy as np

STORAGE = {"fast": (np.uint8, 255), "exact": (np.uint16, 65535)}  # dodgeshade.config.keys.TEXTURE_FILTERS


# Texture limits: a 4096 x 4096 image, and the chain's stored levels at most this many bytes
# (a 4096 x 4096 chain in 16-bit storage takes about 134 MB).
MAX_TEXTURE_PIXELS = 4096 * 4096
MAX_CHAIN_BYTES = 160 << 20
_STRIP = 64  # output rows per step: bounds the float64 working set to a strip, not the image


def chain_bytes(width: int, height: int, texture_filter: str) -> int:
    """Bytes of the stored levels of a width x height RGB texture, level 0 down to 1 x 1."""
    itemsize = np.dtype(STORAGE[texture_filter][0]).itemsize
    total = 0
    while True:
        total += width * height * 3 * itemsize
        if max(width, height) == 1:
            return total
        width, height = max(1, width // 2), max(1, height // 2)


def _taps(n: int, out: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Area average down to m = max(1, n // 2) texels: output texel i covers input
    [i n / m, (i + 1) n / m), so odd sizes are averaged too, not dropped. At most three input
    texels cover one output texel; each tap is (input index, weight) per output texel."""
    m = max(1, n // 2)
    edges = np.arange(m + 1) * (n / m)
    lo, hi = edges[out], edges[out + 1]
    first = np.floor(lo).astype(np.int64)
    taps = []
    for k in range(3):
        j = first + k
        weight = np.where(j < np.ceil(hi), (np.minimum(j + 1, hi) - np.maximum(j, lo)) / (hi - lo), 0.0)
        taps.append((np.minimum(j, n - 1), weight))
    return taps


def _weighted(level: np.ndarray, axis: int, taps, to_float) -> np.ndarray:
    total = None
    for index, weight in taps:
        part = to_float(np.take(level, index, axis=axis))
        shape = [1] * level.ndim
        shape[axis] = len(weight)
        term = weight.reshape(shape) * part
        total = term if total is None else total + term
    return total


def _unit(texels: np.ndarray) -> np.ndarray:
    return texels.astype(np.float64) / 255.0


def _same(values: np.ndarray) -> np.ndarray:
    return values


def _next_level(level: np.ndarray, to_float) -> np.ndarray:
    """The level below: rows halved, then columns, a strip of output rows at a time."""
    rows, columns = level.shape[:2]
    out_rows, out_columns = max(1, rows // 2), max(1, columns // 2)
    column_taps = _taps(columns, np.arange(out_columns))
    out = np.empty((out_rows, out_columns) + level.shape[2:], np.float64)
    for start in range(0, out_rows, _STRIP):
        strip = np.arange(start, min(out_rows, start + _STRIP))
        halved_rows = _weighted(level, 0, _taps(rows, strip), to_float)
        out[start : start + len(strip)] = _weighted(halved_rows, 1, column_taps, _same)
    return out


def _levels(image: np.ndarray):
    """Float64 levels in [0, 1] below level 0, one at a time (level 0 is never held in float64)."""
    level, to_float = image[::-1], _unit
    while max(level.shape[:2]) > 1:
        level, to_float = _next_level(level, to_float), _same
        yield level


def mip_chain(image: np.ndarray) -> list[np.ndarray]:
    """Float64 levels in [0, 1], from an (H, W, 3) uint8 image (row 0 at the top) down to 1 x 1."""
    return [_unit(image[::-1]), *_levels(image)]


def _store(level: np.ndarray, to_float, dtype, scale) -> np.ndarray:
    out = np.empty(level.shape, dtype)
    for start in range(0, level.shape[0], _STRIP):
        out[start : start + _STRIP] = np.round(to_float(level[start : start + _STRIP]) * scale)
    return out


def stored_levels(image: np.ndarray, texture_filter: str) -> list[np.ndarray]:
    """The levels as uploaded: unsigned integers of the filter's precision, rounded once each.
    Both renderers ask for the same chains, and a chain costs far more than a frame, so the
    last few are kept (read-only) for the process."""
    key = (hashlib.sha256(image.tobytes()).hexdigest(), image.shape, image.dtype.str, texture_filter)
    if key not in _STORED:
        dtype, scale = STORAGE[texture_filter]
        levels = [_store(image[::-1], _unit, dtype, scale)] + [
            _store(level, _same, dtype, scale) for level in _levels(image)
        ]
        for level in levels:
            level.setflags(write=False)
        if len(_STORED) >= 8:
            del _STORED[next(iter(_STORED))]
        _STORED[key] = levels
    return list(_STORED[key])


_STORED: dict[tuple, list[np.ndarray]] = {}


def texel_values(stored: list[np.ndarray]) -> list[np.ndarray]:
    """What a sampler reads from stored levels: unsigned normalised values in [0, 1], float64."""
    return [level.astype(np.float64) / np.iinfo(level.dtype).max for level in stored]
