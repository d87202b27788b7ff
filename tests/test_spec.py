"""The render spec says each option once: the flags of render, reference and batch, a jobs
file's keys, golden_frames.check()'s keywords, the manifest's fields and the resume keys all
come from its fields, and agree with them."""

import click
import pytest
from conftest import CONFIGS

from dodgeshade.config.schema import Bool, Choice, Int, Optional
from dodgeshade.doc_tables import commands
from dodgeshade.errors import ConfigError, UserError
from dodgeshade.runs.spec import (
    JOB_SCHEMA,
    LOAD_OPTIONS,
    RESUME_KEYS,
    RenderSpec,
    RunOptions,
    flag_of,
    from_command,
    job_options,
    options_of,
)

TINY = CONFIGS / "tiny.toml"
EVERY = options_of(RenderSpec) + options_of(RunOptions) + list(LOAD_OPTIONS.items())


@pytest.mark.parametrize("name,opt", EVERY, ids=[name for name, _ in EVERY])
def test_every_option_is_the_same_flag_with_the_same_range_on_every_command_that_offers_it(name, opt):
    known = commands()
    for command in opt.commands:
        params = {p.name: p for p in known[command].params if isinstance(p, click.Option)}
        assert name in params, f"{command} lacks {flag_of(name, opt)}"
        param = params[name]
        assert param.opts == [flag_of(name, opt)]
        check = opt.check.inner if isinstance(opt.check, Optional) else opt.check
        if isinstance(check, Bool):
            assert param.is_flag
        elif isinstance(check, Int):
            assert (param.type.min, param.type.max) == (check.lo, check.hi)
        elif isinstance(check, Choice):
            assert tuple(param.type.choices) == check.options
        if not param.required and not isinstance(check, Bool):
            assert param.default == opt.check.default_value()
    for command in {"render", "reference", "batch"} - set(opt.commands):
        assert name not in {p.name for p in known[command].params}


def test_a_jobs_file_takes_every_job_option_and_the_resume_keys_follow_the_fields():
    assert set(JOB_SCHEMA.item.fields) == {"config"} | set(job_options())
    assert JOB_SCHEMA.item.required == ("config", "out")
    resume = [name for name, opt in options_of(RenderSpec) if opt.resume]
    assert RESUME_KEYS[-len(resume) :] == tuple(resume) and {"shading", "format", "png_level"} <= set(resume)


def test_the_manifest_records_the_options_of_its_kind(tmp_path):
    spec = RenderSpec.load(TINY, png_level=6, depth=True, exact=True)
    render = spec.manifest_fields("render")
    assert render["png_level"] == 6 and render["depth"] is True and "exact" not in render
    reference = spec.manifest_fields("reference")
    assert reference["exact"] is True and reference["shadows"] is None  # tiny casts no shadows
    assert "png_level" not in reference
    assert set(render) == {n for n, o in options_of(RenderSpec) if o.manifest and "render" in o.commands}


def test_values_are_checked_as_a_jobs_file_checks_them_with_the_place_named():
    with pytest.raises(ConfigError, match=r"^golden_frames.check\(\), key samples: expected an integer from 1 to 16"):
        RenderSpec.load(TINY, source="golden_frames.check()", samples=99)
    with pytest.raises(ConfigError, match='unknown key "shadng".*Did you mean "shading"'):
        RenderSpec.load(TINY, shadng="flat")
    with pytest.raises(ConfigError, match="key size: expected"):
        RenderSpec.load(TINY, size="64")
    assert RenderSpec.load(TINY, size="64x48").size == RenderSpec.load(TINY, size=(64, 48)).size == (64, 48)
    with pytest.raises(UserError, match="--force and --resume contradict"):
        RunOptions(out="o", force=True, resume=True)


def test_the_spec_on_the_command_line_is_the_same_spec():
    """cli_args (how a child process is asked for a render) read back by `render`'s own options."""
    spec = RenderSpec.load(
        TINY,
        CONFIGS.parent / "tests/golden/inputs/tiny.inputs",
        frames="0:4",
        size=(64, 48),
        shading="flat",
        samples=1,
        platform="osmesa",
        png_level=0,
        depth=True,
    )
    args = spec.cli_args() + ["--out", "o"]
    assert args[0] == "render"
    command = commands()["render"]
    values = command.make_context("render", args[1:]).params
    again, options = from_command(
        values.pop("config_path"), {k: v for k, v in values.items() if k not in ("quiet", "as_json")}
    )
    assert again.key() == spec.key() and options.out == "o"


def test_a_pickled_spec_carries_no_loaded_objects_and_loads_them_again():
    import pickle

    spec = RenderSpec.load(TINY)
    spec.resources  # noqa: B018
    copy = pickle.loads(pickle.dumps(spec))
    assert not {"scene", "script", "resources"} & set(copy.__dict__)
    assert copy == spec and copy.scene.sha256 == spec.scene.sha256


def test_an_option_the_renderer_takes_reaches_its_constructor_by_name():
    """A field marked renderer=True needs no code between the spec and GLRenderer: the shard's
    open_pipeline call passes spec.renderer_options() on (here GLRenderer, which has no such
    parameter, refuses it by name before any GL starts)."""
    from dataclasses import dataclass

    from dodgeshade.render.pipeline import open_pipeline
    from dodgeshade.runs.spec import RENDER, option

    @dataclass(frozen=True)
    class WithMirrors(RenderSpec):
        mirrors: int = option(Int(0, 0, 4), "Mirror bounces.", (RENDER,), job=True, renderer=True)

    spec = WithMirrors.load(TINY, size=(32, 24), mirrors=2)
    assert spec.renderer_options() == {"mirrors": 2} and RenderSpec.load(TINY).renderer_options() == {}
    with pytest.raises(ConfigError, match="key mirrors: expected an integer from 0 to 4"):
        WithMirrors.load(TINY, mirrors=9)
    with pytest.raises(TypeError, match="mirrors"):
        open_pipeline(spec.scene, spec.size, platform="osmesa", resources=spec.resources, **spec.renderer_options())
