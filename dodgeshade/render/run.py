"""`dodgeshade render`: simulate a run and render the frames asked for, with metrics and a manifest."""

from __future__ import annotations

import hashlib
import platform as host
import statistics
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from dodgeshade import __version__
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript
from dodgeshade.render.frames import frame_count, parse_frames
from dodgeshade.render.platform import select_platform
from dodgeshade.sim.keys import TAP_F
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash

MAX_FRAMEBUFFER_BYTES = 1 << 30


@dataclass
class RenderOptions:
    out: str
    frames: str | None = None
    size: tuple[int, int] | None = None
    shading: str = "auto"
    platform: str = "auto"
    samples: int | None = None
    depth: bool = False
    force: bool = False
    preview: bool = False
    png_level: int = 1


@dataclass
class RenderSummary:
    out: str
    frames: int
    platform: str
    size: tuple[int, int]
    seconds: float
    render_ms_median: float
    encode_ms_median: float
    programs: int
    final_state_hash: str
    metrics: list[dict] = field(default_factory=list, repr=False)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("inf")


def package_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": host.python_version(), "dodgeshade": __version__}
    for name in ("pyrender-maintained", "PyOpenGL", "numpy", "Pillow", "trimesh", "click", "scipy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def file_sha256(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_size(width: int, height: int, samples: int) -> None:
    from dodgeshade.render.framebuffer import framebuffer_bytes

    need = framebuffer_bytes(width, height, samples)
    if need > MAX_FRAMEBUFFER_BYTES:
        raise UserError(
            f"--size {width}x{height} with {samples} samples would need {need / (1 << 30):.1f} GiB of frame-buffer "
            f"memory; the limit is {MAX_FRAMEBUFFER_BYTES / (1 << 30):.0f} GiB. Use a smaller size or fewer --samples."
        )


def instance_capacities(config: SceneConfig, resources) -> dict[str, int]:
    from dodgeshade.scene import mesh_key

    capacities = {name: 1 for name in resources.meshes}
    for e in config.enemies:
        key = mesh_key("enemy", e.mesh)
        capacities[key] = sum(1 for other in config.enemies if other.mesh == e.mesh)
    capacities[mesh_key("item", config["items"]["mesh"])] = max(1, config["items"]["max_on_board"])
    capacities[mesh_key("star", config["render"]["star_mesh"])] = 2
    return capacities


def render_run(config: SceneConfig, options: RenderOptions, script: InputScript | None = None, progress=None) -> RenderSummary:
    chosen = select_platform(options.platform)  # before anything imports OpenGL

    from dodgeshade.describe import FrameBuilder
    from dodgeshade.inputs.sources import ScriptSource
    from dodgeshade.render.encode import FrameWriter
    from dodgeshade.render.output import OutputFolder
    from dodgeshade.render.preview import PreviewCollector
    from dodgeshade.scene import load_resources
    from dodgeshade.sim.game import Game
    from dodgeshade.simulate import make_source

    game_values = config["game"]
    ticks = script.ticks if script is not None else game_values["ticks"]
    tpf = game_values["ticks_per_frame"]
    source_text = f"{script.path}: {ticks} ticks" if script else f"game.ticks {ticks}"
    frames = parse_frames(options.frames, frame_count(ticks, tpf), f"{source_text} / ticks_per_frame {tpf}")
    width, height = options.size or (config["render"]["width"], config["render"]["height"])
    samples = options.samples or config["render"]["samples"]
    check_size(width, height, samples)
    resources = load_resources(config)
    builder = FrameBuilder(config, resources, width, height, options.shading)
    flat_possible = script is not None and any(ev.taps & TAP_F for ev in script.events.values())
    methods = builder.methods(flat_possible)
    out = OutputFolder(options.out, options.force)
    try:
        renderer = _start_renderer(resources, width, height, samples, chosen, methods, instance_capacities(config, resources))
    except BaseException:
        out.abandon()
        raise
    game = Game(config, script.seed if script else None)
    source = ScriptSource(script) if script else make_source(game, None)[0]
    started_at = datetime.now(timezone.utc).isoformat(timespec="seconds")
    manifest = {
        "complete": False,
        "command": sys.argv,
        "config": config.path,
        "config_sha256": config.sha256,
        "config_file_sha256": config.file_sha256,
        "seed": game.seed,
        "inputs": script.path if script else None,
        "inputs_sha256": file_sha256(script.path) if script else None,
        "source": "script" if script else "autopilot",
        "frames": {"start": frames.start, "stop": frames.stop, "step": frames.step, "count": len(frames)},
        "ticks_per_frame": tpf,
        "size": [width, height],
        "samples": samples,
        "shading": options.shading,
        "png_level": options.png_level,
        "depth": options.depth,
        "platform": chosen,
        "gl": renderer.gl_info,
        "programs": sorted(methods),
        "packages": package_versions(),
        "started": started_at,
        "ended": None,
        "frames_written": 0,
        "final_state_hash": None,
    }
    out.write_manifest(manifest)
    records = []
    preview = PreviewCollector(frames, game_values["tick_rate"] / tpf) if options.preview else None

    def frame_done(record, encode_ms):
        record["encode_ms"] = round(encode_ms, 3)
        out.write_metrics(record)
        records.append(record)
        if progress:
            progress(len(records), len(frames))

    writer = FrameWriter(out.write_frame, frame_done, options.png_level)
    wanted = iter(frames)
    next_frame = next(wanted, None)
    state = game.state
    began = time.perf_counter()
    try:
        sim_started = time.perf_counter()
        position = 0
        while next_frame is not None:
            while state.tick < next_frame * tpf:
                held, taps = source.keys(state)
                game.step(held, taps)
            sim_ms = (time.perf_counter() - sim_started) * 1e3
            frame = builder.describe(state, next_frame)
            color, depth, stats = renderer.render(frame, depth=options.depth)
            rgb = color.copy()  # the renderer reuses its buffer for the next frame
            if depth is not None:
                out.write_depth(next_frame, depth)
            if preview:
                preview.offer(position, next_frame, rgb)
            record = {
                "frame": next_frame,
                "tick": state.tick,
                "state_hash": state_hash(state),
                "score": state.score,
                "lives": state.lives,
                "game_over": state.game_over,
                "shading": options.shading if options.shading != "auto" else ("flat" if state.flat else "normal"),
                "party": state.party,
                "camera": CAMERA_NAMES[state.camera_mode],
                "draw_calls": stats.draw_calls,
                "triangles": stats.triangles,
                "sim_ms": round(sim_ms, 3),
                "render_ms": round(stats.render_ms, 3),
                "readback_ms": round(stats.readback_ms, 3),
            }
            writer.submit(next_frame, rgb, record)
            position += 1
            next_frame = next(wanted, None)
            sim_started = time.perf_counter()
        writer.close()
    except BaseException:
        writer.abandon()
        out.abandon()
        manifest.update(ended=datetime.now(timezone.utc).isoformat(timespec="seconds"), frames_written=len(records))
        out.write_manifest(manifest)
        renderer.delete()
        raise
    elapsed = time.perf_counter() - began
    programs = renderer.program_count()
    renderer.delete()
    out.finish()
    if preview:
        from dodgeshade.atomic import write_bytes_atomic

        write_bytes_atomic(out.path / "contact_sheet.png", preview.contact_sheet())
        write_bytes_atomic(out.path / "preview.gif", preview.gif())
    final_hash = records[-1]["state_hash"]
    manifest.update(complete=True, ended=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                    frames_written=len(records), final_state_hash=final_hash)  # fmt: skip
    out.write_manifest(manifest)
    return RenderSummary(
        out=str(out.path), frames=len(records), platform=chosen, size=(width, height), seconds=elapsed,
        render_ms_median=statistics.median(r["render_ms"] for r in records),
        encode_ms_median=statistics.median(r["encode_ms"] for r in records),
        programs=programs, final_state_hash=final_hash, metrics=records,
    )  # fmt: skip


def _start_renderer(resources, width, height, samples, platform, methods, capacities):
    from dodgeshade.render.gl_renderer import GLRenderer

    return GLRenderer(resources, width, height, samples=samples, platform=platform, methods=methods, capacities=capacities)
