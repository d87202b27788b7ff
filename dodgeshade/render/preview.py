"""A look at a whole run: a contact sheet and an animated GIF, from thumbnails kept while rendering."""

from __future__ import annotations

import io
import math

import numpy as np

THUMB_WIDTH = 320
SHEET_FRAMES = 16
GIF_FRAMES = 150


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
        picks = [indices[round(i * (len(indices) - 1) / max(1, SHEET_FRAMES - 1))] for i in range(min(SHEET_FRAMES, len(indices)))]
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
