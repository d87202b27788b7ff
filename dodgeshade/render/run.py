"""`dodgeshade render`: the coordinator. It checks the job, prepares the output folder (new,
replaced, or resumed), splits the frames still to do into contiguous shards, runs them (here,
on local worker processes or on a Dask cluster), checks each shard's state hash at its first
frame against the serial simulation, merges the metrics in frame order and writes the
manifest. A run killed at any point leaves only complete frames and a manifest that says
`"complete": false`; `--resume` renders only what is missing."""

from __future__ import annotations

import os
import platform as host
import statistics
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from dodgeshade import __version__
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript
from dodgeshade.render.framebuffer import check_size
from dodgeshade.render.platform import select_platform
from dodgeshade.render.shard import RenderJob, file_sha256
from dodgeshade.render.workers import DaskExecutor, Executor, LocalWorkers, SerialExecutor, split
from dodgeshade.runs.frame_range import frame_count, parse_frames
from dodgeshade.runs.options import FrameOptions
from dodgeshade.sim.state import state_hash


class Interrupted(UserError):
    exit_code = 130  # as for SIGINT


@dataclass
class RenderOptions(FrameOptions):
    platform: str = "auto"
    depth: bool = False
    preview: bool = False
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

    @property
    def fps(self) -> float:
        return self.rendered / self.seconds if self.seconds > 0 else float("inf")


