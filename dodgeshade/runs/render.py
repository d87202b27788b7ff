"""`dodgeshade render`: the coordinator. It checks the run, prepares the output folder (new,
replaced, or resumed), splits the frames still to do into contiguous shards, runs them (here,
on local worker processes or on a Dask cluster), checks each shard's state hash at its first
frame against the serial simulation, merges the metrics in frame order and writes the
manifest. A run killed at any point leaves only complete frames and a manifest that says
`"complete": false`; `--resume` renders only what is missing.

A serial run loads its config, script and assets once and simulates once: its one shard runs
in this process on the spec's loaded objects and simulates on to the run's last tick."""

from __future__ import annotations

import os
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.progress import MakeProgress
from dodgeshade.render.framebuffer import check_size
from dodgeshade.render.platform import select_platform
from dodgeshade.runs.manifest import MANIFEST, Manifest, RunSetup, now, run_setup
from dodgeshade.runs.output import OutputFolder, no_run_to_resume, top_names
from dodgeshade.runs.records import read_records
from dodgeshade.runs.shard import RenderJob, ShardResult
from dodgeshade.runs.spec import RenderSpec, RunOptions
from dodgeshade.runs.summary import RenderSummary
from dodgeshade.runs.workers import DaskExecutor, Executor, LocalWorkers, SerialExecutor, split
from dodgeshade.sim.state import state_hash
from dodgeshade.versions import package_versions


class Interrupted(UserError):
    exit_code = 130  # as for SIGINT


def serial_fields(spec: RenderSpec, frames: list[int], ticks_per_frame: int) -> dict[int, dict]:
    """What each of `frames`' records must say of the game (dodgeshade.runs.records.state_fields),
    from one serial simulation from tick 0."""
    from dodgeshade.runs.playthrough import Playthrough
    from dodgeshade.runs.records import state_fields

    play = Playthrough(spec.scene, spec.script)
    out = {}
    for frame in sorted(frames):
        play.advance_to(frame * ticks_per_frame)
        out[frame] = state_fields(frame, play.state, spec.shading)
    return out


def serial_hashes(spec: RenderSpec, ticks: list[int]) -> dict[int, str]:
    """The state hash at each of `ticks`, from one serial simulation from tick 0."""
    from dodgeshade.runs.playthrough import Playthrough

    play = Playthrough(spec.scene, spec.script)
    out = {}
    for tick in sorted(set(ticks)):
        play.advance_to(tick)
        out[tick] = state_hash(play.state)
    return out


def render_need(scene, resources, width: int, height: int, samples: int) -> int:
    """The bytes one process rendering frames of `scene` at this size needs at its peak: its size,
    samples, shadow maps and textures (docs/reliability.md, Limits: measured against this)."""
    from dodgeshade.frame.curved import CUBE_MAX, is_curved
    from dodgeshade.render.framebuffer import render_bytes

    shadows = scene.shadows
    texels = shadows.map_size**2 + 2 * 6 * shadows.face_size**2 if shadows.enabled else 0  # the sun, two cubes
    textures = sum(t.nbytes for t in resources.textures.values())
    # The floor's mirror (colour and depth at the frame's size), and a cube map at most CUBE_MAX a
    # side for each chrome or glass actor (docs/reflections.md): float RGBA and depth, 20 bytes a texel.
    materials = resources.materials
    mirror = width * height * 20 if materials["floor"].reflectivity > 0.0 else 0
    actors = [materials[scene["player"]["material"]]] + [materials[e.material] for e in scene.enemies]
    cubes = sum(is_curved(m, "phong") for m in actors) * 6 * CUBE_MAX**2 * 20
    return render_bytes(width, height, samples, texels, textures) + mirror + cubes


def check_memory(spec: RenderSpec, setup: RunSetup, options: RunOptions) -> None:
    """Refuse a run whose rendering processes would need more memory than this machine (or the
    process's limits) leaves: render_need, times the local workers (a Dask worker's memory is
    its own machine's)."""
    from dodgeshade.memory import check_fits
    from dodgeshade.render.framebuffer import GL_MAPPED_BYTES

    shadows = spec.scene.shadows
    need = render_need(spec.scene, spec.resources, setup.width, setup.height, setup.samples)
    local = options.workers if options.workers > 1 and not options.scheduler else 1
    what = f"--size {setup.width}x{setup.height} with {setup.samples} samples"
    what += f" and shadow maps of {shadows.map_size} and {shadows.face_size} texels" if shadows.enabled else ""
    what += f" on {local} workers" if local > 1 else ""
    hint = "Use a smaller --size, fewer --samples or --workers, or smaller shadow maps."
    check_fits(need * local, what, hint, mapped=0 if local > 1 else GL_MAPPED_BYTES)


