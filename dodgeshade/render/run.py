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
from contextlib import contextmanager
import time
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade import __version__
from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.inputs.script import InputScript
from dodgeshade.render.platform import select_platform
from dodgeshade.runs.manifest import now
from dodgeshade.sim.keys import TAP_F
from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash

MAX_FRAMEBUFFER_BYTES = 1 << 30


class Interrupted(UserError):
    exit_code = 130  # as for SIGINT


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
    final_state_hash: str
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


def check_size(width: int, height: int, samples: int) -> None:
    from dodgeshade.render.framebuffer import framebuffer_bytes

    need = framebuffer_bytes(width, height, samples)
    if need > MAX_FRAMEBUFFER_BYTES:
        raise UserError(
            f"--size {width}x{height} with {samples} samples would need {need / (1 << 30):.1f} GiB of frame-buffer "
            f"memory; the limit is {MAX_FRAMEBUFFER_BYTES / (1 << 30):.0f} GiB. Use a smaller size or fewer --samples."
        )


def instance_capacities(config: SceneConfig, resources) -> dict[str, int]:
    from dodgeshade.frame.scene import mesh_key

    capacities = {name: 1 for name in resources.meshes}
    for e in config.enemies:
        key = mesh_key("enemy", e.mesh)
        capacities[key] = sum(1 for other in config.enemies if other.mesh == e.mesh)
    capacities[mesh_key("item", config["items"]["mesh"])] = max(1, config["items"]["max_on_board"])
    capacities[mesh_key("star", config["render"]["star_mesh"])] = 2
    return capacities


def needs_flat(script: InputScript | None) -> bool:
    """Whether the game can switch to flat shading in this run (only a script taps f)."""
    return script is not None and any(ev.taps & TAP_F for ev in script.events.values())


