"""Options that several commands share, defined once so that they mean the same everywhere.

The options of `render`, `reference` and `batch` are made from the fields of
dodgeshade.runs.spec (`spec_options(command)`): a field's Option names its flag, its help,
which commands offer it, and its check, from which the click type comes (an integer range, a
choice, a flag, a size). Other commands take the same flags one at a time (`spec_option`),
with their own default or wording where they need one."""

from __future__ import annotations

import math

import click

from dodgeshade.config.schema import Bool, Choice, Float, Int, Optional
from dodgeshade.runs.spec import (
    LOAD_OPTIONS,
    Option,
    RenderSpec,
    RunOptions,
    Size,
    command_options,
    flag_of,
    options_of,
)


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


class FiniteFloatRange(click.FloatRange):
    """click's FloatRange, without NaN and infinity (which compare as in range, or as no bound)."""

    def convert(self, value, param, ctx):
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return number


def click_type(opt: Option):
    """The click type of an option's check: the same range, choice or form on the command line."""
    check = opt.check.inner if isinstance(opt.check, Optional) else opt.check
    if opt.path is not None:
        return click.Path(dir_okay=opt.path != "file", file_okay=opt.path != "folder")
    if isinstance(check, Size):
        return SIZE
    if isinstance(check, Int):
        return click.IntRange(check.lo, check.hi)
    if isinstance(check, Float):
        return FiniteFloatRange(check.lo, None if math.isinf(check.hi) else check.hi)
    if isinstance(check, Choice):
        return click.Choice(check.options)
    return None


def _all_options() -> dict[str, Option]:
    return dict(options_of(RenderSpec) + options_of(RunOptions)) | LOAD_OPTIONS


def spec_option(name: str, command: str | None = None, *, help: str | None = None, dest: str | None = None, **settings):
    """The click option of the spec's field `name`, worded as for `command` (or with `help`);
    `settings` (default, required, ...) replace the field's own where a command differs."""
    opt = _all_options()[name]
    words = help or opt.help_for(command or opt.commands[0])
    if isinstance(opt.check, Bool):
        return click.option(flag_of(name, opt), dest or name, is_flag=True, help=words, **settings)
    default = None if opt.required else opt.check.default_value()
    options = {
        "default": default,
        "show_default": default is not None,
        "type": click_type(opt),
        "metavar": opt.metavar,
        "required": opt.required,
        "help": words,
    }
    return click.option(flag_of(name, opt), dest or name, **options | settings)


def spec_options(command: str):
    """Every option `command` offers (dodgeshade.runs.spec.command_options), as click options;
    the command receives them by field name."""

    def decorate(function):
        for name, _ in reversed(command_options(command)):
            function = spec_option(name, command)(function)
        return function

    return decorate


def out_option(help: str, required: bool = True):
    """--out FOLDER (as `out_dir`); checked by the run (dodgeshade.output_paths), so that a file
    in its place gets the same one-paragraph error as every other unusable folder."""
    return spec_option("out", help=help, dest="out_dir", required=required)


def frames_option(help: str, default: str | None = None):
    """--frames START:STOP[:STEP], checked against the run's length once that is known (runs.frame_range)."""
    return spec_option("frames", help=help, default=default, show_default=default is not None)


def size_option(help: str, default: str | None = None):
    """--size WxH, as (width, height) or None."""
    return spec_option("size", help=help, default=default, show_default=default is not None)


shading_option = spec_option("shading", "render")
platform_option = spec_option("platform", "render", dest="platform_name")
inputs_option = spec_option("inputs", "render", dest="inputs_path")
mismatch_option = spec_option("allow_config_mismatch", "render")


json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON object on stdout (messages stay on stderr)."
)
quiet_option = click.option("--quiet", "-q", is_flag=True, help="No progress on stderr (errors are still shown).")


def echo_json(data) -> None:
    """A command's result as one JSON object on stdout."""
    import json

    from dodgeshade.failures import answered_in_json

    click.echo(json.dumps(data, indent=2))
    answered_in_json()