def executor_for(options: RunOptions) -> Executor:
    """Where the options say shards run: a Dask cluster, local worker processes, or here."""
    if options.scheduler:
        return DaskExecutor(options.scheduler, options.collect, options.scheduler_timeout)
    if options.workers > 1:
        return LocalWorkers(options.workers)
    return SerialExecutor()


@dataclass
class RunPlan:
    """A checked render: what (the spec, resolved), where and how, for which frames."""

    job: RenderJob
    options: RunOptions
    setup: RunSetup
    manifest: Manifest

    @property
    def spec(self) -> RenderSpec:
        return self.job.spec

    @property
    def frames(self) -> range:
        return self.setup.frames


def plan_run(spec: RenderSpec, options: RunOptions) -> RunPlan:
    """Every check that needs no output: frame range, size, assets, inputs, folders."""
    from dodgeshade.frame.scene import asset_paths
    from dodgeshade.outputs import Outputs

    chosen = select_platform(spec.platform)  # before anything imports OpenGL
    setup = run_setup(spec.scene, spec.script, spec.frames, spec.size, spec.samples)
    check_size(setup.width, setup.height, setup.samples)
    script = spec.script.path if spec.script else None
    inputs = {"CONFIG": spec.scene.path, "--inputs": script, "--checkpoints": options.checkpoints}
    Outputs({**inputs, **asset_paths(spec.scene)}).folder("--out", options.out).check()
    if options.resume and not (Path(options.out) / MANIFEST).is_file():
        raise no_run_to_resume(options.out)
    spec.resources  # noqa: B018 (every asset is checked here, before any output is touched)
    check_memory(spec, setup, options)
    if spec.preview:
        from dodgeshade.runs.preview import mp4_missing

        if why := mp4_missing():
            raise UserError(why + " Or leave --preview out (--preview-gif needs only Pillow).")
    gl_threads = options.gl_threads
    if gl_threads is None and options.workers > 1 and not options.scheduler:
        gl_threads = max(1, (os.cpu_count() or 1) // options.workers)  # local workers share this machine's cores
    resolved = spec.but(size=(setup.width, setup.height), samples=setup.samples, platform=chosen)
    job = RenderJob(
        resolved,
        out=str(Path(options.out).resolve()),
        checkpoints=str(Path(options.checkpoints).resolve()) if options.checkpoints else None,
        gl_threads=gl_threads,
    )
    manifest = Manifest.new(
        "render",
        resolved,
        setup,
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
    # What the folder holds, checked before it is created, locked or changed (and again under the lock).
    OutputFolder(options.out, "render", spec.format).inspect(manifest, options.force, options.resume)
    if setup.samples > 1 and not options.scheduler:  # a Dask worker's GL is its own: it checks there
        from dodgeshade.render.probe import check_samples

        check_samples(chosen, setup.samples)
    return RunPlan(job, options, setup, manifest)


def render_run(spec: RenderSpec, options: RunOptions, make_progress: MakeProgress | None = None) -> RenderSummary:
    """Render `spec` into `options.out`. `make_progress(total, initial)` makes the run's
    dodgeshade.progress.Progress (none: silent)."""
    plan = plan_run(spec, options)
    executor = executor_for(options)  # a scheduler that does not answer fails before any output is touched
    try:
        return execute_run(plan, executor, make_progress)
    finally:
        executor.close()


def execute_run(plan: RunPlan, executor: Executor, make_progress: MakeProgress | None = None) -> RenderSummary:
    """Render `plan` on `executor`, holding the output folder's lock throughout."""
    with OutputFolder(plan.options.out, "render", plan.spec.format) as out:  # no other run writes it meanwhile
        done = _verified(plan, _prepare(plan, out))
        finished = _finished_run(plan, out, done)
        if finished is not None:
            return finished
        todo = [f for f in plan.frames if f not in done]
        began = time.perf_counter()
        results = _render(plan, executor, out, todo, done, make_progress) if todo else []
        seconds = time.perf_counter() - began
        final_hash = _final_hash(plan, results, executor.in_process)
        records = {**done, **read_records(plan.job.out)}
        ordered = _in_order(plan, records)
        written = _finish(plan, out, ordered, results, final_hash)
        return RenderSummary.of(
            out=out.path,
            spec=plan.spec,
            frames=plan.frames,
            ordered=ordered,
            fresh=[records[f] for f in todo],
            results=results,
            final_hash=final_hash,
            seconds=seconds,
            finish_seconds=time.perf_counter() - began - seconds,
            manifest=plan.manifest,
            written=written,
        )


def _prepare(plan: RunPlan, out: OutputFolder) -> dict[int, dict]:
    """The folder made ready (new, replaced, or resumed) with the run's manifest in it; returns
    the records of the frames an earlier attempt finished."""
    with _writing(plan.options.out):
        if plan.options.resume:
            return out.resume(plan.manifest)
        out.start_new(plan.manifest, plan.options.force)
        out.write_manifest(plan.manifest)
        return {}


def _verified(plan: RunPlan, done: dict[int, dict]) -> dict[int, dict]:
    """The records of an earlier attempt that this run's own simulation agrees with, state by
    state (tick, state hash, score, lives, camera, ...): a frame whose record says otherwise
    was not drawn from this run's state, and is rendered again."""
    if not done:
        return done
    expected = serial_fields(plan.spec, list(done), plan.setup.ticks_per_frame)
    return {f: r for f, r in done.items() if all(r.get(k) == v for k, v in expected[f].items())}


def _whole_files(plan: RunPlan, out: OutputFolder, done: dict[int, dict]) -> bool:
    """Whether metrics.jsonl (and cameras.jsonl with --scene-data) hold exactly the run's
    lines, in frame order, and the previews asked for are there: nothing to rewrite."""
    import json

    frames = plan.frames
    expected = {"metrics.jsonl": "".join(json.dumps(done[f]) + "\n" for f in frames)}
    if plan.spec.scene_data:
        cameras = out._cameras()
        if not all(f in cameras for f in frames):
            return False
        expected["cameras.jsonl"] = "".join(json.dumps(cameras[f]) + "\n" for f in frames)
    for name, text in expected.items():
        try:
            if (out.path / name).read_text(encoding="utf-8") != text:
                return False
        except (OSError, UnicodeDecodeError):
            return False
    previews = {"contact_sheet.png", "preview.mp4", "preview.gif"} & top_names(plan.manifest)
    return all((out.path / name).is_file() and (out.path / name).stat().st_size > 0 for name in previews)


def _finished_run(plan: RunPlan, out: OutputFolder, done: dict[int, dict]) -> RenderSummary | None:
    """The summary of a run that --resume finds complete (every frame, whole metrics and, as
    asked for, cameras and previews): nothing is rendered or written. None: there is work to do
    (the manifest is rewritten for it)."""
    if plan.options.resume:
        previous = Manifest.read(out.path) or {}
        frames = plan.frames
        if previous.get("complete") and all(f in done for f in frames) and _whole_files(plan, out, done):
            ordered = [done[f] for f in frames]
            return RenderSummary.of(
                out=out.path,
                spec=plan.spec,
                frames=frames,
                ordered=ordered,
                final_hash=previous.get("final_state_hash"),
                manifest=previous,
                already_complete=True,
            )
        with _writing(plan.options.out):
            out.write_manifest(plan.manifest)
    return None


def _render(plan: RunPlan, executor: Executor, out, todo: list[int], done: dict, make_progress) -> list[ShardResult]:
    """The frames still to do, in shards on `executor`; Ctrl-C leaves a manifest that says how far it got."""
    job, frames = plan.job, plan.frames
    bar = make_progress(len(frames), len(done)) if make_progress else None
    shards = split(todo, 1 if executor.name == "serial" else max(plan.options.workers, 1))

    def remaining(shard_frames):
        finished = read_records(job.out)
        return [f for f in shard_frames if f not in finished]

    try:
        counted = (lambda n: bar.update(len(done) + n)) if bar is not None else None
        results = executor.run(job, shards, remaining, counted, final_tick=plan.setup.ticks)
        if bar is not None:
            bar.update(len(frames))
    except KeyboardInterrupt:
        have = len(set(done) | set(read_records(job.out)))
        plan.manifest.update(ended=now(), frames_written=have, interrupted=True)
        out.write_manifest(plan.manifest)
        raise Interrupted(
            f"interrupted with {have} of {len(frames)} frames done; run the same command with --resume to "
            f"render the rest.",
            path=plan.options.out,
        ) from None
    finally:
        if bar is not None:
            bar.close(failed=sys.exc_info()[0] is not None)
    if plan.options.collect:
        _write_collected(out, job, results)
    return results


def _in_order(plan: RunPlan, records: dict[int, dict]) -> list[dict]:
    missing = [f for f in plan.frames if f not in records]
    if missing:
        raise UserError(
            f"{len(missing)} frames (the first {missing[0]}) were not rendered; run the same command with --resume.",
            path=plan.options.out,
        )
    return [records[f] for f in plan.frames]


def _finish(plan: RunPlan, out: OutputFolder, ordered: list[dict], results: list[ShardResult], final_hash) -> list:
    """The merged metrics, the previews and the complete manifest; returns the files written."""
    manifest = plan.manifest
    with _writing(plan.options.out):
        written = out.finish(ordered, scene_data=plan.spec.scene_data)
        if plan.spec.preview or plan.spec.preview_gif:
            written += _write_preview(out, plan)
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
        if plan.options.resume:
            manifest["resumed"] = True
        out.write_manifest(manifest)
    return written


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


def _final_hash(plan: RunPlan, results: list[ShardResult], in_process: bool) -> str | None:
    """The state hash after the run's last tick, every shard's first state checked on the way
    against the serial simulation. That simulation runs only for what no shard simulated in
    this process from tick 0 (a serial run's one shard is it, and reports the final hash)."""
    trusted = in_process and all(r.from_start for r in results)
    checked = [] if trusted else [r for r in results if r.frames and r.first_state_hash]
    reported = next((r.final_state_hash for r in results if r.final_state_hash is not None), None) if trusted else None
    return check_shard_hashes(plan.spec, checked, None if reported else plan.setup.ticks) or reported


def check_shard_hashes(spec: RenderSpec, results: list[ShardResult], final_tick: int | None = None) -> str | None:
    """Every shard's state at its first frame must be the serial simulation's. Returns the state
    hash after `final_tick` (the run's last), from the same serial simulation."""
    tpf = spec.scene["game"]["ticks_per_frame"]
    starts = [(r.frames[0], r.first_state_hash) for r in results]
    ticks = [frame * tpf for frame, _ in starts] + ([final_tick] if final_tick is not None else [])
    if not ticks:
        return None
    expected = serial_hashes(spec, ticks)
    for frame, found in starts:
        if expected[frame * tpf] != found:
            raise UserError(
                f"the shard starting at frame {frame} reached state hash {found} there, but the serial simulation "
                f"reaches {expected[frame * tpf]}; a worker simulates differently (another platform or version?), "
                "so its frames are not merged."
            )
    return expected.get(final_tick)


def _write_collected(out: OutputFolder, job: RenderJob, results: list[ShardResult]) -> None:
    from dodgeshade.runs.output import write_frame_file
    from dodgeshade.runs.records import RecordLog

    log = RecordLog(out.path)
    try:
        for result in results:
            for record in result.records:
                write_frame_file(out.path, record["frame"], job.spec.format, result.files[record["frame"]])
                log.append(record)
    finally:
        log.close()


def _write_preview(out: OutputFolder, plan: RunPlan) -> list[str]:
    """The contact sheet and MP4 (--preview) and the GIF (--preview-gif); returns their names."""
    from dodgeshade.outputs.atomic import write_bytes_atomic
    from dodgeshade.runs.output import frame_name
    from dodgeshade.runs.preview import PreviewCollector, read_frame, write_mp4

    frames, spec = plan.frames, plan.spec
    fps = plan.spec.scene["game"]["tick_rate"] / plan.setup.ticks_per_frame
    preview = PreviewCollector(frames, fps)

    def images(every_frame: bool):
        """Each frame read once, for the MP4 and the thumbnails alike."""
        for position, index in enumerate(frames):
            if every_frame or preview.wants(position):
                rgb = read_frame(out.path / "frames" / frame_name(index, out.image_format))
                preview.offer(position, index, rgb)
                yield rgb

    written = []
    if spec.preview:
        write_mp4(out.path / "preview.mp4", images(True), fps)
        written.append("preview.mp4")
    else:
        for _ in images(False):
            pass
    write_bytes_atomic(out.path / "contact_sheet.png", preview.contact_sheet())
    written.append("contact_sheet.png")
    if spec.preview_gif:
        write_bytes_atomic(out.path / "preview.gif", preview.gif())
        written.append("preview.gif")
    return written