def frame_record(index: int, state, shading: str, stats, sim_ms: float) -> dict:
    return {
        "frame": index,
        "tick": state.tick,
        "state_hash": state_hash(state),
        "score": state.score,
        "lives": state.lives,
        "game_over": state.game_over,
        "shading": shading if shading != "auto" else ("flat" if state.flat else "normal"),
        "party": state.party,
        "camera": CAMERA_NAMES[state.camera_mode],
        "draw_calls": stats.draw_calls,
        "triangles": stats.triangles,
        "sim_ms": round(sim_ms, 3),
        "render_ms": round(stats.render_ms, 3),
        "readback_ms": round(stats.readback_ms, 3),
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


def _executor(options: RenderOptions, progress):
    from dodgeshade.render.workers import DaskExecutor, LocalWorkers, SerialExecutor

    if options.scheduler:
        return DaskExecutor(options.scheduler, options.collect, options.scheduler_timeout)
    if options.workers > 1:
        return LocalWorkers(options.workers)
    return SerialExecutor(progress)


@dataclass
class RunPlan:
    """A checked render job: which frames, with what, for whom."""

    frames: range
    job: object  # RenderJob
    manifest: dict
    tick_rate: int
    ticks_per_frame: int


def plan_run(config: SceneConfig, options: RenderOptions, script: InputScript | None) -> RunPlan:
    """Every check that needs no output: frame range, size, assets, inputs."""
    from dodgeshade.render.shard import RenderJob, file_sha256
    from dodgeshade.frame.scene import load_resources

    from dodgeshade.output_paths import check_apart
    from dodgeshade.runs.manifest import Manifest, run_setup
    from dodgeshade.runs.output import OutputFolder

    chosen = select_platform(options.platform)  # before anything imports OpenGL
    game_values = config["game"]
    setup = run_setup(config, script, options.frames, options.size, options.samples)
    frames, width, height, samples, tpf = setup.frames, setup.width, setup.height, setup.samples, setup.ticks_per_frame
    check_size(width, height, samples)
    if options.collect and not options.scheduler:
        raise UserError("--collect only makes sense with --scheduler (local workers write into --out themselves).")
    inputs = {"CONFIG": config.path, "--inputs": script.path if script else None, "--checkpoints": options.checkpoints}
    check_apart(inputs, {}, {"--out": options.out})
    OutputFolder(options.out).check()
    if options.resume and not (Path(options.out) / "manifest.json").is_file():
        raise UserError("holds no manifest.json, so there is no run to resume; render without --resume.",
                        path=options.out)  # fmt: skip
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
    manifest = Manifest.new(
        "render", config, script, setup, config_file_sha256=config.file_sha256, inputs_sha256=inputs_sha,
        source="script" if script else "autopilot", ticks_per_frame=tpf, shading=options.shading,
        format=options.image_format, png_level=options.png_level, depth=options.depth, preview=options.preview,
        platform=chosen, gl=None, programs=None, packages=package_versions(), final_state_hash=None,
        workers={"mode": "dask" if options.scheduler else ("local" if options.workers > 1 else "serial"),
                 "count": options.workers, "scheduler": options.scheduler},
    )  # fmt: skip
    return RunPlan(frames, job, manifest, game_values["tick_rate"], tpf)


def render_run(config: SceneConfig, options: RenderOptions, script: InputScript | None = None, progress=None) -> RenderSummary:
    plan = plan_run(config, options, script)
    executor = _executor(options, progress=None)  # a scheduler that does not answer fails before any output is touched
    try:
        return execute_run(plan, config, script, options, executor, progress)
    finally:
        if hasattr(executor, "close"):
            executor.close()


def execute_run(plan: RunPlan, config, script, options: RenderOptions, executor, progress=None) -> RenderSummary:
    from dodgeshade.runs.output import OutputFolder

    frames, job, manifest = plan.frames, plan.job, plan.manifest
    out = OutputFolder(options.out, "render", options.image_format)
    out.open()  # the folder's lock: no other run writes it until this one ends
    try:
        return _execute_locked(plan, config, script, options, executor, out, progress)
    finally:
        out.close()


def _execute_locked(plan: RunPlan, config, script, options: RenderOptions, executor, out, progress) -> RenderSummary:
    from dodgeshade.runs.records import RecordLog, read_records
    from dodgeshade.render.workers import split

    frames, job, manifest = plan.frames, plan.job, plan.manifest
    with _writing(options.out):
        done = out.resume(manifest) if options.resume else (out.start_new(manifest, options.force) or {})
        out.write_manifest(manifest)
    todo = [f for f in frames if f not in done]
    began = time.perf_counter()
    results = []
    if todo:
        if progress:
            executor.progress = lambda n: progress(len(done) + n, len(frames))
        shards = split(todo, 1 if executor.name == "serial" else max(options.workers, 1))

        def remaining(shard_frames):
            finished = read_records(job.out)
            return [f for f in shard_frames if f not in finished]

        try:
            results = executor.run(job, shards, remaining)
        except KeyboardInterrupt:
            have = len(set(done) | set(read_records(job.out)))
            manifest.update(ended=now(), frames_written=have, interrupted=True)
            out.write_manifest(manifest)
            raise Interrupted(
                f"interrupted with {have} of {len(frames)} frames done; run the same command with --resume to render the rest.",
                path=options.out,
            ) from None
        if options.collect:
            _write_collected(out, job, results, RecordLog)
    elapsed = time.perf_counter() - began
    _check_shard_hashes(config, script, job.inputs_sha256, plan.ticks_per_frame, results)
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
        manifest.update(complete=True, ended=now(), frames_written=len(ordered),
                        final_state_hash=ordered[-1]["state_hash"])  # fmt: skip
        if options.resume:
            manifest["resumed"] = True
        out.write_manifest(manifest)
    fresh = [records[f] for f in todo]
    return RenderSummary(
        out=str(out.path), frames=len(ordered), rendered=len(todo), platform=job.platform, size=(job.width, job.height),
        seconds=elapsed, render_ms_median=statistics.median(r["render_ms"] for r in fresh) if fresh else 0.0,
        encode_ms_median=statistics.median(r["encode_ms"] for r in fresh) if fresh else 0.0,
        programs=results[0].programs if results else 0, final_state_hash=ordered[-1]["state_hash"], metrics=ordered,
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


def _check_shard_hashes(config, script, inputs_sha, tpf, results) -> None:
    """Every shard's state at its first frame must be the serial simulation's."""
    starts = [(r.frames[0], r.first_state_hash) for r in results if r.frames and r.first_state_hash]
    if not starts:
        return
    expected = serial_hashes(config, script, inputs_sha, [frame * tpf for frame, _ in starts])
    for frame, found in starts:
        if expected[frame * tpf] != found:
            raise UserError(
                f"the shard starting at frame {frame} reached state hash {found} there, but the serial simulation "
                f"reaches {expected[frame * tpf]}; a worker simulates differently (another platform or version?), "
                "so its frames are not merged."
            )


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


def _write_preview(out, frames, fps: float) -> None:
    import numpy as np
    from PIL import Image

    from dodgeshade.atomic import write_bytes_atomic
    from dodgeshade.runs.output import frame_name
    from dodgeshade.render.preview import PreviewCollector

    preview = PreviewCollector(frames, fps)
    for position, index in enumerate(frames):
        if preview.wants(position):
            path = out.path / "frames" / frame_name(index, out.image_format)
            image = np.load(path) if out.image_format == "npy" else np.asarray(Image.open(path).convert("RGB"))
            preview.offer(position, index, image)
    write_bytes_atomic(out.path / "contact_sheet.png", preview.contact_sheet())
    write_bytes_atomic(out.path / "preview.gif", preview.gif())
