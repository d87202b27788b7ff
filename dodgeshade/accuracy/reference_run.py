"""`dodgeshade reference`: simulate a run like `render` does and draw the frames asked for with
the float64 reference renderer.

    DIR/frames/frame_000123.png   the reference frame (8-bit RGB, as GL would store it)
    DIR/edges/frame_000123.png    its silhouette pixels (white; docs/accuracy.md)
    DIR/exact/frame_000123.npy    with --exact: the unquantised colour, float32 (H, W, 3)
    DIR/manifest.json             the run (config, frames, size, samples, lighting, texture filter)
"""

from __future__ import annotations

import io
import json
import shutil
import sys
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from dodgeshade.atomic import write_bytes_atomic, write_text_atomic
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript
from dodgeshade.runs.frame_range import frame_count, parse_frames
from dodgeshade.runs.options import FrameOptions
from dodgeshade.render.encode import encode_png
from dodgeshade.render.output import frame_name

OUR_FILES = ("frames", "edges", "exact", "manifest.json")


@dataclass
class ReferenceOptions(FrameOptions):
    exact: bool = False  # also write the unquantised colours


def prepare_output(path: Path, force: bool) -> None:
    """An empty folder, or with --force one whose dodgeshade files are removed; anything else
    in a non-empty folder is refused."""
    if path.exists() and not path.is_dir():
        raise UserError("exists and is not a folder; give --out a folder.", path=path)
    if path.exists() and any(path.iterdir()):
        if not force:
            raise UserError("is not empty; choose an empty folder or pass --force to replace a previous reference run.", path=path)
        others = [p.name for p in path.iterdir() if p.name not in OUR_FILES]
        if others:
            raise UserError(f"holds files that are not a reference run's ({', '.join(sorted(others)[:5])}); "
                            "--force replaces only dodgeshade's own files, so choose another folder.", path=path)  # fmt: skip
        for name in OUR_FILES:
            target = path / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
    for sub in ("frames", "edges"):
        (path / sub).mkdir(parents=True, exist_ok=True)


def frame_range(config: SceneConfig, script: InputScript | None, text: str | None) -> range:
    """The frames `--frames` picks, as `render` reads it."""
    ticks = script.ticks if script is not None else config["game"]["ticks"]
    tpf = config["game"]["ticks_per_frame"]
    source_text = f"{script.path}: {ticks} ticks" if script else f"game.ticks {ticks}"
    return parse_frames(text, frame_count(ticks, tpf), f"{source_text} / ticks_per_frame {tpf}")


def described_frames(config: SceneConfig, script: InputScript | None, frames: range, builder):
    """(index, Frame) of each frame asked for, the game advanced as `render` advances it."""
    from dodgeshade.runs.playthrough import Playthrough

    play = Playthrough(config, script)
    tpf = config["game"]["ticks_per_frame"]
    for index in frames:
        play.advance_to(index * tpf)
        yield index, builder.describe(play.state, index)


def reference_run(config: SceneConfig, options: ReferenceOptions, script: InputScript | None = None, progress=None) -> dict:
    """Render the frames asked for with the reference renderer; returns the manifest.
    `progress(total)` makes the run's dodgeshade.progress.Progress (none: silent)."""
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.reference.render import ReferenceRenderer
    from dodgeshade.frame.scene import load_resources

    frames = frame_range(config, script, options.frames)
    width, height = options.size or config.render.size
    samples = options.samples or config.render.samples
    resources = load_resources(config)
    renderer = ReferenceRenderer(resources, samples)  # refuses sample counts it does not emulate
    builder = FrameBuilder(config, resources, width, height, options.shading)
    out = Path(options.out)
    prepare_output(out, options.force)
    if options.exact:
        (out / "exact").mkdir(exist_ok=True)
    manifest = {
        "renderer": "reference", "complete": False, "command": sys.argv, "config": config.path,
        "config_sha256": config.sha256, "seed": script.seed if script else config["game"]["seed"],
        "inputs": script.path if script else None,
        "frames": {"start": frames.start, "stop": frames.stop, "step": frames.step, "count": len(frames)},
        "size": [width, height], "samples": samples, "shading": options.shading,
        "lighting": config["lighting"]["model"], "texture_filter": config.render.texture_filter,
        "started": datetime.now(timezone.utc).isoformat(timespec="seconds"), "frames_written": 0, "seconds_per_frame": None,
    }  # fmt: skip
    write_text_atomic(out / "manifest.json", json.dumps(manifest, indent=2) + "\n")
    began = time.perf_counter()
    bar = progress(len(frames)) if progress else None
    try:
        _render_frames(config, script, frames, builder, renderer, options, out, manifest, bar)
    finally:
        if bar is not None:
            bar.close(failed=sys.exc_info()[0] is not None)
    manifest.update(complete=True, ended=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                    seconds_per_frame=round((time.perf_counter() - began) / max(len(frames), 1), 3))  # fmt: skip
    write_text_atomic(out / "manifest.json", json.dumps(manifest, indent=2) + "\n")
    return manifest


def _render_frames(config, script, frames, builder, renderer, options, out, manifest, bar) -> None:
    for done, (index, frame) in enumerate(described_frames(config, script, frames, builder), start=1):
        image = renderer.render(frame)
        write_bytes_atomic(out / "frames" / frame_name(index), encode_png(image.color))
        write_bytes_atomic(out / "edges" / frame_name(index), encode_png(image.edges.astype(np.uint8) * 255))
        if options.exact:
            buffer = io.BytesIO()
            np.save(buffer, image.exact.astype(np.float32))
            write_bytes_atomic(out / "exact" / frame_name(index, "npy"), buffer.getvalue())
        manifest["frames_written"] = done
        if bar is not None:
            bar.update(done)
