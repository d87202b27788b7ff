"""`dodgeshade render`: the coordinator. It checks the job, prepares the output folder (new,
replaced, or resumed), splits the frames still to do into contiguous shards, runs them (here,
on local worker processes or on a Dask cluster), checks each shard's state hash at its first
frame against the serial simulation, merges the metrics in frame order and writes the
manifest. A run killed at any point leaves only complete frames and a manifest that says
`"complete": false`; `--resume` renders only what is missing."""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript
from dodgeshade.render.framebuffer import check_size
from dodgeshade.render.platform import select_platform
from dodgeshade.runs.manifest import now
from dodgeshade.runs.options import FrameOptions
from dodgeshade.runs.shard import RenderJob, file_sha256
from dodgeshade.runs.workers import DaskExecutor, Executor, LocalWorkers, SerialExecutor, split
from dodgeshade.sim.state import state_hash
from dodgeshade.versions import package_versions


class Interrupted(UserError):
    exit_code = 130  # as for SIGINT


@dataclass
class RenderOptions(FrameOptions):
    platform: str = "auto"
    depth: bool = False
    force: bool = False
    preview: bool = False  # contact sheet and MP4
    preview_gif: bool = False
    scene_data: bool = False  # cameras.jsonl: camera, lights, actors per frame
    png_level: int = 1
    image_format: str = "png"
    resume: bool = False
    workers: int = 1
    scheduler: str | None = None
    scheduler_timeout: float = 10.0
    collect: bool = False
    checkpoints: str | None = None
    gl_threads: int | None = None


@dataclass
class RenderSummary:
    out: str
    frames: int  # frames in the run's range
    rendered: int  # frames rendered by this command (fewer when resuming)
    platform: str
    size: tuple[int, int]
    seconds: float
    render_ms_median: float
    encode_ms_median: float
    programs: int
    final_state_hash: str  # after the run's last tick, as simulate and verify print it
    last_frame_state_hash: str  # at the last rendered frame's tick
    metrics: list[dict] = field(default_factory=list, repr=False)
    finish_seconds: float = 0.0  # metrics merge, preview, manifest: after the last frame
    already_complete: bool = False  # --resume of a finished run: nothing was done
    manifest: dict = field(default_factory=dict, repr=False)
    written: list[str] = field(default_factory=list)  # files besides the frames, e.g. preview.mp4

    @property
    def fps(self) -> float:
        return self.rendered / self.seconds if self.seconds > 0 else float("inf")

    def as_dict(self) -> dict:
        """The summary as JSON: the manifest's names where they mean the same."""
        m = self.manifest
        keys = (
            "config",
            "config_sha256",
            "seed",
            "inputs",
            "source",
            "frames",
            "size",
            "samples",
            "shading",
            "format",
            "platform",
            "complete",
            "frames_written",
            "final_state_hash",
            "started",
            "ended",
            "workers",
        )
        return {
            "out": self.out,
            **{k: m.get(k) for k in keys},
            "rendered": self.rendered,
            "already_complete": self.already_complete,
            "seconds": round(self.seconds, 3),
            "finish_seconds": round(self.finish_seconds, 3),
            "frames_per_s": round(self.fps, 2) if self.rendered else None,
            "render_ms_median": self.render_ms_median if self.rendered else None,
            "encode_ms_median": self.encode_ms_median if self.rendered else None,
            "programs": m.get("programs"),
            "written": self.written,
        }


def serial_hashes(config: SceneConfig, script: InputScript | None, inputs_sha256, ticks: list[int]) -> dict[int, str]:
    """The state hash at each of `ticks`, from one serial simulation from tick 0."""
    from dodgeshade.runs.playthrough import Playthrough

    play = Playthrough(config, script, inputs_sha256=inputs_sha256)
    out = {}
    for tick in sorted(set(ticks)):
        play.advance_to(tick)
        out[tick] = state_hash(play.state)
    return out


def executor_for(options: RenderOptions) -> Executor:
    """Where the options say shards run: a Dask cluster, local worker processes, or here."""
    if options.scheduler:
        return DaskExecutor(options.scheduler, options.collect, options.scheduler_timeout)
    if options.workers > 1:
        return LocalWorkers(options.workers)
    return SerialExecutor()


