"""The PNG encoders issue 16 weighed, on default-scene frames at 640x480 (docs/speed.md):
time per frame (one thread, median of rounds), bytes, and whether Pillow decodes the very
pixels. The candidates are not dependencies; put them beside the venv first:

    .venv/bin/python -m pip install --target /tmp/encpkgs isal deflate imagecodecs fpng lazy_loader
    PYTHONPATH=/tmp/encpkgs .venv/bin/python scripts/encoder_candidates.py
"""

import io
import statistics
import struct
import time
import zlib

import numpy as np
from PIL import Image

from dodgeshade.bench.render import BEFORE_PNG, _frames, encoders
from dodgeshade.config import load_config
from dodgeshade.frame.scene import load_resources
from dodgeshade.image_files import PNG_SIGNATURE, encode_png
from dodgeshade.package_data import bundled_config
from dodgeshade.render.platform import select_platform


def sub_rows(pixels):
    h, w, c = pixels.shape
    flat = pixels.reshape(h, w * c)
    rows = np.empty((h, w * c + 1), np.uint8)
    rows[:, 0], rows[:, 1 : 1 + c] = 1, flat[:, :c]
    np.subtract(flat[:, c:], flat[:, :-c], out=rows[:, 1 + c :])
    return rows


def png(pixels, idat: bytes) -> bytes:
    h, w, _ = pixels.shape

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return PNG_SIGNATURE + chunk(b"IHDR", header) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def candidates() -> dict:
    out = {"ours, png level 1 (isal)": lambda p: encode_png(p, 1), BEFORE_PNG: encoders()[BEFORE_PNG]}
    try:
        from isal import isal_zlib

        out["isal level 0 (+ Sub rows)"] = lambda p: png(p, isal_zlib.compress(sub_rows(p).data, 0))
        out["isal level 2 (+ Sub rows)"] = lambda p: png(p, isal_zlib.compress(sub_rows(p).data, 2))
    except ImportError:
        pass
    try:
        import deflate

        out["libdeflate level 1 (+ Sub rows)"] = lambda p: png(p, deflate.zlib_compress(sub_rows(p).tobytes(), 1))
    except ImportError:
        pass
    try:
        import imagecodecs

        out["imagecodecs png_encode level 1"] = lambda p: imagecodecs.png_encode(p, level=1)
        out["imagecodecs zlibng level 1 (+ Sub rows)"] = lambda p: png(
            p, imagecodecs.zlibng_encode(sub_rows(p), level=1)
        )
    except ImportError:
        pass
    try:
        import fpng

        out["fpng"] = fpng.from_ndarray
    except ImportError:
        pass
    out["Pillow level 1"] = encoders()["Pillow png level 1"]
    return out


def main():
    select_platform("osmesa")
    from dodgeshade.render.pipeline import open_pipeline

    config = load_config(bundled_config("default"))
    resources = load_resources(config)
    frames = _frames(config, resources, "auto", 8)
    renderer = open_pipeline(
        config, (640, 480), platform="osmesa", samples=4, resources=resources, flat_possible=False
    ).renderer
    images = [renderer.render(f)[0].copy() for f in frames]
    cases = candidates()
    ms = {name: [] for name in cases}
    size = {}
    for name, encode in cases.items():
        outs = [encode(p) for p in images]
        size[name] = sum(map(len, outs)) / len(outs)
        same = all(
            np.array_equal(np.asarray(Image.open(io.BytesIO(o)).convert("RGB")), p) for o, p in zip(outs, images)
        )
        assert same, f"{name}: Pillow does not decode the same pixels"
    for _ in range(7):
        for name, encode in cases.items():
            started = time.perf_counter()
            for p in images:
                encode(p)
            ms[name].append((time.perf_counter() - started) * 1e3 / len(images))
    before = statistics.median(ms[BEFORE_PNG])
    print("| encoder | ms per frame | / before | KiB | size / before |")
    print("|---|---:|---:|---:|---:|")
    for name in cases:
        m = statistics.median(ms[name])
        print(
            f"| {name} | {m:.2f} | {m / before:.2f} | {size[name] / 1024:.0f} | {size[name] / size[BEFORE_PNG]:.2f} |"
        )


if __name__ == "__main__":
    main()
