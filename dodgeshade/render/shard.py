"""Rendering some frames of a run, in whatever process: the serial render, a local worker
process or a Dask worker. A shard reloads the config and the input script itself (and checks
that they are the ones the run was started with), re-simulates from tick 0 or from the latest
checkpoint before its first frame, creates its own GL context, and renders its frames."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade import test_hooks
from dodgeshade.errors import UserError
from dodgeshade.interrupts import InterruptGuard


@dataclass(frozen=True)
class RenderJob:
    """Everything a worker needs to render frames of one run (picklable, paths not objects)."""

    out: str
    config_path: str
    config_sha256: str
    inputs_path: str | None
    inputs_sha256: str | None
    width: int
    height: int
    samples: int
    shading: str
    platform: str
    image_format: str
    png_level: int
    depth: bool
    config_overrides: dict | None = None
    checkpoints: str | None = None
    gl_threads: int | None = None  # LP_NUM_THREADS for llvmpipe in worker processes
    scene_data: bool = False  # each record also carries the frame's "scene" (dodgeshade/frame/scene_data.py)
    # The files' bytes, for workers that cannot read the paths (another machine); None: read the paths.
    config_bytes: bytes | None = field(default=None, repr=False)
    inputs_bytes: bytes | None = field(default=None, repr=False)


def with_input_bytes(job: RenderJob) -> RenderJob:
    """`job` carrying its config's and input script's bytes, so a worker needs neither file."""
    from dataclasses import replace

    config = Path(job.config_path).read_bytes()
    inputs = Path(job.inputs_path).read_bytes() if job.inputs_path is not None else None
    return replace(job, config_bytes=config, inputs_bytes=inputs)


@dataclass
class ShardResult:
    frames: list[int]
    first_state_hash: str | None
    records: list[dict]
    gl: dict
    programs: int  # GL programs compiled (constant after the first frame)
    methods: list[str] = field(default_factory=list)  # the shading methods they are
    files: dict[int, bytes] = field(default_factory=dict)  # with collect: the frame files, for the client to write


def file_sha256(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_job_inputs(job: RenderJob):
    """The config and input script of `job`, refusing files that changed since the run began."""
    from dodgeshade.config import load_config, parse_config
    from dodgeshade.inputs.script import parse_script, read_script

    if job.config_bytes is not None:
        config = parse_config(job.config_bytes, job.config_path, job.config_overrides)
    else:
        config = load_config(job.config_path, overrides=job.config_overrides)
    if config.sha256 != job.config_sha256:
        raise UserError(
            f"changed since the run started (config sha256 {config.sha256}, the run's {job.config_sha256}); "
            "a shard must render the same scene.",
            path=job.config_path,
        )
    script = None
    if job.inputs_path is not None and job.inputs_bytes is not None:
        if hashlib.sha256(job.inputs_bytes).hexdigest() != job.inputs_sha256:
            raise UserError("changed since the run started; a shard must replay the same inputs.", path=job.inputs_path)
        script = parse_script(job.inputs_bytes.decode("utf-8"), job.inputs_path)
    elif job.inputs_path is not None:
        if file_sha256(job.inputs_path) != job.inputs_sha256:
            raise UserError("changed since the run started; a shard must replay the same inputs.", path=job.inputs_path)
        script = read_script(job.inputs_path)
    return config, script


def output_error(job: RenderJob, exc: OSError) -> UserError:
    return UserError(
        f"cannot write the frames ({exc.strerror or exc}); the run is incomplete and its manifest says so. "
        "Free some space (or fix the folder) and run the same command with --resume.",
        path=job.out,
    )


def render_shard(job: RenderJob, frames: list[int], collect: bool = False, progress=None) -> ShardResult:
    """Render `frames` (ascending) of `job`. Frame files are written into job.out (or, with
    `collect`, returned); each record is logged once its frame file is in place."""
    if job.gl_threads:
        os.environ["LP_NUM_THREADS"] = str(job.gl_threads)
    from dodgeshade.render.platform import select_platform

    select_platform(job.platform)
    import time

    from dodgeshade.frame.builder import FrameBuilder, needs_flat
    from dodgeshade.frame.scene import instance_capacities, load_resources
    from dodgeshade.render.encode import FrameWriter
    from dodgeshade.render.gl_renderer import GLRenderer
    from dodgeshade.runs.output import write_depth_file, write_frame_file
    from dodgeshade.runs.playthrough import Playthrough
    from dodgeshade.runs.records import RecordLog, frame_record
    from dodgeshade.sim.checkpoint import latest_checkpoint
    from dodgeshade.sim.state import state_hash

    config, script = load_job_inputs(job)
    tpf = config["game"]["ticks_per_frame"]
    resources = load_resources(config)
    builder = FrameBuilder(config, resources, job.width, job.height, job.shading)
    methods = builder.methods(needs_flat(script))
    scene = None
    if job.scene_data:
        from dodgeshade.frame.scene_data import SceneRecorder

        scene = SceneRecorder(builder)
    renderer = GLRenderer(
        resources,
        job.width,
        job.height,
        samples=job.samples,
        platform=job.platform,
        methods=methods,
        capacities=instance_capacities(config, resources),
    )
    play = Playthrough(config, script, inputs_sha256=job.inputs_sha256)
    if job.checkpoints and frames:
        found = latest_checkpoint(job.checkpoints, frames[0] * tpf, config.sha256, play.game.seed, job.inputs_sha256)
        if found is not None:
            play.restore(found)
    result = ShardResult(list(frames), None, [], renderer.gl_info, 0, sorted(methods))
    log = None if collect else RecordLog(job.out)

    def write(index: int, data: bytes) -> None:
        if collect:
            result.files[index] = data
            return
        try:
            write_frame_file(job.out, index, job.image_format, data)
        except OSError as exc:  # a full disk, a folder gone: no retry can help
            raise output_error(job, exc) from None

    def done(record: dict, encode_ms: float) -> None:
        record["encode_ms"] = round(encode_ms, 3)
        result.records.append(record)
        if log is not None:
            try:
                log.append(record)
            except OSError as exc:
                raise output_error(job, exc) from None
            test_hooks.stop_at(f"frame:{record['frame']}")
        if progress:
            progress(len(result.records))

    writer = FrameWriter(write, done, job.png_level, image_format=job.image_format)
    interrupts = InterruptGuard().start()  # a Ctrl-C that a GL callback swallowed still stops the loop
    try:
        for frame_index in frames:
            interrupts.check()
            started = time.perf_counter()
            play.advance_to(frame_index * tpf)
            sim_ms = (time.perf_counter() - started) * 1e3
            state = play.state
            if result.first_state_hash is None:
                result.first_state_hash = state_hash(state)
            frame = builder.describe(state, frame_index)
            color, depth, stats = renderer.render(frame, depth=job.depth)
            if depth is not None:
                write_depth_file(job.out, frame_index, depth)
            record = frame_record(frame_index, state, job.shading, stats, sim_ms)
            if scene is not None:
                record["scene"] = scene.record(frame, state)
            writer.submit(frame_index, color.copy(), record)
        interrupts.check()
        writer.close()
    except BaseException:
        writer.abandon()
        interrupts.check()  # whatever ctypes made of the KeyboardInterrupt, it was one
        raise
    finally:
        interrupts.stop()
        if log is not None:
            log.close()
        result.programs = renderer.program_count()
        renderer.delete()
    return result
