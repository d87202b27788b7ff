"""Texture sampling as GL_LINEAR_MIPMAP_LINEAR with GL_REPEAT defines it, on the very levels
the GL renderer uploads (dodgeshade.frame.textures), at normalmap.frag's explicit level of detail.

Rows are in GL order (row 0 is v = 0). llvmpipe filters 16-bit ("exact") textures in float,
as here; 8-bit ("fast") ones in 8-bit fixed point, which this does not imitate.
"""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.textures import stored_levels, texel_values


def sampler_levels(image: np.ndarray, texture_filter: str) -> list[np.ndarray]:
    """What a sampler of this image reads: its stored mip levels as values in [0, 1]."""
    return texel_values(stored_levels(image, texture_filter))


def bilinear(level: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """GL_LINEAR on one level: texel centres at (i + 0.5) / size, wrapping (GL_REPEAT)."""
    height, width = level.shape[:2]
    x = uv[:, 0] * width - 0.5
    y = uv[:, 1] * height - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    i0, j0 = np.mod(x0, width).astype(np.int64), np.mod(y0, height).astype(np.int64)
    i1, j1 = (i0 + 1) % width, (j0 + 1) % height
    top = level[j0, i0] * (1.0 - fx) + level[j0, i1] * fx
    bottom = level[j1, i0] * (1.0 - fx) + level[j1, i1] * fx
    return top * (1.0 - fy) + bottom * fy


def level_of_detail(footprint_log2: np.ndarray, width: int) -> np.ndarray:
    """normalmap.frag: lod = max(footprint + log2(texture width), 0)."""
    return np.maximum(footprint_log2 + np.log2(float(width)), 0.0)


def trilinear(levels: list[np.ndarray], uv: np.ndarray, lod: np.ndarray) -> np.ndarray:
    """textureLod: lod clamped to the chain, then bilinear on the two nearest levels, blended
    by lod's fraction."""
    lod = np.clip(lod, 0.0, len(levels) - 1)
    base = np.floor(lod).astype(np.int64)
    frac = (lod - base)[:, None]
    out = np.zeros((len(uv), levels[0].shape[2]))
    for level in np.unique(base):
        rows = base == level
        lower = bilinear(levels[level], uv[rows])
        upper = bilinear(levels[min(level + 1, len(levels) - 1)], uv[rows])
        out[rows] = lower * (1.0 - frac[rows]) + upper * frac[rows]
    return out
