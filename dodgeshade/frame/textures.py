"""Texture levels shared by both renderers: the mip chain is built here once, in float64, and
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

TEXTURE_FILTERS = ("fast", "exact")
STORAGE = {"fast": (np.uint8, 255), "exact": (np.uint16, 65535)}


def _halve(level: np.ndarray, axis: int) -> np.ndarray:
    """Area average along one axis down to max(1, n // 2) texels: output texel i covers input
    [i n / m, (i + 1) n / m), so odd sizes are averaged too, not dropped."""
    n = level.shape[axis]
    m = max(1, n // 2)
    edges = np.arange(m + 1) * (n / m)
    weights = np.zeros((m, n))
    for i in range(m):
        lo, hi = edges[i], edges[i + 1]
        j = np.arange(int(np.floor(lo)), int(np.ceil(hi)))
        weights[i, j] = (np.minimum(j + 1, hi) - np.maximum(j, lo)) / (hi - lo)
    return np.moveaxis(np.tensordot(weights, np.moveaxis(level, axis, 0), axes=1), 0, axis)


def mip_chain(image: np.ndarray) -> list[np.ndarray]:
    """Float64 levels in [0, 1], from an (H, W, 3) uint8 image (row 0 at the top) down to 1 x 1."""
    levels = [image[::-1].astype(np.float64) / 255.0]
    while max(levels[-1].shape[:2]) > 1:
        levels.append(_halve(_halve(levels[-1], 0), 1))
    return levels


def stored_levels(image: np.ndarray, texture_filter: str) -> list[np.ndarray]:
    """The levels as uploaded: unsigned integers of the filter's precision, rounded once each.
    Both renderers ask for the same chains, and a chain costs far more than a frame, so the
    last few are kept (read-only) for the process."""
    key = (hashlib.sha256(image.tobytes()).hexdigest(), image.shape, image.dtype.str, texture_filter)
    if key not in _STORED:
        dtype, scale = STORAGE[texture_filter]
        levels = [np.round(level * scale).astype(dtype) for level in mip_chain(image)]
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
