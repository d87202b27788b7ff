"""The accuracy commands: `reference`, `error` and `accuracy`, thin over dodgeshade.reference."""

from __future__ import annotations

import json
import sys

import click

from dodgeshade.cli_options import (
    echo_json,
    frames_option,
    inputs_option,
    json_option,
    out_option,
    platform_option,
    quiet_option,
    size_option,
    spec_options,
)
from dodgeshade.errors import EXIT_MISMATCH, UserError


@click.command()
@click.argument("config_path", metavar="CONFIG")
@spec_options("reference")
@quiet_option
@json_option
def reference(config_path, quiet, as_json, **values):
    """Render frames with the float64 reference renderer (the same frames render would draw)."""
    from dodgeshade.progress import reporter
    from dodgeshade.runs.reference import reference_run
    from dodgeshade.runs.spec import from_command

    spec, options = from_command(config_path, values)
    manifest = reference_run(spec, options, reporter("reference", quiet))
    if as_json:
        echo_json({"out": options.out, **{k: v for k, v in manifest.items() if k != "command"}})
        return
    width, height = manifest["size"]
    click.echo(
        f"{options.out}: {manifest['frames_written']} reference frames at {width}x{height}, {manifest['samples']} "
        f"sample(s), {manifest['seconds_per_frame']} s per frame."
    )
    from dodgeshade.reference.surfaces import BY_NAME

    for name, count in manifest["surfaces"].items():
        click.echo(
            f"{name} pixels: {count['pixels']} ({count['uncertain']} uncertain), masks in {name}/ and "
            f"{BY_NAME[name].edges}/."
        )


@click.command()
@click.argument("gl_dir", metavar="GL_DIR", type=click.Path(file_okay=False))
@click.argument("ref_dir", metavar="REF_DIR", type=click.Path(file_okay=False))
@click.option(
    "--maps",
    "maps_dir",
    type=click.Path(file_okay=False),
    help="Write a heat map per frame, error.json and error.md here.",
)
@quiet_option
@json_option
def error(gl_dir, ref_dir, maps_dir, quiet, as_json):
    """Compare GL frames with reference frames: errors of interior and silhouette pixels (and,
    with shadows, shadow-edge pixels apart; with a mirror, its certain and uncertain pixels
    apart); exit 1 when a frame misses the accuracy target on its interior pixels, or the
    mirror's mean on its certain pixels."""
    from dodgeshade.accuracy.compare import compare_folders

    if maps_dir:
        from dodgeshade.outputs import Outputs, OwnedFolder

        maps = OwnedFolder(maps_dir, "dodgeshade error --maps", label="--maps")  # compare_folders names its files
        Outputs({"GL_DIR": gl_dir, "REF_DIR": ref_dir}).owned("--maps", maps).check()
    try:
        result = compare_folders(gl_dir, ref_dir, maps_dir)
    except OSError as exc:  # the maps folder filled or vanished while being written
        raise UserError(f"cannot be written ({exc.strerror or exc}).", path=maps_dir) from None
    if as_json:
        echo_json(result.as_dict())
    else:
        click.echo("\n".join(result.markdown()))
        for note in result.notes:
            click.echo(f"note: {note}")
        if result.missing:
            click.echo(
                f"{len(result.missing)} reference frame(s) have no GL frame ({', '.join(result.missing[:5])}"
                f"{', ...' if len(result.missing) > 5 else ''}); a comparison with frames missing fails. Render the "
                f"same --frames into {gl_dir}."
            )
        verdict = "meet" if result.interior_meets else "miss"
        click.echo(
            f"the interior pixels {verdict} the accuracy target (max 2 counts, 99.9% within 1)"
            + (" (frames are missing)" if result.missing else "")
            + (f"; heat maps in {maps_dir}" if maps_dir else "")
            + "."
        )
        for line in surface_lines(result):
            click.echo(line)
        edge = result.total.classes.get("shadow_edge")
        if edge is not None:
            share = 100 * edge.pixels / max(result.total.all.pixels, 1)
            click.echo(
                f"shadow-edge pixels, judged apart: {edge.pixels} ({share:.2f}% of all), max {edge.max_error}, "
                f"mean {edge.mean_error:.3f} counts, {100 * edge.over_1:.2f}% over 1 count."
            )
    if not result.meets_target:
        sys.exit(EXIT_MISMATCH)


def surface_lines(result) -> list[str]:
    """A line per reflective surface: its certain pixels against its target, its uncertain ones apart."""
    from dodgeshade.reference.surfaces import BY_NAME

    lines = []
    for name, judged in result.surfaces().items():
        certain, unsure = result.total.classes[name], result.total.classes[judged["uncertain"]]
        verdict = "meet" if judged["meets_target"] else "miss"
        share = 100 * unsure.pixels / max(certain.pixels + unsure.pixels, 1)
        missed = [
            f"{frame} {c.classes[name].pixel_mean:.3f}"
            for frame, c in result.frames
            if name in c.targets and not c.class_meets(name)
        ]
        where = f", missed in {', '.join(missed[:5])}{', ...' if len(missed) > 5 else ''}" if missed else ""
        lines.append(
            f"{name} pixels ({BY_NAME[name].what}), certain: {certain.pixels}, mean {certain.pixel_mean:.3f} counts, "
            f"max {certain.max_error}: they {verdict} its target (mean at most {judged['target_mean']:g} counts in "
            f"every frame{where}); uncertain, judged apart: {unsure.pixels} ({share:.1f}% of its pixels), mean "
            f"{unsure.pixel_mean:.3f}, max {unsure.max_error}."
        )
    return lines


@click.command()
@out_option("Also write accuracy.md and accuracy.json here.", required=False)
@click.option("--config", "config_path", help="The game scene to measure (default: the bundled default.toml).")
@inputs_option
@frames_option("Frames of the game scene.", default="0:120:20")
@size_option("Size of the game scene's frames.", default="160x120")
@platform_option
@click.option("--quick", is_flag=True, help="Fewer cases and levels, for a fast look.")
@quiet_option
@json_option
def accuracy(out_dir, config_path, inputs_path, frames, size, platform_name, quick, quiet, as_json):
    """Measure the GL renderer against the reference and the exact surfaces (docs/accuracy.md)."""
    from dodgeshade.package_data import bundled_config
    from dodgeshade.render.platform import select_platform

    config_path = config_path or str(bundled_config("default"))
    out = None
    if out_dir:  # checked before minutes of measuring
        from dodgeshade.config import load_config
        from dodgeshade.frame.scene import asset_paths
        from dodgeshade.outputs import Outputs, OwnedFolder

        config = load_config(config_path)
        out = OwnedFolder(out_dir, "dodgeshade accuracy --out", ("accuracy.md", "accuracy.json"), label="--out")
        inputs = {"--config": config.path, "--inputs": inputs_path, **asset_paths(config)}
        Outputs(inputs).owned("--out", out).check()
    chosen = select_platform(platform_name)  # before anything imports OpenGL
    from dodgeshade.accuracy.study import GL, PARTS, SceneSpec, report
    from dodgeshade.progress import Progress

    spec = SceneSpec(config_path, inputs_path, frames, size)
    with Progress("accuracy", len(PARTS), unit="parts", quiet=quiet, heartbeat=True) as progress:
        data = report(GL(chosen), spec, quick, echo=None if as_json else click.echo, progress=progress)
    if out is not None:
        out.write_all({"accuracy.md": data["markdown"], "accuracy.json": json.dumps(data, indent=2) + "\n"})
    if as_json:
        echo_json(data)
