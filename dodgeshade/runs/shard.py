"""Rendering some frames of a run, in whatever process: the serial render, a local worker
process or a Dask worker. A shard takes its job's config and input script as the spec holds
them (loaded in this process, or read again and checked against their sha256s in a worker),
simulates from tick 0 or from the latest checkpoint before its first frame, creates its own
GL context, and renders its frames. Asked to, it simulates on to the run's last tick and
reports the state hash there, so that a serial run simulates once."""

from __future__ import annotations

import os
import time
from contextlib import ExitStack
from dataclasses import dataclass, field

from dodgeshade import test_hooks
from dodgeshade.errors import UserError
from dodgeshade.frame.builder import needs_flat
from dodgeshade.interrupts import InterruptGuard
from dodgeshade.runs.frame_writer import FrameWriter
from dodgeshade.runs.output import write_depth_file, write_frame_file
from dodgeshade.runs.playthrough import Playthrough
from dodgeshade.runs.records import RecordLog, frame_record
from dodgeshade.runs.spec import RenderSpec
from dodgeshade.sim.checkpoint import latest_checkpoint
from dodgeshade.sim.state import state_hash


@dataclass(frozen=True)
class RenderJob:
    """Everything a worker needs to render frames of one run (picklable): the spec, resolved
    (its size, samples and platform chosen), and the paths it writes and reads."""

    spec: RenderSpec
    out: str  # the output folder, absolute
    checkpoints: str | None = None  # a folder of checkpoints to start shards from
    gl_threads: int | None = None  # LP_NUM_THREADS for llvmpipe in worker processes

    def for_remote(self) -> RenderJob:
        """The job carrying its config's and input script's bytes, for a worker on another machine."""
        return RenderJob(self.spec.with_bytes(), self.out, self.checkpoints, self.gl_threads)


@dataclass
class ShardResult:
    frames: list[int]
    first_state_hash: str | None
    records: list[dict]
    gl: dict
    programs: int  # GL programs compiled (constant after the first frame)
    methods: list[str] = field(default_factory=list)  # the shading methods they are
    files: dict[int, bytes] = field(default_factory=dict)  # with collect: the frame files, for the client to write
    from_start: bool = False  # simulated from tick 0 in the coordinator's own process (no checkpoint)
    final_state_hash: str | None = None  # asked for: the state hash after the run's last tick


def output_error(job: RenderJob, exc: OSError) -> UserError:
    return UserError(
        f"cannot write the frames ({exc.strerror or exc}); the run is incomplete and its manifest says so. "
        "Free some space (or fix the folder) and run the same command with --resume.",
        path=job.out,
    )


class ShardOutput:
    """Where a shard's frames go: files written into the job's folder, each record logged once
    its frame is in place; or (`collect`) the files kept in the result for the client."""

    def __init__(self, job: RenderJob, result: ShardResult, collect: bool, frames_done=None):
        self.job, self.result, self.collect, self.frames_done = job, result, collect, frames_done
        self.log = None if collect else RecordLog(job.out)

    def write(self, index: int, data: bytes) -> None:
        if self.collect:
            self.result.files[index] = data
            return
        try:
            write_frame_file(self.job.out, index, self.job.spec.format, data)
        except OSError as exc:  # a full disk, a folder gone: no retry can help
            raise output_error(self.job, exc) from None

    def done(self, record: dict, encode_ms: float) -> None:
        record["encode_ms"] = round(encode_ms, 3)
        self.result.records.append(record)
        if self.log is not None:
            try:
                self.log.append(record)
            except OSError as exc:
                raise output_error(self.job, exc) from None
            test_hooks.stop_at(f"frame:{record['frame']}")
        if self.frames_done:
            self.frames_done(len(self.result.records))

    def close(self) -> None:
        if self.log is not None:
            self.log.close()


def _playthrough(job: RenderJob, frames: list[int]) -> tuple[Playthrough, bool]:
    """The run's playthrough, restored from the latest checkpoint before the first frame when
    the job names a folder of them; and whether it starts at tick 0."""
    spec = job.spec
    config = spec.scene
    play = Playthrough(config, spec.script, inputs_sha256=spec.inputs.sha256 if spec.inputs else None)
    if job.checkpoints and frames:
        tick = frames[0] * config["game"]["ticks_per_frame"]
        found = latest_checkpoint(job.checkpoints, tick, config.sha256, play.game.seed, play.inputs_sha256)
        if found is not None:
            play.restore(found)
            return play, False
    return play, True


def render_shard(
    job: RenderJob, frames: list[int], collect: bool = False, frames_done=None, final_tick: int | None = None
) -> ShardResult:
    """Render `frames` (ascending) of `job`. Frame files are written into job.out (or, with
    `collect`, returned); each record is logged once its frame file is in place. With
    `final_tick`, the simulation goes on to that tick and its state hash is reported."""
    if job.gl_threads:
        os.environ["LP_NUM_THREADS"] = str(job.gl_threads)
    from dodgeshade.render.platform import select_platform

    spec = job.spec
    select_platform(spec.platform)
    from dodgeshade.frame.scene_data import SceneRecorder
    from dodgeshade.render.pipeline import open_pipeline

    tpf = spec.scene["game"]["ticks_per_frame"]
    pipeline = open_pipeline(
        spec.scene,
        spec.size,
        platform=spec.platform,
        samples=spec.samples,
        shading=spec.shading,
        flat_possible=needs_flat(spec.script),
        resources=spec.resources,
        **spec.renderer_options(),
    )
    play, from_start = _playthrough(job, frames)
    renderer = pipeline.renderer
    methods = sorted(renderer.methods)
    result = ShardResult(list(frames), None, [], renderer.gl_info, 0, methods, from_start=from_start)
    scene = SceneRecorder(pipeline.builder) if spec.scene_data else None
    with ExitStack() as stack:
        stack.callback(pipeline.delete)
        stack.callback(lambda: setattr(result, "programs", renderer.program_count()))
        output = ShardOutput(job, result, collect, frames_done)
        stack.callback(output.close)
        writer = FrameWriter(output.write, output.done, spec.png_level, image_format=spec.format)
        interrupts = InterruptGuard().start()  # a Ctrl-C that a GL callback swallowed still stops the loop
        stack.callback(interrupts.stop)
        try:
            for index in frames:
                interrupts.check()
                started = time.perf_counter()
                play.advance_to(index * tpf)
                sim_ms = (time.perf_counter() - started) * 1e3
                state = play.state
                if result.first_state_hash is None:
                    result.first_state_hash = state_hash(state)
                frame, color, depth, stats = pipeline.render(state, index, depth=spec.depth)
                if depth is not None:
                    write_depth_file(job.out, index, depth)
                record = frame_record(index, state, spec.shading, stats, sim_ms)
                if scene is not None:
                    record["scene"] = scene.record(frame, state)
                writer.submit(index, color.copy(), record)
            interrupts.check()
            writer.close()
        except BaseException:
            writer.abandon()  # what is queued is dropped: only whole frames with their records stay
            interrupts.check()  # whatever ctypes made of the KeyboardInterrupt, it was one
            raise
    if final_tick is not None:
        play.advance_to(final_tick)
        result.final_state_hash = state_hash(play.state)
    return result
