"""What a run renders, and where, each option said once.

`RenderSpec` is what to render: the config and the input script (their paths and the sha256
that identifies them), the frames, size, shading, samples, platform, the frame files' format,
depth, scene data, previews, and the reference's modes. `RunOptions` is where the files go and
how the run is carried out (the output folder, --force and --resume, the workers); it never
changes a pixel. A `RenderJob` (dodgeshade.runs.shard) is a resolved spec plus those paths.

Every field carries its `Option` (the field's metadata): the check of its value (a Spec of
dodgeshade.config.schema, so a jobs file and a Python call get the same located errors as a
config), the commands that offer it as a flag, whether a batch job or a golden check may set
it, and the key the manifest records it under (and whether --resume must find it unchanged).
From those fields come the flags of `render`, `reference` and `batch`
(dodgeshade.cli_options.spec_options), the jobs file's schema (`JOB_SCHEMA`), the values of
`golden_frames.check()`, the manifest's fields (`manifest_fields`) and `RESUME_KEYS`: adding an
option is a field here and the code that uses its value.

Imports nothing heavy (no numpy, no GL): the command line builds its options from here.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from dodgeshade.config.schema import Bool, Choice, Float, Int, Optional, Spec, Str, Table, TableList
from dodgeshade.errors import UserError
from dodgeshade.frame.methods import SHADINGS
from dodgeshade.image_files import FORMATS
from dodgeshade.render.platform import PLATFORM_CHOICES

RENDER, REFERENCE, BATCH = "render", "reference", "batch"
# What every manifest records of the run's setup (dodgeshade.runs.manifest) that --resume
# must find unchanged; the spec's own resume options follow (RESUME_KEYS).
IDENTITY_KEYS = ("config_sha256", "seed", "inputs_sha256", "frames", "size", "samples")
REFERENCE_SHADOWS = ("imitate", "exact")
REFERENCE_MIRRORS = ("exact", "imitate")


@dataclass(frozen=True)
class Option:
    """How one field of RenderSpec or RunOptions is given and recorded."""

    check: Spec  # checks a value from a jobs file or a Python call; its default is the field's
    help: str | dict[str, str]  # the flag's help, or per command where they word it apart
    commands: tuple[str, ...] = ()  # the commands that offer it as a flag
    job: bool = False  # a [[job]] of a jobs file, golden_frames.check() and a Python caller may set it
    manifest: bool = False  # the manifest records it under its name
    resume: bool = False  # --resume continues a run only if it is unchanged
    renderer: bool = False  # the GL renderer takes it, by its name (a shard passes it through open_pipeline)
    flag: str = ""  # default: --name-with-dashes
    metavar: str | None = None
    path: str | None = None  # "file" or "folder": a path the command line checks is not the other kind
    required: bool = False  # the command line needs it (a jobs file: JOB_SCHEMA.required)
    recorded: Any = None  # (value, spec) -> what the manifest records, when that is not the value itself

    def help_for(self, command: str) -> str:
        return self.help if isinstance(self.help, str) else self.help[command]


def option(check: Spec, help: str | dict[str, str], commands: tuple[str, ...] = (), **settings):
    """A dataclass field with its Option; its default is the check's."""
    return field(default=check.default_value(), metadata={"option": Option(check, help, commands, **settings)})


class Size(Spec):
    """A frame size: "WIDTHxHEIGHT" (a jobs file, the command line) or (width, height), each side
    in the range render.width and render.height allow."""

    default = None

    def check(self, value, key, path):
        from dodgeshade.config.keys import MAX_FRAME_SIDE, MIN_FRAME_SIDE
        from dodgeshade.runs.frame_range import parse_size

        expected = f'"WIDTHxHEIGHT" (such as "160x120"), each side from {MIN_FRAME_SIDE} to {MAX_FRAME_SIDE} pixels'
        text = value
        if isinstance(value, (tuple, list)) and len(value) == 2:
            text = "x".join(str(v) if isinstance(v, int) and not isinstance(v, bool) else "?" for v in value)
        if not isinstance(text, str):
            raise self.fail(key, path, expected, value)
        try:
            return parse_size(text)
        except UserError:
            raise self.fail(key, path, expected, value) from None


