"""A render's output folder: frames, metrics, manifest; every file appears atomically.

    OUT/frames/frame_000123.png   one per rendered frame (six digits or more); .npy with --format npy
    OUT/depth/frame_000123.npy    window-space depth, float32, only with --depth
    OUT/metrics.jsonl             one JSON object per rendered frame, in frame order (when complete)
    OUT/cameras.jsonl             camera, lights and actors of every frame, only with --scene-data
    OUT/manifest.json             the run: inputs, environment, frame range, complete or not
    OUT/.partial-metrics/         records of a run in progress (see records.py)
"""

from __future__ import annotations

import io
import json
import os
import shutil
from pathlib import Path

import numpy as np

from dodgeshade.atomic import write_bytes_atomic, write_text_atomic
from dodgeshade.errors import UserError
from dodgeshade.render.records import PARTIAL_DIR, clear_records, read_records

OUR_FILES = ("frames", "depth", "metrics.jsonl", "cameras.jsonl", "manifest.json", "contact_sheet.png", "preview.gif",
             "preview.mp4", PARTIAL_DIR)  # fmt: skip
# Manifest fields that must match for --resume to continue a run (the rest describe the attempt).
RESUME_KEYS = ("config_sha256", "seed", "inputs_sha256", "frames", "size", "samples", "shading", "format", "png_level",
               "depth", "scene_data")  # fmt: skip


def frame_name(index: int, image_format: str = "png") -> str:
    return f"frame_{index:06d}.{image_format}"


def write_frame_file(out: str | Path, index: int, image_format: str, data: bytes) -> None:
    write_bytes_atomic(Path(out) / "frames" / frame_name(index, image_format), data)


def write_depth_file(out: str | Path, index: int, depth: np.ndarray) -> None:
    folder = Path(out) / "depth"
    folder.mkdir(exist_ok=True)
    buffer = io.BytesIO()
    np.save(buffer, depth)
    write_bytes_atomic(folder / f"frame_{index:06d}.npy", buffer.getvalue())


def _check_writable(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise UserError("exists and is not a folder; give --out a folder.", path=path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot be created: {exc.strerror}.", path=path) from None
    if not os.access(path, os.W_OK):
        raise UserError("is not writable; choose a folder you can write to.", path=path)


class OutputFolder:
    def __init__(self, path: str | Path, image_format: str = "png"):
        self.path = Path(path)
        self.image_format = image_format

    @property
    def manifest_path(self) -> Path:
        return self.path / "manifest.json"

    def start_new(self, force: bool) -> None:
        """An empty folder, or (with force) one whose previous render is removed."""
        _check_writable(self.path)
        existing = sorted(p.name for p in self.path.iterdir())
        if existing and not force:
            shown = ", ".join(existing[:5]) + (", ..." if len(existing) > 5 else "")
            raise UserError(
                f"is not empty (it holds {shown}); choose an empty folder, pass --force to replace a previous "
                "render there, or --resume to finish an interrupted one.",
                path=self.path,
            )
        for name in OUR_FILES:
            target = self.path / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
        (self.path / "frames").mkdir()

    def resume(self, manifest: dict) -> dict[int, dict]:
        """Check that the folder holds an earlier attempt at this very run; return the records
        of the frames it finished (frame file and record both present)."""
        _check_writable(self.path)
        try:
            previous = json.loads(self.manifest_path.read_text())
        except (OSError, ValueError):
            raise UserError("holds no readable manifest.json, so there is no run to resume; render without --resume.",
                            path=self.path) from None  # fmt: skip
        different = [k for k in RESUME_KEYS if previous.get(k) != manifest.get(k)]
        if different:
            k = different[0]
            raise UserError(
                f"holds a different run ({k} was {previous.get(k)!r}, this command's is {manifest.get(k)!r}); "
                "resume with the same command, or render into another folder.",
                path=self.manifest_path,
            )
        (self.path / "frames").mkdir(exist_ok=True)
        done = read_records(self.path)
        if previous.get("complete") and (self.path / "metrics.jsonl").exists():
            for line in (self.path / "metrics.jsonl").read_text().splitlines():
                record = json.loads(line)
                done[record["frame"]] = record
        return {i: r for i, r in done.items() if (self.path / "frames" / frame_name(i, self.image_format)).exists()}

    def write_manifest(self, manifest: dict) -> None:
        write_text_atomic(self.manifest_path, json.dumps(manifest, indent=2) + "\n")

    def finish(self, records: list[dict], scene_data: bool = False) -> list[str]:
        """The merged metrics, in frame order (and with `scene_data` the cameras, which the
        records carry as "scene" until here), then the partial logs go. Returns the names written."""
        ordered = sorted(records, key=lambda r: r["frame"])
        metrics = [{k: v for k, v in r.items() if k != "scene"} for r in ordered]
        write_text_atomic(self.path / "metrics.jsonl", "".join(json.dumps(r) + "\n" for r in metrics))
        written = ["metrics.jsonl"]
        if scene_data:
            earlier = self._cameras()  # frames a resumed run did not render again
            cameras = [{"frame": r["frame"], "tick": r["tick"], **r["scene"]} if "scene" in r else earlier[r["frame"]]
                       for r in ordered if "scene" in r or r["frame"] in earlier]  # fmt: skip
            write_text_atomic(self.path / "cameras.jsonl", "".join(json.dumps(c) + "\n" for c in cameras))
            written.append("cameras.jsonl")
        clear_records(self.path)
        return written

    def _cameras(self) -> dict[int, dict]:
        try:
            lines = (self.path / "cameras.jsonl").read_text().splitlines()
        except OSError:
            return {}
        return {c["frame"]: c for c in map(json.loads, lines)}
