"""Our PNG encoder: any decoder reads back the exact pixels, at every level, and the bytes are
a pure function of the pixels and the level."""

import io

import numpy as np
import pytest
from PIL import Image

from dodgeshade.image_files import encode_png, npy_bytes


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


@pytest.mark.parametrize("shape, mode", [((19, 23), "L"), ((19, 23, 4), "RGBA"), ((1, 1, 3), "RGB")])
def test_grey_and_rgba_round_trip_exactly_too(shape, mode):
    image = np.random.default_rng(3).integers(0, 256, size=shape, dtype=np.uint8)
    with Image.open(io.BytesIO(encode_png(image, 1))) as decoded:
        assert decoded.mode == mode and (np.asarray(decoded) == image).all()


def test_other_arrays_are_refused():
    with pytest.raises(ValueError):
        encode_png(np.zeros((4, 4, 2), np.uint8), 1)
    with pytest.raises(ValueError):
        encode_png(np.zeros((4, 4, 3), np.float32), 1)


def test_higher_levels_compress_smooth_images_more():
    y, x = np.mgrid[0:120, 0:160]
    image = np.stack([x, y, (x + y) // 2], axis=2).astype(np.uint8)
    sizes = [len(encode_png(image, level)) for level in (0, 1, 9)]
    assert sizes[0] > sizes[1] >= sizes[2]


def test_npy_round_trips():
    image = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    assert (np.load(io.BytesIO(npy_bytes(image))) == image).all()


def test_frames_level_decodes_to_the_same_pixels_and_beats_huffman_alone():
    """Level 1 (ISA-L's deflate) on a real picture: standard PNG that Pillow reads back exactly,
    no larger than zlib's Huffman-only coding of the same filtered rows (the encoder before it)."""
    import zlib

    from dodgeshade.package_data import data_dir

    with Image.open(data_dir("assets") / "stone_color.png") as source:
        image = np.asarray(source.convert("RGB"))[:480, :640].copy()
    data = encode_png(image, 1)
    with Image.open(io.BytesIO(data)) as decoded:
        decoded.load()
        assert decoded.format == "PNG" and (np.asarray(decoded) == image).all()
    rows = np.concatenate([np.ones((len(image), 1), np.uint8), image.reshape(len(image), -1)], axis=1)
    rows[:, 4:] = image.reshape(len(image), -1)[:, 3:] - image.reshape(len(image), -1)[:, :-3]
    huffman = zlib.compressobj(1, zlib.DEFLATED, 15, 9, zlib.Z_HUFFMAN_ONLY)
    assert len(data) <= len(huffman.compress(rows.tobytes()) + huffman.flush()) + 100


@pytest.mark.parametrize("level", [1, 6])
def test_two_writer_threads_encoding_at_once_each_write_their_own_frame(monkeypatch, level):
    """The overlap forced: each writer thread waits at deflate (a barrier) until the other has
    filtered its rows too, so two frames are in the encoder at once every time. With one rows
    buffer shared between the threads, both files would hold the frame filtered last."""
    import threading

    from isal import isal_zlib

    import dodgeshade.image_files as encode
    from dodgeshade.runs.frame_writer import FrameWriter

    barrier = threading.Barrier(2, timeout=60)
    real_isal, real_zlib = isal_zlib.compress, encode.zlib.compressobj

    def isal_after_both(data, *args):
        barrier.wait()
        return real_isal(data, *args)

    class ZlibAfterBoth:
        def __init__(self, *args):
            self.packer = real_zlib(*args)

        def compress(self, data):
            barrier.wait()
            return self.packer.compress(data)

        def flush(self):
            return self.packer.flush()

    rng = np.random.default_rng(11)
    frames = [rng.integers(0, 256, size=(48, 64, 3), dtype=np.uint8) for _ in range(2)]
    encode.encode_png(frames[0], level)  # a buffer of this size exists before the threads start
    monkeypatch.setattr(isal_zlib, "compress", isal_after_both)
    monkeypatch.setattr(encode.zlib, "compressobj", ZlibAfterBoth)
    written, done = {}, []
    writer = FrameWriter(written.__setitem__, lambda context, ms: done.append(context), level, threads=2)
    for index, frame in enumerate(frames):
        writer.submit(index, frame, index)
    writer.close()
    assert done == [0, 1]
    for index, frame in enumerate(frames):
        with Image.open(io.BytesIO(written[index])) as decoded:
            assert (np.asarray(decoded) == frame).all(), f"frame {index} holds another frame's rows"