@dataclass(frozen=True)
class RunFile:
    """A file a run reads, as it was when the run was set up."""

    path: str  # absolute
    sha256: str  # a config: of its checked values (overrides included); an input script: of its bytes
    data: bytes | None = field(default=None, repr=False, compare=False)  # for a worker that cannot read the path


def _shadow_mode(value: str, spec: RenderSpec) -> str | None:
    return value if spec.scene.shadows.enabled else None  # the mode means nothing without shadows


def _mirror_mode(value: str, spec: RenderSpec) -> str | None:
    reflects = spec.scene["materials"]["floor"]["reflectivity"] > 0.0
    return value if reflects else None  # the mode means nothing without a reflecting floor


@dataclass(frozen=True)
class RenderSpec:
    """What a run renders. Make one with `RenderSpec.load`; `scene`, `script` and `resources`
    are the loaded config, input script and assets (loaded once in a process, and again from
    the paths, checked against the sha256s, in a worker process)."""

    config: RunFile
    overrides: dict | None = field(default=None, hash=False)  # config values given on top of the file
    inputs: RunFile | None = option(
        Optional(Str("", min_len=1)),
        "Replay this input script (default: the autopilot).",
        (RENDER, REFERENCE),
        job=True,
        path="file",
    )
    frames: str | None = option(
        Optional(Str("", min_len=1)),
        {
            RENDER: "Which frames (frame k is tick k * ticks_per_frame; default: all).",
            REFERENCE: "Which frames, as for render (default: all; the reference is slow).",
        },
        (RENDER, REFERENCE),
        job=True,
        metavar="START:STOP[:STEP]",
    )
    size: tuple[int, int] | None = option(
        Optional(Size()),
        {
            RENDER: "Width x height in pixels (default: render.width x render.height).",
            REFERENCE: "Width x height in pixels (default: render.width x render.height; 160x120 is a good size).",
        },
        (RENDER, REFERENCE),
        job=True,
    )
    shading: str = option(
        Choice("auto", SHADINGS),
        "Force one method on every lit object (auto: the game's, switched by f).",
        (RENDER, REFERENCE),
        job=True,
        manifest=True,
        resume=True,
    )
    samples: int | None = option(
        Optional(Int(4, 1, 16)),
        {
            RENDER: "Multisamples per pixel (default: render.samples; 1 turns anti-aliasing off).",
            REFERENCE: "Samples per pixel, as GL's: 1 or 4 (default: render.samples).",
        },
        (RENDER, REFERENCE),
        job=True,
    )
    platform: str = option(
        Choice("auto", PLATFORM_CHOICES),
        "GL platform (auto: OSMesa when it starts, else EGL).",
        (RENDER, BATCH),
        manifest=True,
    )
    format: str = option(
        Choice("png", FORMATS),
        "Frame files: PNG, or raw .npy arrays (no compression, fastest).",
        (RENDER,),
        job=True,
        manifest=True,
        resume=True,
    )
    png_level: int = option(Int(1, 0, 9), "PNG compression level.", (RENDER,), job=True, manifest=True, resume=True)
    depth: bool = option(
        Bool(False),
        "Also read depth back, into depth/frame_NNNNNN.npy.",
        (RENDER,),
        job=True,
        manifest=True,
        resume=True,
    )
    scene_data: bool = option(
        Bool(False),
        "Also write cameras.jsonl: K, pose, clip planes, lights, actors.",
        (RENDER,),
        job=True,
        manifest=True,
        resume=True,
    )
    preview: bool = option(
        Bool(False),
        "Also write preview.mp4 (H.264, every frame) and contact_sheet.png.",
        (RENDER,),
        job=True,
        manifest=True,
    )
    preview_gif: bool = option(
        Bool(False),
        "Also write preview.gif (thumbnails) and contact_sheet.png.",
        (RENDER,),
        job=True,
        manifest=True,
    )
    exact: bool = option(
        Bool(False),
        "Also write the unquantised colours, exact/frame_NNNNNN.npy (float32).",
        (REFERENCE,),
        manifest=True,
    )
    shadows: str = option(
        Choice("imitate", REFERENCE_SHADOWS),
        "With [shadows] enabled: imitate GL's shadow maps in float64 (what GL should draw), or trace exact "
        "shadow rays (the ground truth the maps are measured against; docs/shadows.md).",
        (REFERENCE,),
        manifest=True,
        recorded=_shadow_mode,
    )
    mirror: str = option(
        Choice("exact", REFERENCE_MIRRORS),
        "With a reflecting floor: trace exact reflected rays (the judge), or imitate GL's mirror pass in float64 "
        "(its texture and lookup: what GL should draw, to find which step differs; docs/reflections.md).",
        (REFERENCE,),
        manifest=True,
        recorded=_mirror_mode,
    )

    @classmethod
    def load(
        cls, config, inputs=None, *, allow_config_mismatch: bool = False, source: str | None = None, **values
    ) -> RenderSpec:
        """The spec of `config` (a path, a bundled config's name or a loaded SceneConfig) with
        `inputs` (a script's path, a loaded InputScript, or None: the autopilot) and the options
        `values` (field names), each checked as a jobs file's would be; `source` names where the
        values come from in an error (a jobs file, golden_frames.check())."""
        from dodgeshade.runs.playthrough import load_run
        from dodgeshade.userfiles import file_sha256

        scene, script = load_run(config, inputs, allow_config_mismatch)
        spec = cls(
            config=RunFile(str(Path(scene.path).resolve()), scene.sha256),
            overrides=scene.overrides,
            inputs=RunFile(str(Path(script.path).resolve()), file_sha256(script.path)) if script else None,
            **check_values(values, source or "RenderSpec.load()", cls),
        )
        spec.__dict__.update(scene=scene, script=script)  # what was loaded, kept (cached_property's slots)
        return spec

    @cached_property
    def scene(self):
        """The config (`SceneConfig`), read again from `config` in a process that did not load it."""
        from dodgeshade.config import load_config, parse_config

        if self.config.data is not None:
            scene = parse_config(self.config.data, self.config.path, self.overrides)
        else:
            scene = load_config(self.config.path, overrides=self.overrides)
        if scene.sha256 != self.config.sha256:
            raise UserError(
                f"changed since the run started (config sha256 {scene.sha256}, the run's {self.config.sha256}); "
                "a shard must render the same scene.",
                path=self.config.path,
            )
        return scene

    @cached_property
    def script(self):
        """The input script (`InputScript`, None: the autopilot), read again in a process that did not load it."""
        import hashlib

        from dodgeshade.inputs.script import parse_script, read_script

        if self.inputs is None:
            return None
        data = self.inputs.data if self.inputs.data is not None else Path(self.inputs.path).read_bytes()
        if hashlib.sha256(data).hexdigest() != self.inputs.sha256:
            raise UserError(
                "changed since the run started; a shard must replay the same inputs.", path=self.inputs.path
            )
        if self.inputs.data is None:
            return read_script(self.inputs.path)
        return parse_script(data.decode("utf-8"), self.inputs.path)

    @cached_property
    def resources(self):
        """The meshes, textures and materials (`SceneResources`), loaded once in a process."""
        from dodgeshade.frame.scene import load_resources

        return load_resources(self.scene)

    def __getstate__(self) -> dict:
        # What a worker process gets: the fields, never what this process loaded.
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    def but(self, **changes) -> RenderSpec:
        """The spec with `changes`, keeping what this one loaded."""
        changed = replace(self, **changes)
        loaded = {k: v for k, v in self.__dict__.items() if k in ("scene", "script", "resources")}
        changed.__dict__.update(loaded)
        return changed

    def with_bytes(self) -> RenderSpec:
        """The spec carrying its config's and input script's bytes, so a worker needs neither file."""
        config = replace(self.config, data=Path(self.config.path).read_bytes())
        inputs = None if self.inputs is None else replace(self.inputs, data=Path(self.inputs.path).read_bytes())
        return self.but(config=config, inputs=inputs)

    def key(self) -> str:
        """A sha256 of everything that decides the frames: the same key, the same render."""
        import hashlib
        import json

        described = {name: getattr(self, name) for name in ("overrides", *spec_option_names())}
        described.update(config=self.config.sha256, inputs=self.inputs.sha256 if self.inputs else None)
        return hashlib.sha256(json.dumps(described, sort_keys=True, default=list).encode()).hexdigest()

    def cli_args(self, command: str = RENDER) -> list[str]:
        """`command CONFIG --flag value ...`: this spec on the command line (a child process).
        Config overrides have no flag: such a spec cannot be said so."""
        if self.overrides:
            raise ValueError("a spec with config overrides has no command line")
        args = [command, self.config.path]
        for name, opt in options_of(RenderSpec):
            value = getattr(self, name)
            if command not in opt.commands or value == opt.check.default_value():
                continue
            if isinstance(opt.check, Bool):
                args.append(flag_of(name, opt))
            else:
                shown = value.path if isinstance(value, RunFile) else value
                shown = "x".join(map(str, shown)) if isinstance(shown, tuple) else str(shown)
                args += [flag_of(name, opt), shown]
        return args

    def renderer_options(self) -> dict:
        """The options the GL renderer takes (`renderer=True`), by name: a shard hands them to
        dodgeshade.render.pipeline.open_pipeline, which passes them on to GLRenderer."""
        return {name: getattr(self, name) for name, opt in options_of(type(self)) if opt.renderer}

    def manifest_fields(self, kind: str) -> dict:
        """What a `kind` run's manifest records of this spec: the options its command offers
        that the manifest records (dodgeshade.runs.manifest)."""
        out = {}
        for name, opt in options_of(type(self)):
            if opt.manifest and kind in opt.commands:
                value = getattr(self, name)
                out[name] = opt.recorded(value, self) if opt.recorded else value
        return out


