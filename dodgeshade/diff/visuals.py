"""The pictures of a report: an amplified difference, the over-threshold mask with the largest
blob boxed, and a zoom of the worst region. Pure functions of uint8 arrays."""

from __future__ import annotations

import numpy as np

from dodgeshade.diff.blobs import Blob
from dodgeshade.diff.metrics import luma

OVER_COLOUR = (255, 32, 32)
BOX_COLOUR = (255, 221, 0)
MAX_GAIN = 64


def amplified_difference(absdiff: np.ndarray, threshold: int) -> tuple[np.ndarray, int]:
    """|actual - expected| per colour channel times a gain that puts the threshold at three
    quarters of full scale: sub-threshold noise shows dim, every over pixel bright (alpha
    differences show as grey)."""
    gain = max(1, min(MAX_GAIN, round(192 / (threshold + 1))))
    rgb = absdiff[:, :, :3].astype(np.uint16)
    if absdiff.shape[2] == 4:
        rgb = np.maximum(rgb, absdiff[:, :, 3:4].astype(np.uint16))
    return np.minimum(rgb * gain, 255).astype(np.uint8), gain


def mask_image(expected: np.ndarray, over: np.ndarray, blob: Blob | None) -> np.ndarray:
    """The expected image dimmed to grey, over-threshold pixels in red, the largest blob boxed."""
    grey = (luma(expected) * 0.35).astype(np.uint8)
    out = np.repeat(grey[:, :, None], 3, axis=2)
    out[over] = OVER_COLOUR
    if blob is not None:
        draw_box(out, blob.box, BOX_COLOUR)
    return out


def draw_box(image: np.ndarray, box: tuple[int, int, int, int], colour, margin: int = 2, thickness: int = 2) -> None:
    """An outline `margin` pixels outside the inclusive box (x0, y0, x1, y1), clipped to the image."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = box[0] - margin, box[1] - margin, box[2] + margin, box[3] + margin
    for t in range(thickness):
        top, bottom, left, right = y0 - t, y1 + t, x0 - t, x1 + t
        cols = slice(max(left, 0), min(right, w - 1) + 1)
        rows = slice(max(top, 0), min(bottom, h - 1) + 1)
        if 0 <= top < h:
            image[top, cols] = colour
        if 0 <= bottom < h:
            image[bottom, cols] = colour
        if 0 <= left < w:
            image[rows, left] = colour
        if 0 <= right < w:
            image[rows, right] = colour


def worst_region(
    delta: np.ndarray,
    over: np.ndarray,
    blob: Blob | None,
    worst: tuple[int, int] | None,
    size: int = 32,
    largest: int = 128,
) -> tuple[int, int, int, int]:
    """A square (x0, y0, x1, y1 exclusive) around the largest blob when it fits in `largest`
    pixels, else around the largest over-threshold difference in the blob's box, else around
    the worst pixel."""
    h, w = delta.shape
    if blob is not None:
        x0, y0, x1, y1 = blob.box
        if max(x1 - x0, y1 - y0) + 9 <= largest:
            cx, cy = (x0 + x1) // 2, (y0 + y1) // 2
            size = max(size, x1 - x0 + 9, y1 - y0 + 9)
        else:  # a long edge: its bounding box's middle may hold none of it
            inside = np.where(over[y0 : y1 + 1, x0 : x1 + 1], delta[y0 : y1 + 1, x0 : x1 + 1], 0)
            dy, dx = np.unravel_index(int(np.argmax(inside)), inside.shape)
            cx, cy = x0 + int(dx), y0 + int(dy)
            size = largest
    elif worst is not None:
        cx, cy = worst
    else:
        cx, cy = w // 2, h // 2
    side_x, side_y = min(size, w), min(size, h)
    left = min(max(cx - side_x // 2, 0), w - side_x)
    top = min(max(cy - side_y // 2, 0), h - side_y)
    return left, top, left + side_x, top + side_y


def zoom(image: np.ndarray, region: tuple[int, int, int, int], target: int = 256) -> np.ndarray:
    """The region, enlarged with square pixels (nearest neighbour) to about `target` pixels across."""
    x0, y0, x1, y1 = region
    crop = image[y0:y1, x0:x1]
    scale = max(1, target // max(crop.shape[0], crop.shape[1]))
    return np.repeat(np.repeat(crop, scale, axis=0), scale, axis=1)