@dataclass
class RunPlan:
    """A checked render job: which frames, with what, for whom."""

    frames: range
    job: RenderJob
    manifest: dict
    tick_rate: int
    ticks_per_frame: int
    ticks: int  # the run's length: the final state is the one after this many ticks


def plan_run(config: SceneConfig, options: RenderOptions, script: InputScript | None) -> RunPlan:
    """Every check that needs no output: frame range, size, assets, inputs."""
    from dodgeshade.frame.scene import load_resources
    from dodgeshade.output_paths import check_apart
    from dodgeshade.runs.manifest import Manifest, run_setup
    from dodgeshade.runs.output import OutputFolder

    chosen = select_platform(options.platform)  # before anything imports OpenGL
    game_values = config["game"]
    setup = run_setup(config, script, options.frames, options.size, options.samples)
    frames, width, height, samples, tpf = setup.frames, setup.width, setup.height, setup.samples, setup.ticks_per_frame
    ticks = setup.ticks
    check_size(width, height, samples)
    if options.collect and not options.scheduler:
        raise UserError("--collect only makes sense with --scheduler (local workers write into --out themselves).")
    inputs = {"CONFIG": config.path, "--inputs": script.path if script else None, "--checkpoints": options.checkpoints}
    check_apart(inputs, {}, {"--out": options.out})
    OutputFolder(options.out).check()
    if options.resume and not (Path(options.out) / "manifest.json").is_file():
        raise UserError(
            "holds no manifest.json, so there is no run to resume; render without --resume.", path=options.out
        )
    load_resources(config)  # every asset is checked here, before any output is touched
    if options.preview:
        from dodgeshade.runs.preview import mp4_missing

        if why := mp4_missing():
            raise UserError(why + " Or leave --preview out (--preview-gif needs only Pillow).")
    gl_threads = options.gl_threads
    if gl_threads is None and options.workers > 1 and not options.scheduler:
        gl_threads = max(1, (os.cpu_count() or 1) // options.workers)  # local workers share this machine's cores
    inputs_sha = file_sha256(script.path) if script else None
    job = RenderJob(
        out=str(Path(options.out).resolve()),
        config_path=str(Path(config.path).resolve()),
        config_sha256=config.sha256,
        inputs_path=str(Path(script.path).resolve()) if script else None,
        inputs_sha256=inputs_sha,
        width=width,
        height=height,
        samples=samples,
        shading=options.shading,
        platform=chosen,
        image_format=options.image_format,
        png_level=options.png_level,
        depth=options.depth,
        config_overrides=config.overrides,
        scene_data=options.scene_data,
        checkpoints=str(Path(options.checkpoints).resolve()) if options.checkpoints else None,
        gl_threads=gl_threads,
    )
    manifest = Manifest.new(
        "render",
        config,
        script,
        setup,
        config_file_sha256=config.file_sha256,
        inputs_sha256=inputs_sha,
        source="script" if script else "autopilot",
        ticks_per_frame=tpf,
        ticks=ticks,
        shading=options.shading,
        texture_filter=config.render.texture_filter,
        lighting=config["lighting"]["model"],
        format=options.image_format,
        png_level=options.png_level,
        depth=options.depth,
        scene_data=options.scene_data,
        preview=options.preview,
        preview_gif=options.preview_gif,
        platform=chosen,
        gl=None,
        programs=None,
        packages=package_versions(),
        final_state_hash=None,
        last_frame_state_hash=None,
        workers={
            "mode": "dask" if options.scheduler else ("local" if options.workers > 1 else "serial"),
            "count": options.workers,
            "scheduler": options.scheduler,
        },
    )
    return RunPlan(frames, job, manifest, game_values["tick_rate"], tpf, ticks)


def render_run(
    config: SceneConfig, options: RenderOptions, script: InputScript | None = None, progress=None
) -> RenderSummary:
    """`progress(total, initial)` makes the run's dodgeshade.progress.Progress (none: silent)."""
    plan = plan_run(config, options, script)
    executor = executor_for(options)  # a scheduler that does not answer fails before any output is touched
    try:
        return execute_run(plan, config, script, options, executor, progress)
    finally:
        executor.close()


def execute_run(
    plan: RunPlan,
    config,
    script,
    options: RenderOptions,
    executor: Executor,
    progress: Callable[[int, int], object] | None = None,
) -> RenderSummary:
    """Render `plan` on `executor`, holding the output folder's lock throughout. `progress(total,
    initial)` makes the bar that counts the frames of the run's range (dodgeshade.progress)."""
    from dodgeshade.runs.output import OutputFolder

    out = OutputFolder(options.out, "render", options.image_format)
    out.open()  # the folder's lock: no other run writes it until this one ends
    try:
        return _execute_locked(plan, config, script, options, executor, out, progress)
    finally:
        out.close()


def _execute_locked(
    plan: RunPlan, config, script, options: RenderOptions, executor: Executor, out, progress
) -> RenderSummary:
    from dodgeshade.runs.records import RecordLog, read_records

    frames, job, manifest = plan.frames, plan.job, plan.manifest
    if options.resume:
        with _writing(options.out):
            done = out.resume(manifest)
        finished = _finished_run(out, frames, done)
        if finished is not None:  # nothing to do, so nothing is written
            previous = finished_manifest(out)
            return _summary(
                out,
                job,
                frames,
                finished,
                [],
                [],
                previous.get("final_state_hash"),
                0.0,
                manifest=previous,
                already_complete=True,
            )
    with _writing(options.out):
        if not options.resume:
            done = out.start_new(manifest, options.force) or {}
        out.write_manifest(manifest)
    todo = [f for f in frames if f not in done]
    began = time.perf_counter()
    results = []
    if todo:
        bar = progress(len(frames), len(done)) if progress else None
        shards = split(todo, 1 if executor.name == "serial" else max(options.workers, 1))

        def remaining(shard_frames):
            finished = read_records(job.out)
            return [f for f in shard_frames if f not in finished]

        try:
            counted = (lambda n: bar.update(len(done) + n)) if bar is not None else None
            results = executor.run(job, shards, remaining, counted)
            if bar is not None:
                bar.update(len(frames))
        except KeyboardInterrupt:
            have = len(set(done) | set(read_records(job.out)))
            manifest.update(ended=now(), frames_written=have, interrupted=True)
            out.write_manifest(manifest)
            raise Interrupted(
                f"interrupted with {have} of {len(frames)} frames done; run the same command with --resume to "
                f"render the rest.",
                path=options.out,
            ) from None
        finally:
            if bar is not None:
                bar.close(failed=sys.exc_info()[0] is not None)
        if options.collect:
            _write_collected(out, job, results, RecordLog)
    elapsed = time.perf_counter() - began
    final_hash = _check_shard_hashes(config, script, job.inputs_sha256, plan.ticks_per_frame, results, plan.ticks)
    records = {**done, **read_records(job.out)}
    missing = [f for f in frames if f not in records]
    if missing:
        raise UserError(
            f"{len(missing)} frames (the first {missing[0]}) were not rendered; run the same command with --resume.",
            path=options.out,
        )
    ordered = [records[f] for f in frames]
    written = []
    with _writing(options.out):
        written += out.finish(ordered, scene_data=options.scene_data)
        if options.preview or options.preview_gif:
            written += _write_preview(out, frames, plan.tick_rate / plan.ticks_per_frame, options)
        if results:
            manifest["gl"] = results[0].gl
            manifest["programs"] = results[0].methods
        manifest.update(
            complete=True,
            ended=now(),
            frames_written=len(ordered),
            final_state_hash=final_hash,
            last_frame_state_hash=ordered[-1]["state_hash"],
        )
        if options.resume:
            manifest["resumed"] = True
        out.write_manifest(manifest)
    finish = time.perf_counter() - began - elapsed
    fresh = [records[f] for f in todo]
    return _summary(out, job, frames, ordered, fresh, results, final_hash, elapsed, finish, manifest, written=written)


def _summary(
    out,
    job,
    frames,
    ordered,
    fresh,
    results,
    final_hash,
    seconds,
    finish=0.0,
    manifest=None,
    already_complete=False,
    written=(),
) -> RenderSummary:
    return RenderSummary(
        out=str(out.path),
        frames=len(frames),
        rendered=len(fresh),
        platform=job.platform,
        size=(job.width, job.height),
        seconds=seconds,
        render_ms_median=statistics.median(r["render_ms"] for r in fresh) if fresh else 0.0,
        encode_ms_median=statistics.median(r["encode_ms"] for r in fresh) if fresh else 0.0,
        programs=results[0].programs if results else 0,
        final_state_hash=final_hash,
        last_frame_state_hash=ordered[-1]["state_hash"],
        metrics=ordered,
        finish_seconds=finish,
        already_complete=already_complete,
        manifest=manifest or {},
        written=list(written),
    )


def _finished_run(out, frames: range, done: dict[int, dict]) -> list[dict] | None:
    """The records of a run that --resume finds complete (every frame, merged metrics), else None."""
    previous = finished_manifest(out)
    if previous.get("complete") and all(f in done for f in frames) and (out.path / "metrics.jsonl").is_file():
        return [done[f] for f in frames]
    return None


def finished_manifest(out) -> dict:
    from dodgeshade.runs.manifest import Manifest

    return Manifest.read(out.path) or {}


@contextmanager
def _writing(out: str):
    """Turn a failed write of the run's own files (a full disk, a vanished folder) into a clear error."""
    try:
        yield
    except OSError as exc:
        raise UserError(
            f"cannot write the run's files ({exc.strerror or exc}); the run is not complete. Free some space (or fix "
            "the folder) and run the same command with --resume.",
            path=out,
        ) from None


def _check_shard_hashes(config, script, inputs_sha, tpf, results, final_tick: int | None = None) -> str | None:
    """Every shard's state at its first frame must be the serial simulation's. Returns the state
    hash after `final_tick` (the run's last), from the same serial simulation."""
    starts = [(r.frames[0], r.first_state_hash) for r in results if r.frames and r.first_state_hash]
    ticks = [frame * tpf for frame, _ in starts] + ([final_tick] if final_tick is not None else [])
    if not ticks:
        return None
    expected = serial_hashes(config, script, inputs_sha, ticks)
    for frame, found in starts:
        if expected[frame * tpf] != found:
            raise UserError(
                f"the shard starting at frame {frame} reached state hash {found} there, but the serial simulation "
                f"reaches {expected[frame * tpf]}; a worker simulates differently (another platform or version?), "
                "so its frames are not merged."
            )
    return expected.get(final_tick)


def _write_collected(out, job, results, record_log) -> None:
    from dodgeshade.runs.output import write_frame_file

    log = record_log(out.path)
    try:
        for result in results:
            for record in result.records:
                write_frame_file(out.path, record["frame"], job.image_format, result.files[record["frame"]])
                log.append(record)
    finally:
        log.close()


def _write_preview(out, frames, fps: float, options: RenderOptions) -> list[str]:
    """The contact sheet and MP4 (--preview) and the GIF (--preview-gif); returns their names."""
    from dodgeshade.atomic import write_bytes_atomic
    from dodgeshade.runs.output import frame_name
    from dodgeshade.runs.preview import PreviewCollector, read_frame, write_mp4

    preview = PreviewCollector(frames, fps)

    def images(every_frame: bool):
        """Each frame read once, for the MP4 and the thumbnails alike."""
        for position, index in enumerate(frames):
            if every_frame or preview.wants(position):
                rgb = read_frame(out.path / "frames" / frame_name(index, out.image_format))
                preview.offer(position, index, rgb)
                yield rgb

    written = []
    if options.preview:
        write_mp4(out.path / "preview.mp4", images(True), fps)
        written.append("preview.mp4")
    else:
        for _ in images(False):
            pass
    write_bytes_atomic(out.path / "contact_sheet.png", preview.contact_sheet())
    written.append("contact_sheet.png")
    if options.preview_gif:
        write_bytes_atomic(out.path / "preview.gif", preview.gif())
        written.append("preview.gif")
    return written
