"""A stand-in renderer for the golden plugin's tests: no GL, a few milliseconds a render, and
frames that follow what matters to the plugin. The picture is a flat colour taken from the
config's sha256 (so an edited config changes every frame) with a small square that moves with
the frame index; on EGL a 6 x 6 block is 40 counts brighter (another platform's rasterisation,
which fails the blob gate), and FAKE_NOISE=1 adds one count everywhere (within tolerance).
Every render appends a line to renders.log in the current folder.

A project's conftest installs it:

    import golden_fakes

    def pytest_configure(config):
        golden_fakes.install(config)
"""

import json
import os
from pathlib import Path

import numpy as np

DRIVER = "fakepipe (Fake 1.0, 128 bits)"


def frame_indices(frames: str) -> list[int]:
    start, stop, *step = (int(part) for part in frames.split(":"))
    return list(range(start, stop, step[0] if step else 1))


def picture(spec, index: int) -> np.ndarray:
    width, height = spec.size
    seed = bytes.fromhex(spec.config.sha256[:6])
    image = np.empty((height, width, 3), np.uint8)
    image[:] = [40 + seed[0] % 150, 40 + seed[1] % 150, 40 + seed[2] % 150]
    x = (index * 3) % max(1, width - 4)
    image[2:6, x : x + 4] = 250
    if spec.platform == "egl":
        image[-8:-2, -8:-2] = np.minimum(image[-8:-2, -8:-2].astype(int) + 40, 255).astype(np.uint8)
    if os.environ.get("FAKE_NOISE") == "1":
        image = np.minimum(image.astype(int) + 1, 255).astype(np.uint8)
    return image


def fake_render(spec, out: Path) -> None:
    from dodgeshade.image_files import encode_png

    with open("renders.log", "a") as log:
        log.write(f"{spec.platform} {spec.frames}\n")
    (out / "frames").mkdir(parents=True)
    for index in frame_indices(spec.frames):
        (out / "frames" / f"frame_{index:06d}.png").write_bytes(encode_png(picture(spec, index)))
    manifest = {"kind": "render", "complete": True, "platform": spec.platform, "gl": {"renderer": DRIVER}}
    (out / "manifest.json").write_text(json.dumps(manifest))


def install(config) -> None:
    from dodgeshade.pytest_plugin import RENDER

    config.stash[RENDER] = fake_render


CONFTEST = """
import golden_fakes


def pytest_configure(config):
    golden_fakes.install(config)
"""
