"""`dodgeshade reference`: simulate a run like `render` does and draw the frames asked for with
the float64 reference renderer.

    DIR/frames/frame_000123.png   the reference frame (8-bit RGB, as GL would store it)
    DIR/edges/frame_000123.png    its silhouette pixels (white; docs/accuracy.md)
    DIR/shadow_edges/frame_000123.png  with [shadows] enabled: its shadow-edge pixels (white)
    DIR/mirror/frame_000123.png   with a reflecting floor: the mirror's pixels (white), and
    DIR/mirror_edges/frame_000123.png  the uncertain ones among them (reference/surfaces.py)
    DIR/exact/frame_000123.npy    with --exact: the unquantised colour, float32 (H, W, 3)
    DIR/manifest.json             the run (config, frames, size, samples, lighting, texture filter;
                                  `surfaces`: each marked surface's pixels and uncertain ones, counted)
"""

from __future__ import annotations

import sys
import time

import numpy as np

from dodgeshade.config import SceneConfig
from dodgeshade.errors import UserError
from dodgeshade.image_files import encode_png, npy_bytes
from dodgeshade.inputs.script import InputScript
from dodgeshade.outputs.atomic import write_bytes_atomic
from dodgeshade.reference.surfaces import BY_NAME, marked_surfaces
from dodgeshade.runs.manifest import Manifest, now, run_setup
from dodgeshade.runs.output import OutputFolder, frame_name, subfolders
from dodgeshade.runs.spec import RenderSpec, RunOptions


def frame_range(config: SceneConfig, script: InputScript | None, text: str | None) -> range:
    """The frames `--frames` picks, as `render` reads it."""
    return run_setup(config, script, text, None, None).frames


def described_frames(config: SceneConfig, script: InputScript | None, frames: range, builder):
    """(index, Frame) of each frame asked for, the game advanced as `render` advances it."""
    from dodgeshade.runs.playthrough import Playthrough

    play = Playthrough(config, script)
    tpf = config["game"]["ticks_per_frame"]
    for index in frames:
        play.advance_to(index * tpf)
        yield index, builder.describe(play.state, index)


# The reference's peak memory, fitted to peak RSS measured at 640 x 480 and 1280 x 960 (the
# shadows config: 1 and 4 samples, imitated and exact shadows; docs/reliability.md, Limits):
# it holds every sample's and every shaded fragment's float64 values of a frame at once.
PROCESS_BYTES = 200 << 20
BYTES_PER_PIXEL = 560  # one sample, no shadows or imitated ones
BYTES_PER_EXTRA_SAMPLE = 60
EXACT_SHADOW_BYTES_PER_PIXEL = 500  # docs/reliability.md, Limits: measured 1,100 a pixel in all from 320x240 to 960x720


def reference_bytes(width: int, height: int, samples: int, shadows: str | None) -> int:
    """The memory the reference needs to draw one frame of this size."""
    per_pixel = BYTES_PER_PIXEL + BYTES_PER_EXTRA_SAMPLE * (samples - 1)
    per_pixel += EXACT_SHADOW_BYTES_PER_PIXEL if shadows == "exact" else 0
    return PROCESS_BYTES + width * height * per_pixel


def check_memory(width: int, height: int, samples: int, shadows: str | None) -> None:
    """Refuse, before anything is written, a frame the reference cannot hold in memory here."""
    from dodgeshade.memory import check_fits

    what = f"a reference frame of {width}x{height} with {samples} samples" + (
        f" and {shadows} shadows" if shadows else ""
    )
    check_fits(reference_bytes(width, height, samples, shadows), what, "Use a smaller --size (160x120 is a good size).")


