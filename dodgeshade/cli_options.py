"""Options that several commands share, defined once so that they mean the same everywhere
(each command words its own help)."""

from __future__ import annotations

import click

from dodgeshade.frame.methods import SHADINGS
from dodgeshade.render.platform import PLATFORM_CHOICES


class SizeType(click.ParamType):
    """WIDTHxHEIGHT in pixels, to (width, height), each side in the config's range. A bad value
    is a UserError, so that it reads like every other bad input (one paragraph, exit 2)."""

    name = "size"

    def get_metavar(self, param, ctx=None):
        return "WxH"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        from dodgeshade.runs.frame_range import parse_size

        return parse_size(value)


SIZE = SizeType()


def out_option(help: str, required: bool = True):
    """--out FOLDER (as `out_dir`); checked by the run (dodgeshade.output_paths), so that a file
    in its place gets the same one-paragraph error as every other unusable folder."""
    return click.option("--out", "out_dir", required=required, metavar="DIRECTORY", help=help)


def frames_option(help: str, default: str | None = None):
    """--frames START:STOP[:STEP], checked against the run's length once that is known (runs.frame_range)."""
    return click.option(
        "--frames", default=default, show_default=default is not None, metavar="START:STOP[:STEP]", help=help
    )


def size_option(help: str, default: str | None = None):
    """--size WxH, as (width, height) or None."""
    return click.option("--size", default=default, show_default=default is not None, type=SIZE, help=help)


shading_option = click.option(
    "--shading",
    default="auto",
    show_default=True,
    type=click.Choice(SHADINGS),
    help="Force one method on every lit object (auto: the game's, switched by f).",
)
platform_option = click.option(
    "--platform",
    "platform_name",
    default="auto",
    show_default=True,
    type=click.Choice(PLATFORM_CHOICES),
    help="GL platform (auto: OSMesa when it starts, else EGL).",
)
inputs_option = click.option(
    "--inputs",
    "inputs_path",
    type=click.Path(dir_okay=False),
    help="Replay this input script (default: the autopilot).",
)
mismatch_option = click.option(
    "--allow-config-mismatch", is_flag=True, help="Replay a script recorded against another config."
)


def workers_options(command):
    """--workers, --scheduler, --scheduler-timeout, --collect: where shards run."""
    for option in reversed(
        (
            click.option(
                "--workers",
                default=1,
                show_default=True,
                type=click.IntRange(1, 256),
                help="Local worker processes (shards of frames).",
            ),
            click.option(
                "--scheduler", help="Send the shards to this dask.distributed scheduler (e.g. tcp://host:8786)."
            ),
            click.option(
                "--scheduler-timeout",
                default=10.0,
                show_default=True,
                type=click.FloatRange(0.1),
                help="Seconds to wait for the scheduler.",
            ),
            click.option(
                "--collect",
                is_flag=True,
                help="With --scheduler: workers return frames to this process instead of writing --out.",
            ),
        )
    ):
        command = option(command)
    return command


json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON object on stdout (messages stay on stderr)."
)
quiet_option = click.option("--quiet", "-q", is_flag=True, help="No progress on stderr (errors are still shown).")


def echo_json(data) -> None:
    """A command's result as one JSON object on stdout."""
    import json

    click.echo(json.dumps(data, indent=2))