@dataclass(frozen=True)
class RunOptions:
    """Where a run's files go and how it is carried out; none of it changes a frame."""

    out: str = field(  # no default: a run always names its folder
        metadata={
            "option": Option(
                Str("", min_len=1),
                {
                    RENDER: "Output folder (frames/, metrics.jsonl, manifest.json).",
                    REFERENCE: "Output folder (frames/, edges/, manifest.json).",
                },
                (RENDER, REFERENCE),
                job=True,
                metavar="DIRECTORY",
                required=True,
            )
        }
    )
    force: bool = option(
        Bool(False),
        {
            RENDER: "Replace a previous render in a non-empty --out folder.",
            REFERENCE: "Replace a previous reference run in a non-empty --out folder.",
            BATCH: "Replace previous renders in the jobs' output folders.",
        },
        (RENDER, REFERENCE, BATCH),
    )
    resume: bool = option(
        Bool(False),
        {
            RENDER: "Finish an interrupted render in --out: render only the frames it lacks.",
            BATCH: "Finish interrupted renders: render only the frames they lack.",
        },
        (RENDER, BATCH),
    )
    workers: int = option(Int(1, 1, 256), "Local worker processes (shards of frames).", (RENDER, BATCH))
    scheduler: str | None = option(
        Optional(Str("", min_len=1)),
        "Send the shards to this dask.distributed scheduler (e.g. tcp://host:8786).",
        (RENDER, BATCH),
    )
    scheduler_timeout: float = option(Float(10.0, 0.1, math.inf), "Seconds to wait for the scheduler.", (RENDER, BATCH))
    collect: bool = option(
        Bool(False),
        "With --scheduler: workers return frames to this process instead of writing --out.",
        (RENDER, BATCH),
    )
    checkpoints: str | None = option(
        Optional(Str("", min_len=1)),
        "Start shards from the latest checkpoint in this folder.",
        (RENDER,),
        path="folder",
    )
    gl_threads: int | None = option(Optional(Int(1, 1, 64)), "llvmpipe threads per worker (LP_NUM_THREADS).", (RENDER,))

    def __post_init__(self):
        if self.force and self.resume:
            raise UserError(FORCE_AND_RESUME)
        if self.collect and not self.scheduler:
            raise UserError("--collect only makes sense with --scheduler (local workers write into --out themselves).")
        if self.scheduler is not None and not scheduler_address_ok(self.scheduler):
            shown = self.scheduler if len(self.scheduler) <= 80 else self.scheduler[:60] + "..."
            raise UserError(
                f"--scheduler {shown!r} is not a scheduler's address; give it as tcp://HOST:PORT (or tls://, ws://, "
                "wss://, ucx://), as `dask scheduler` prints it."
            )


