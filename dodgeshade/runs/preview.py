"""A look at a whole run: an H.264 MP4 of every frame (through PyAV, the `preview` extra), a
contact sheet, and on request an animated GIF of thumbnails.

The MP4 is what a browser plays: H.264 in yuv420p (the only chroma layout browsers decode),
even width and height (yuv420p halves both), and the index at the front of the file
(`faststart`), so that playback starts before the whole file has arrived."""

from __future__ import annotations

import io
import math
import os
from fractions import Fraction
from pathlib import Path

import numpy as np

THUMB_WIDTH = 320
SHEET_FRAMES = 16
GIF_FRAMES = 150
MP4_CRF = 28  # half the size of x264's default 23, still clear at preview sizes
MP4_PRESET = "veryfast"  # measured against "medium" in docs/watching.md


def mp4_missing() -> str | None:
    """Why --preview cannot write an MP4 here, or None: PyAV imports (not only is installed:
    a broken install is found before the first frame, not after the last) and has H.264."""
    import importlib.util

    hint = "pip install 'dodgeshade[preview]'"
    if importlib.util.find_spec("av") is None:
        return f"--preview writes an H.264 MP4 through PyAV, which is not installed; {hint}."
    try:
        import av

        av.codec.Codec("libx264", "w")
    except Exception as exc:  # any failure to import or to find the encoder: the install is broken
        why = f"{type(exc).__name__}: {exc}"
        return f"--preview writes an H.264 MP4 through PyAV, which cannot be used here ({why}); {hint}."
    return None


def read_frame(path: Path) -> np.ndarray:
    """A frame file (PNG or .npy) as RGB."""
    if path.suffix == ".npy":
        return np.load(path)
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def write_mp4(path: Path, images, fps: float) -> None:
    """`images` (RGB arrays, in order) as H.264 (yuv420p, faststart), written atomically. An
    odd width or height loses its last column or row."""
    import av

    from dodgeshade.outputs.atomic import partial_name

    partial = partial_name(path)
    try:
        with av.open(str(partial), mode="w", format="mp4", options={"movflags": "+faststart"}) as container:
            stream = None
            for rgb in images:
                height, width = rgb.shape[0] & ~1, rgb.shape[1] & ~1
                if stream is None:
                    stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
                    stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
                    stream.options = {"crf": str(MP4_CRF), "preset": MP4_PRESET}
                frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb[:height, :width]), format="rgb24")
                container.mux(stream.encode(frame))
            if stream is not None:
                container.mux(stream.encode(None))
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


class PreviewCollector:
    def __init__(self, frames: range, fps: float):
        self.frames = frames
        self.fps = fps
        self.every = max(1, math.ceil(len(frames) / GIF_FRAMES))
        self.thumbs: dict[int, np.ndarray] = {}

    def wants(self, position: int) -> bool:
        """A thumbnail of every `every`-th frame (and of the last) is kept."""
        return position % self.every == 0 or position == len(self.frames) - 1

    def offer(self, position: int, index: int, rgb: np.ndarray) -> None:
        if not self.wants(position):
            return
        from PIL import Image

        image = Image.fromarray(rgb)
        height = max(1, round(image.height * THUMB_WIDTH / image.width))
        self.thumbs[index] = np.asarray(image.resize((THUMB_WIDTH, height), Image.Resampling.BILINEAR))

    def contact_sheet(self) -> bytes:
        from PIL import Image, ImageDraw

        indices = sorted(self.thumbs)
        picks = [
            indices[round(i * (len(indices) - 1) / max(1, SHEET_FRAMES - 1))]
            for i in range(min(SHEET_FRAMES, len(indices)))
        ]
        picks = sorted(set(picks))
        cols = min(4, len(picks))
        rows = math.ceil(len(picks) / cols)
        th, tw = self.thumbs[picks[0]].shape[:2]
        sheet = Image.new("RGB", (cols * tw, rows * (th + 14)), (20, 20, 24))
        draw = ImageDraw.Draw(sheet)
        for k, index in enumerate(picks):
            x, y = (k % cols) * tw, (k // cols) * (th + 14)
            sheet.paste(Image.fromarray(self.thumbs[index]), (x, y + 14))
            draw.text((x + 3, y + 1), f"frame {index}", fill=(230, 230, 230))
        buffer = io.BytesIO()
        sheet.save(buffer, format="PNG")
        return buffer.getvalue()

    def gif(self) -> bytes:
        from PIL import Image

        images = [Image.fromarray(self.thumbs[i]) for i in sorted(self.thumbs)]
        duration = max(20, round(1000 * self.every / self.fps))
        buffer = io.BytesIO()
        images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0)
        return buffer.getvalue()
