"""Error measures of two same-sized uint8 images, in one place for every command: the golden
diffs report them alongside their gates, the accuracy commands per pixel class
(dodgeshade.accuracy.error_maps).

All differences are in counts (0..255 per channel). SSIM is Wang et al. 2004 on Rec. 601 luma:
Gaussian window sigma 1.5 (11 x 11), K1 = 0.01, K2 = 0.03, L = 255, averaged over all pixels.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from scipy import ndimage

SSIM_SIGMA = 1.5
SSIM_TRUNCATE = 3.5  # radius 5: the 11 x 11 window of the paper
SSIM_RADIUS = int(SSIM_TRUNCATE * SSIM_SIGMA + 0.5)
_C1 = (0.01 * 255) ** 2
_C2 = (0.03 * 255) ** 2
_LUMA = np.array([0.299, 0.587, 0.114], np.float32)


def abs_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| per channel, uint8 (max - min never wraps)."""
    d = np.maximum(a, b)
    d -= np.minimum(a, b)
    return d


def pixel_delta(absdiff: np.ndarray) -> np.ndarray:
    """Each pixel's largest channel difference, rows x columns (faster than .max(axis=2))."""
    out = absdiff[:, :, 0].copy()
    for c in range(1, absdiff.shape[2]):
        np.maximum(out, absdiff[:, :, c], out=out)
    return out


def error_stats(absdiff: np.ndarray) -> dict:
    """max, mean absolute and RMS error over all channels, and PSNR (None when identical: infinite).
    `absdiff` is any uint8 array of channel differences: an image's, or the (n, channels) pixels a mask picks."""
    n = absdiff.size
    total = int(absdiff.sum(dtype=np.uint64))
    squares = int(np.square(absdiff, dtype=np.uint32).sum(dtype=np.uint64))
    rmse = math.sqrt(squares / n)
    return {
        "max_error": int(absdiff.max()),
        "mean_error": total / n,
        "rmse": rmse,
        "psnr_db": None if squares == 0 else 20 * math.log10(255 / rmse),
    }


def luma(pixels: np.ndarray) -> np.ndarray:
    return pixels[:, :, :3].astype(np.float32) @ _LUMA


def ssim_map(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The local SSIM of two luma images (float32), reflecting at the borders."""

    def blur(z):
        return ndimage.gaussian_filter(z, SSIM_SIGMA, truncate=SSIM_TRUNCATE, mode="reflect")

    mx, my = blur(x), blur(y)
    sxx = blur(x * x) - mx * mx
    syy = blur(y * y) - my * my
    sxy = blur(x * y) - mx * my
    return ((2 * mx * my + _C1) * (2 * sxy + _C2)) / ((mx * mx + my * my + _C1) * (sxx + syy + _C2))


def ssim(a: np.ndarray, b: np.ndarray, changed: np.ndarray | None = None) -> float:
    """Mean SSIM of two images. `changed` (rows x columns, True where any channel differs) lets
    it look only near the changes: where a window holds no changed pixel both images' local
    statistics are bitwise equal and the local SSIM is exactly 1, so the mean is unchanged."""
    h, w = a.shape[:2]
    if changed is None:
        return float(ssim_map(luma(a), luma(b)).mean(dtype=np.float64))
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if rows.size == 0:
        return 1.0
    r = SSIM_RADIUS
    # Pixels within r of a change (the only ones below 1) need their whole window, r further out.
    inner = (max(rows[0] - r, 0), min(rows[-1] + r + 1, h), max(cols[0] - r, 0), min(cols[-1] + r + 1, w))
    outer = (
        max(rows[0] - 2 * r, 0),
        min(rows[-1] + 2 * r + 1, h),
        max(cols[0] - 2 * r, 0),
        min(cols[-1] + 2 * r + 1, w),
    )
    crop = np.s_[outer[0] : outer[1], outer[2] : outer[3]]
    local = ssim_map(luma(a[crop]), luma(b[crop]))
    near = local[inner[0] - outer[0] : inner[1] - outer[0], inner[2] - outer[2] : inner[3] - outer[2]]
    ones = h * w - near.size
    return float((near.sum(dtype=np.float64) + ones) / (h * w))


@cache
def _flip_module():
    try:
        import flip_evaluator  # optional (NVIDIA's FLIP); absent in a default install

        return flip_evaluator
    except ImportError:
        return None


def flip_available() -> bool:
    return _flip_module() is not None


def flip_mean(a: np.ndarray, b: np.ndarray) -> float | None:
    """Mean LDR-FLIP error in [0, 1], or None when the flip_evaluator package is not installed."""
    flip = _flip_module()
    if flip is None:
        return None
    reference = a[:, :, :3].astype(np.float32) / 255
    test = b[:, :, :3].astype(np.float32) / 255
    try:
        _, mean, _ = flip.evaluate(reference, test, "LDR")
    except Exception:  # a third-party optional extra: a failure costs the metric, not the diff
        return None
    return float(mean)
