"""Connected blobs of over-threshold pixels: a wrong sprite is one large blob, noise is many tiny ones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

# 8-connected: pixels touching at a corner belong together (a diagonal edge is one blob).
_EIGHT = np.ones((3, 3), bool)


@dataclass(frozen=True)
class Blob:
    pixels: int  # size of the largest blob
    box: tuple[int, int, int, int]  # its bounding box: x0, y0, x1, y1, inclusive, in image pixels
    blobs: int  # how many blobs there are in all

    def as_dict(self) -> dict:
        return {"pixels": self.pixels, "box": list(self.box), "blobs": self.blobs}

    def describe_box(self) -> str:
        x0, y0, x1, y1 = self.box
        return f"x {x0}-{x1}, y {y0}-{y1}"


def largest_blob(mask: np.ndarray) -> Blob | None:
    """The largest 8-connected blob of True pixels (the first in reading order on a tie), or None."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return None
    r0, c0 = int(rows[0]), int(cols[0])
    sub = mask[r0 : rows[-1] + 1, c0 : cols[-1] + 1]  # label only the part that has any
    labels, count = ndimage.label(sub, structure=_EIGHT)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    k = int(sizes.argmax())
    rs, cs = ndimage.find_objects(labels, max_label=k)[k - 1]
    return Blob(int(sizes[k]), (c0 + cs.start, r0 + rs.start, c0 + cs.stop - 1, r0 + rs.stop - 1), int(count))