def reference_run(spec: RenderSpec, options: RunOptions, make_progress=None) -> dict:
    """Render the frames of `spec` with the reference renderer into `options.out`; returns the
    manifest. `make_progress(total)` makes the run's dodgeshade.progress.Progress (none: silent)."""
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.frame.scene import asset_paths
    from dodgeshade.outputs import Outputs
    from dodgeshade.reference.render import ReferenceRenderer

    config, script = spec.scene, spec.script
    setup = run_setup(config, script, spec.frames, spec.size, spec.samples)
    resources = spec.resources
    # refuses samples it does not emulate
    renderer = ReferenceRenderer(resources, setup.samples, shadows=spec.shadows, mirror=spec.mirror)
    check_memory(setup.width, setup.height, setup.samples, spec.shadows if config.shadows.enabled else None)
    builder = FrameBuilder(config, resources, setup.width, setup.height, spec.shading)
    inputs = {"CONFIG": config.path, "--inputs": script.path if script else None, **asset_paths(config)}
    Outputs(inputs).folder("--out", options.out).check()
    resolved = spec.but(size=(setup.width, setup.height), samples=setup.samples)
    surfaces = {s.name: {"pixels": 0, "uncertain": 0} for s in marked_surfaces(builder)}
    manifest = Manifest.new(
        "reference", resolved, setup, renderer="reference", seconds_per_frame=None, surfaces=surfaces
    )
    folder = OutputFolder(options.out, "reference")
    folder.inspect(manifest, options.force)  # before the folder is created or changed (again under its lock)
    with folder:
        try:
            return _render_locked(spec, options, folder, manifest, renderer, builder, make_progress)
        except OSError as exc:
            raise UserError(
                f"cannot write the run's files ({exc.strerror or exc}); the run is not complete and its "
                "manifest says so. Free some space (or fix the folder) and run it again.",
                path=options.out,
            ) from None


def _render_locked(spec, options, folder, manifest, renderer, builder, make_progress) -> dict:
    out, frames = folder.path, manifest.frame_range
    folder.start_new(manifest, options.force)
    for sub in subfolders(manifest):
        (out / sub).mkdir(exist_ok=True)
    manifest.write(out)
    began = time.perf_counter()
    bar = make_progress(len(frames)) if make_progress else None
    try:
        for done, (index, frame) in enumerate(described_frames(spec.scene, spec.script, frames, builder), start=1):
            image = renderer.render(frame)
            write_bytes_atomic(out / "frames" / frame_name(index), encode_png(image.color))
            write_bytes_atomic(out / "edges" / frame_name(index), encode_png(image.edges.astype(np.uint8) * 255))
            if image.shadow_edges is not None:
                mask = encode_png(image.shadow_edges.astype(np.uint8) * 255)
                write_bytes_atomic(out / "shadow_edges" / frame_name(index), mask)
            _write_surfaces(out, index, image, manifest["surfaces"])
            if spec.exact:
                write_bytes_atomic(out / "exact" / frame_name(index, "npy"), npy_bytes(image.exact.astype(np.float32)))
            manifest["frames_written"] = done
            if bar is not None:
                bar.update(done)
    finally:
        if bar is not None:
            bar.close(failed=sys.exc_info()[0] is not None)
    manifest.update(
        complete=True, ended=now(), seconds_per_frame=round((time.perf_counter() - began) / max(len(frames), 1), 3)
    )
    manifest.write(out)
    return manifest


def _write_surfaces(out, index: int, image, counts: dict) -> None:
    """Each marked surface's masks of one frame (none drawn in it: empty masks), and their counts."""
    blank = np.zeros(image.edges.shape, bool)
    for name, count in counts.items():
        surface = BY_NAME[name]
        pixels = getattr(image, surface.name)
        pixels = blank if pixels is None else pixels
        uncertain = getattr(image, surface.edges)
        uncertain = blank if uncertain is None else uncertain & pixels
        for folder, mask in ((surface.name, pixels), (surface.edges, uncertain)):
            write_bytes_atomic(out / folder / frame_name(index), encode_png(mask.astype(np.uint8) * 255))
        count["pixels"] += int(pixels.sum())
        count["uncertain"] += int(uncertain.sum())