FORCE_AND_RESUME = "--force and --resume contradict each other: --force starts over, --resume finishes a run."

# Options that say how the config and script are loaded, not what is rendered.
LOAD_OPTIONS = {
    "allow_config_mismatch": Option(
        Bool(False), "Replay a script recorded against another config.", (RENDER, REFERENCE)
    ),
}


def options_of(cls) -> list[tuple[str, Option]]:
    """(field name, Option) of every field of `cls` that has one, in field order."""
    return [(f.name, f.metadata["option"]) for f in fields(cls) if "option" in f.metadata]


def spec_option_names() -> list[str]:
    return [name for name, _ in options_of(RenderSpec)]


def flag_of(name: str, opt: Option) -> str:
    return opt.flag or "--" + name.replace("_", "-")


def command_options(command: str) -> list[tuple[str, Option]]:
    """The options `command` offers, in the order its --help lists them: where, what, how."""
    chosen = options_of(RunOptions)[:1] + options_of(RenderSpec) + list(LOAD_OPTIONS.items())
    chosen += options_of(RunOptions)[1:]
    return [(name, opt) for name, opt in chosen if command in opt.commands]


def job_options() -> dict[str, Option]:
    """What a [[job]] (and golden_frames.check()) may set, by key."""
    return {name: opt for name, opt in options_of(RenderSpec) + options_of(RunOptions) if opt.job}


