"""A render's output folder: frames, metrics, manifest; every file appears atomically.

    OUT/frames/frame_000123.png   one per rendered frame (six digits or more)
    OUT/depth/frame_000123.npy    window-space depth, float32, only with --depth
    OUT/metrics.jsonl             one JSON object per rendered frame, in frame order
    OUT/manifest.json             the run: inputs, environment, frame range, complete or not
"""

from __future__ import annotations

import io
import json
import os
import shutil
from pathlib import Path

import numpy as np

from dodgeshade.atomic import partial_name, write_bytes_atomic, write_text_atomic
from dodgeshade.errors import UserError

OUR_FILES = ("frames", "depth", "metrics.jsonl", "manifest.json", "contact_sheet.png", "preview.gif")


def frame_name(index: int) -> str:
    return f"frame_{index:06d}.png"


class OutputFolder:
    def __init__(self, path: str | Path, force: bool):
        self.path = Path(path)
        self._prepare(force)
        self.frames = self.path / "frames"
        self.frames.mkdir(parents=True, exist_ok=True)
        self._metrics = open(partial_name(self.path / "metrics.jsonl"), "w", encoding="utf-8", newline="\n")

    def _prepare(self, force: bool) -> None:
        if self.path.exists() and not self.path.is_dir():
            raise UserError("exists and is not a folder; give --out a folder.", path=self.path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot be created: {exc.strerror}.", path=self.path) from None
        if not os.access(self.path, os.W_OK):
            raise UserError("is not writable.", path=self.path)
        existing = sorted(p.name for p in self.path.iterdir())
        if not existing:
            return
        if not force:
            shown = ", ".join(existing[:5]) + (", ..." if len(existing) > 5 else "")
            raise UserError(
                f"is not empty (it holds {shown}); choose an empty folder or pass --force to replace a previous render there.",
                path=self.path,
            )
        for name in OUR_FILES:
            target = self.path / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()

    def write_frame(self, index: int, png: bytes) -> None:
        write_bytes_atomic(self.frames / frame_name(index), png)

    def write_depth(self, index: int, depth: np.ndarray) -> None:
        folder = self.path / "depth"
        folder.mkdir(exist_ok=True)
        buffer = io.BytesIO()
        np.save(buffer, depth)
        write_bytes_atomic(folder / f"frame_{index:06d}.npy", buffer.getvalue())

    def write_metrics(self, record: dict) -> None:
        self._metrics.write(json.dumps(record, sort_keys=False) + "\n")
        self._metrics.flush()

    def write_manifest(self, manifest: dict) -> None:
        write_text_atomic(self.path / "manifest.json", json.dumps(manifest, indent=2) + "\n")

    def finish(self) -> None:
        """Metrics appear under their name only when the run is complete."""
        self._metrics.close()
        os.replace(partial_name(self.path / "metrics.jsonl"), self.path / "metrics.jsonl")

    def abandon(self) -> None:
        self._metrics.close()
