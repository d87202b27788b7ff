"""Our PNG encoder: any decoder reads back the exact pixels, at every level, and the bytes are
a pure function of the pixels and the level."""

import io

import numpy as np
import pytest
from PIL import Image

from dodgeshade.render.encode import encode_npy, encode_png


@pytest.mark.parametrize("level", [0, 1, 2, 6, 9])
def test_png_round_trips_exactly(level):
    rng = np.random.default_rng(7)
    image = rng.integers(0, 256, size=(37, 53, 3), dtype=np.uint8)
    image[10:20] = (255, 0, 128)  # runs, which the Sub filter turns into zeros
    data = encode_png(image, level)
    with Image.open(io.BytesIO(data)) as decoded:
        assert decoded.mode == "RGB" and decoded.size == (53, 37)
        assert (np.asarray(decoded) == image).all()
    assert encode_png(image, level) == data


def test_higher_levels_compress_smooth_images_more():
    y, x = np.mgrid[0:120, 0:160]
    image = np.stack([x, y, (x + y) // 2], axis=2).astype(np.uint8)
    sizes = [len(encode_png(image, level)) for level in (0, 1, 9)]
    assert sizes[0] > sizes[1] >= sizes[2]


def test_npy_round_trips():
    image = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    assert (np.load(io.BytesIO(encode_npy(image))) == image).all()