def check_values(values: dict, source: str, spec_class: type | None = None) -> dict:
    """`values` checked by their options' Specs (a None is "left out": the default). The keys are
    field names; an unknown one is refused with a did-you-mean, as in a config."""
    from dodgeshade.config.schema import unknown_key

    known = {name: opt for name, opt in options_of(spec_class or RenderSpec) if name not in ("inputs",)}
    out = {}
    for name, value in values.items():
        if name not in known:
            raise unknown_key(name, known, name, source)
        if value is not None:
            out[name] = known[name].check.check(value, name, source)
    return out


RESUME_KEYS = IDENTITY_KEYS + tuple(name for name, opt in options_of(RenderSpec) if opt.resume)

# A jobs file's [[job]] table (dodgeshade.runs.batch): config and out, and every job option.
JOB_SCHEMA = TableList(
    Table(
        {"config": Str("", min_len=1)} | {name: opt.check for name, opt in job_options().items()},
        required=("config", "out"),
    ),
    max_len=10_000,
)


_SCHEDULER = re.compile(r"(?:(?:tcp|tls|ucx|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):([0-9]{1,5})")


def scheduler_address_ok(address: str) -> bool:
    """A dask.distributed address with its port (what its client would refuse with a ValueError)."""
    match = _SCHEDULER.fullmatch(address) if len(address) <= 1000 else None
    return match is not None and 0 < int(match[2]) < 65536


def split_values(values: dict) -> tuple[dict, dict, dict]:
    """Command-line values (by field name) split into the spec's, the run options' and the loading's."""
    spec_names = set(spec_option_names())
    run_names = {name for name, _ in options_of(RunOptions)}
    spec = {k: v for k, v in values.items() if k in spec_names}
    run = {k: v for k, v in values.items() if k in run_names}
    load = {k: v for k, v in values.items() if k in LOAD_OPTIONS}
    return spec, run, load


def from_command(config_path: str, values: dict) -> tuple[RenderSpec, RunOptions]:
    """The spec and run options of a command's values (every one it offers, by field name)."""
    spec_values, run_values, load = split_values(values)
    options = RunOptions(**run_values)  # contradictions first: they need no loading
    inputs = spec_values.pop("inputs", None)
    spec = RenderSpec.load(config_path, inputs, **load, **spec_values)
    return spec, options
