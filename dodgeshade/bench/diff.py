"""Diff speed: one 640 x 480 frame against its golden, as `dodgeshade diff` does it per frame
(read both files, decode, gates, metrics), for identical and for differing frames."""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np

from dodgeshade.bench.timing import interleaved

WIDTH, HEIGHT = 640, 480


def synthetic_frame(seed: int = 7) -> np.ndarray:
    """A frame with what renders have: smooth shading, flat-coloured boxes, a textured floor."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float32)
    frame = np.empty((HEIGHT, WIDTH, 3), np.float32)
    frame[:] = np.stack([40 + 60 * y / HEIGHT, 50 + 40 * x / WIDTH, 90 + 50 * (1 - y / HEIGHT)], axis=2)
    floor = y > HEIGHT * 0.55
    texture = rng.integers(-6, 7, size=(HEIGHT, WIDTH, 1))  # per-pixel grain, as texture sampling gives
    frame[floor] = (np.array([120, 110, 95], np.float32) + texture[floor]) * (0.6 + 0.4 * (y[floor, None] / HEIGHT))
    for _ in range(12):
        x0, y0 = int(rng.integers(0, WIDTH - 60)), int(rng.integers(0, HEIGHT - 60))
        w, h = int(rng.integers(12, 60)), int(rng.integers(12, 60))
        shade = np.linspace(1.0, 0.6, w, dtype=np.float32)[None, :, None]
        frame[y0 : y0 + h, x0 : x0 + w] = rng.integers(30, 230, size=3).astype(np.float32) * shade
    return np.clip(frame + 0.5, 0, 255).astype(np.uint8)


def _png(pixels: np.ndarray, level: int) -> bytes:
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG", compress_level=level)
    return out.getvalue()


def bench_diff(quick: bool) -> dict:
    from dodgeshade.diff.gates import Gates
    from dodgeshade.diff.metrics import flip_available
    from dodgeshade.diff.paths import compare_frame

    repeats = 15 if quick else 101
    golden = synthetic_frame()
    sprite = golden.copy()
    sprite[200:204, 300:304] = (255, 0, 255)  # a wrong 4 x 4 sprite: fails the blob gate
    plus_one = np.minimum(golden.astype(np.uint16) + 1, 255).astype(np.uint8)  # every pixel: full-frame metrics
    gates = Gates()
    with tempfile.TemporaryDirectory(prefix="dodgeshade-bench-") as tmp:
        folder = Path(tmp)
        files = {
            "golden.png": _png(golden, 6),
            "same.png": _png(golden, 6),  # a second file with the same bytes
            "reencoded.png": _png(golden, 1),  # the same pixels, other bytes: decoded and compared
            "sprite.png": _png(sprite, 6),
            "plus_one.png": _png(plus_one, 6),
        }
        for name, data in files.items():
            (folder / name).write_bytes(data)
        expect = {
            "same.png": "identical",
            "reencoded.png": "identical",
            "sprite.png": "differ",
            "plus_one.png": "within_tolerance",
        }
        for name, status in expect.items():
            found = compare_frame("frame", [folder / "golden.png"], folder / name, gates).status
            assert found == status, (
                f"the benchmark's {name} case is {found}, not {status}; its timing would mean nothing"
            )

        def case(name):
            return lambda: compare_frame("frame", [folder / "golden.png"], folder / name, gates)

        cases = {
            "identical files": case("same.png"),
            "identical pixels, other bytes": case("reencoded.png"),
            "differing: a wrong 4 x 4 sprite": case("sprite.png"),
            "differing: +1 count everywhere": case("plus_one.png"),
        }
        timings = interleaved(cases, repeats, {name: 1 for name in cases})
    return {
        "size": [WIDTH, HEIGHT],
        "png_bytes": len(files["golden.png"]),
        "repeats": repeats,
        "flip_installed": flip_available(),
        "cases": [t.as_dict() for t in timings.values()],
    }


def diff_table(result: dict) -> list[str]:
    w, h = result["size"]
    lines = [
        f"Diff, one {w} x {h} frame against its golden (read, decode, gates, metrics; PNG of "
        f"{result['png_bytes'] / 1024:,.0f} KiB), {result['repeats']} runs, interleaved"
        + ("; FLIP installed and computed" if result["flip_installed"] else "")
        + ":",
        "",
        "| case | ms per frame (median) | min - max | frames/s |",
        "|---|---:|---:|---:|",
    ]
    for case in result["cases"]:
        samples = case["samples_s"]
        lines.append(
            f"| {case['name']} | {case['median_s'] * 1000:.2f} | {min(samples) * 1000:.2f} - "
            f"{max(samples) * 1000:.2f} | {case['rate_median']:,.0f} |"
        )
    return lines