def package_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": host.python_version(), "dodgeshade": __version__}
    for name in ("pyrender-maintained", "PyOpenGL", "numpy", "Pillow", "trimesh", "click", "scipy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def serial_hashes(config: SceneConfig, script: InputScript | None, inputs_sha256, ticks: list[int]) -> dict[int, str]:
    """The state hash at each of `ticks`, from one serial simulation from tick 0."""
    from dodgeshade.runs.playthrough import Playthrough

    play = Playthrough(config, script, inputs_sha256=inputs_sha256)
    out = {}
    for tick in sorted(set(ticks)):
        play.advance_to(tick)
        out[tick] = state_hash(play.state)
    return out


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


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

    chosen = select_platform(options.platform)  # before anything imports OpenGL
    game_values = config["game"]
    ticks = script.ticks if script is not None else game_values["ticks"]
    tpf = game_values["ticks_per_frame"]
    source_text = f"{script.path}: {ticks} ticks" if script else f"game.ticks {ticks}"
    frames = parse_frames(options.frames, frame_count(ticks, tpf), f"{source_text} / ticks_per_frame {tpf}")
    width, height = options.size or config.render.size
    samples = options.samples or config.render.samples
    check_size(width, height, samples)
    if options.collect and not options.scheduler:
        raise UserError("--collect only makes sense with --scheduler (local workers write into --out themselves).")
    load_resources(config)  # every asset is checked here, before any output is touched
    gl_threads = options.gl_threads
    if gl_threads is None and options.workers > 1 and not options.scheduler:
        gl_threads = max(1, (os.cpu_count() or 1) // options.workers)  # local workers share this machine's cores
    inputs_sha = file_sha256(script.path) if script else None
    job = RenderJob(
        out=str(Path(options.out).resolve()), config_path=str(Path(config.path).resolve()), config_sha256=config.sha256,
        inputs_path=str(Path(script.path).resolve()) if script else None, inputs_sha256=inputs_sha, width=width,
        height=height, samples=samples, shading=options.shading, platform=chosen, image_format=options.image_format,
        png_level=options.png_level, depth=options.depth, config_overrides=config.overrides,
        checkpoints=str(Path(options.checkpoints).resolve()) if options.checkpoints else None, gl_threads=gl_threads,
    )  # fmt: skip
    manifest = {
        "complete": False, "command": sys.argv, "config": config.path, "config_sha256": config.sha256,
        "config_file_sha256": config.file_sha256, "seed": script.seed if script else game_values["seed"],
        "inputs": script.path if script else None, "inputs_sha256": inputs_sha, "source": "script" if script else "autopilot",
        "frames": {"start": frames.start, "stop": frames.stop, "step": frames.step, "count": len(frames)},
        "ticks_per_frame": tpf, "ticks": ticks, "size": [width, height], "samples": samples, "shading": options.shading,
        "texture_filter": config["render"]["texture_filter"], "lighting": config["lighting"]["model"],
        "format": options.image_format, "png_level": options.png_level, "depth": options.depth, "platform": chosen,
        "gl": None, "programs": None, "packages": package_versions(), "started": _now(), "ended": None,
        "frames_written": 0, "final_state_hash": None, "last_frame_state_hash": None,
        "workers": {"mode": "dask" if options.scheduler else ("local" if options.workers > 1 else "serial"),
                    "count": options.workers, "scheduler": options.scheduler},
    }  # fmt: skip
    return RunPlan(frames, job, manifest, game_values["tick_rate"], tpf, ticks)


def render_run(config: SceneConfig, options: RenderOptions, script: InputScript | None = None, progress=None) -> RenderSummary:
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
    progress: Callable[[int, int], None] | None = None,
) -> RenderSummary:
    """Render `plan` on `executor`; `progress(done, total)` counts the frames of the run's range."""
    from dodgeshade.render.output import OutputFolder
    from dodgeshade.render.records import RecordLog, read_records

    frames, job, manifest = plan.frames, plan.job, plan.manifest
    out = OutputFolder(options.out, options.image_format)
    with _writing(options.out):
        done = out.resume(manifest) if options.resume else (out.start_new(options.force) or {})
        out.write_manifest(manifest)
    todo = [f for f in frames if f not in done]
    began = time.perf_counter()
    results = []
    if todo:
        shards = split(todo, 1 if executor.name == "serial" else max(options.workers, 1))

        def remaining(shard_frames):
            finished = read_records(job.out)
            return [f for f in shard_frames if f not in finished]

        try:
            counted = (lambda n: progress(len(done) + n, len(frames))) if progress else None
            results = executor.run(job, shards, remaining, counted)
        except KeyboardInterrupt:
            have = len(set(done) | set(read_records(job.out)))
            manifest.update(ended=_now(), frames_written=have, interrupted=True)
            out.write_manifest(manifest)
            raise Interrupted(
                f"interrupted with {have} of {len(frames)} frames done; run the same command with --resume to render the rest.",
                path=options.out,
            ) from None
        if options.collect:
            _write_collected(out, job, results, RecordLog)
    elapsed = time.perf_counter() - began
    final_hash = _check_shard_hashes(config, script, job.inputs_sha256, plan.ticks_per_frame, results, plan.ticks)
    records = {**done, **read_records(job.out)}
    missing = [f for f in frames if f not in records]
    if missing:
        raise UserError(f"{len(missing)} frames (the first {missing[0]}) were not rendered; run the same command with --resume.",
                        path=options.out)  # fmt: skip
    ordered = [records[f] for f in frames]
    with _writing(options.out):
        out.finish(ordered)
        if options.preview:
            _write_preview(out, frames, plan.tick_rate / plan.ticks_per_frame)
        if results:
            manifest["gl"] = results[0].gl
            manifest["programs"] = results[0].methods
        manifest.update(complete=True, ended=_now(), frames_written=len(ordered), final_state_hash=final_hash,
                        last_frame_state_hash=ordered[-1]["state_hash"])  # fmt: skip
        if options.resume:
            manifest["resumed"] = True
        out.write_manifest(manifest)
    fresh = [records[f] for f in todo]
    return RenderSummary(
        out=str(out.path), frames=len(ordered), rendered=len(todo), platform=job.platform, size=(job.width, job.height),
        seconds=elapsed, render_ms_median=statistics.median(r["render_ms"] for r in fresh) if fresh else 0.0,
        encode_ms_median=statistics.median(r["encode_ms"] for r in fresh) if fresh else 0.0,
        programs=results[0].programs if results else 0, final_state_hash=final_hash,
        last_frame_state_hash=ordered[-1]["state_hash"], metrics=ordered,
    )  # fmt: skip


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
    from dodgeshade.render.output import write_frame_file

    log = record_log(out.path)
    try:
        for result in results:
            for record in result.records:
                write_frame_file(out.path, record["frame"], job.image_format, result.files[record["frame"]])
                log.append(record)
    finally:
        log.close()


def _write_preview(out, frames, fps: float) -> None:
    import numpy as np
    from PIL import Image

    from dodgeshade.atomic import write_bytes_atomic
    from dodgeshade.render.output import frame_name
    from dodgeshade.render.preview import PreviewCollector

    preview = PreviewCollector(frames, fps)
    for position, index in enumerate(frames):
        if preview.wants(position):
            path = out.path / "frames" / frame_name(index, out.image_format)
            image = np.load(path) if out.image_format == "npy" else np.asarray(Image.open(path).convert("RGB"))
            preview.offer(position, index, image)
    write_bytes_atomic(out.path / "contact_sheet.png", preview.contact_sheet())
    write_bytes_atomic(out.path / "preview.gif", preview.gif())
