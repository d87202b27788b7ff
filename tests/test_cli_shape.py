"""One shape for every command (issue 26 part 4, issue 27 part 3), tested over click's command
tree so that a command added later is tested too: every command takes --quiet and --json; a
failure with --json prints one object on stdout; a usage error is one paragraph in the
project's style (exit 2, no "Usage:" block); and no malformed value of any option or argument,
by its type's class, reaches exit 3 or makes a folder."""

from __future__ import annotations

import json
import shutil

import click
import pytest
from conftest import ROOT
from output_cases import invoke, png

from dodgeshade.cli import main


def _commands():
    ctx = click.Context(main)
    found = {}

    def walk(group, path):
        for name in group.list_commands(ctx):
            command = group.get_command(ctx, name)
            if isinstance(command, click.Group):
                walk(command, [*path, name])
            else:
                found[" ".join([*path, name])] = command

    walk(main, [])
    return found


COMMANDS = _commands()


def test_the_tree_is_what_these_tests_know():
    assert set(COMMANDS) == set(BASES), "a command was added or removed: give it a base command line below"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_takes_quiet_and_json(name):
    options = {opt for p in COMMANDS[name].params for opt in getattr(p, "opts", [])}
    assert {"--quiet", "-q", "--json"} <= options, name


@pytest.fixture
def place(tmp_path, monkeypatch):
    """Inputs for every command's base command line; the working folder is tmp_path."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("DISPLAY", ":dodgeshade-test-no-such-display")  # play's checks come before connecting
    shutil.copy(ROOT / "configs" / "tiny.toml", tmp_path / "scene.toml")
    for folder in ("golden", "actual", "gl/frames", "ref/frames"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "frame_000000.png").write_bytes(png(len(folder)))
    (tmp_path / "jobs.toml").write_text('[[job]]\nconfig = "scene.toml"\nout = "out"\nframes = "0:1"\nsize = "32x24"\n')
    assert invoke("simulate", "scene.toml", "--ticks", "5", "--record", "take.inputs").code == 0
    return tmp_path


SMALL = ["--frames", "0:1", "--size", "32x24"]
# Each command's line that does the least work, and its output folder (never to be made by a refusal).
BASES = {
    "accuracy": (["accuracy", "--config", "scene.toml", "--quick", *SMALL, "--out", "out"], "out"),
    "batch": (["batch", "jobs.toml"], "out"),
    "bench": (["bench", "--quick", "--only", "sim", "--out", "out"], "out"),
    "diff": (["diff", "golden/frame_000000.png", "actual/frame_000000.png", "--report", "out"], "out"),
    "error": (["error", "gl", "ref", "--maps", "out"], "out"),
    "golden approve": (["golden", "approve", "no-results", "--root", "."], None),
    "golden update": (["golden", "update", "golden", "actual", "--dry-run"], None),
    "info": (["info"], None),
    "play": (["play", "scene.toml", "--ticks", "1"], None),
    "reference": (["reference", "scene.toml", *SMALL, "--out", "out"], "out"),
    "render": (["render", "scene.toml", *SMALL, "--out", "out"], "out"),
    "simulate": (["simulate", "scene.toml", "--ticks", "5", "--save-checkpoints", "out"], "out"),
    "validate": (["validate", "scene.toml"], None),
    "verify": (["verify", "take.inputs"], None),
}

LONG = "x" * 5000
# Malformed values by the parameter's type class; every one must be refused (exit 2).
BY_TYPE = {
    "IntRange": ["-1", "abc", "1" + "0" * 40, "1.5"],
    "FloatRange": ["-1", "abc", "nan", "inf"],
    "Choice": ["nope", ""],
    "SizeType": ["0x0", "99999x99999", "axb", LONG],
    "Fraction": ["abc", "200%", "-1", "nan"],
    "Path": [LONG],
    "StringParamType": [LONG],
}
# Options of plain text with values of their own meaning.
BY_NAME = {
    "--frames": ["x", "5:2", "1:2:0", "0:99999999999999999999999", LONG],
    "--scheduler": ["notaurl", "tcp://", LONG],
}


def _cases():
    for name, command in COMMANDS.items():
        for param in command.params:
            if getattr(param, "is_flag", False) or param.name in ("help",):
                continue
            label = param.opts[0] if param.param_type_name == "option" else param.name
            classes = [c.__name__ for c in type(param.type).__mro__ if c.__name__ in BY_TYPE]
            values = BY_NAME.get(label, BY_TYPE[classes[0]] if classes else None)
            assert values is not None, f"{name} {label}: a type these tests do not know ({type(param.type).__name__})"
            for value in values:
                yield name, param, label, value


def _line(name, param, label, value):
    base, _ = BASES[name]
    argv = list(base)
    if param.param_type_name == "argument":
        position = [p for p in COMMANDS[name].params if p.param_type_name == "argument"].index(param)
        skip = len(name.split())
        positionals = [i for i in range(skip, len(argv)) if not argv[i].startswith("-") and not _is_value(argv, i)]
        argv[positionals[position]] = value
    elif label in argv:
        argv[argv.index(label) + 1] = value
    else:
        argv += [label, value]
    return argv


def _is_value(argv, i):
    return argv[i - 1].startswith("--") and argv[i - 1] not in ("--quick", "--dry-run")


CASES = list(_cases())


@pytest.mark.parametrize(
    ("name", "label", "value"), [(n, lab, v) for n, _, lab, v in CASES], ids=lambda x: str(x)[:24] or "empty"
)
def test_no_malformed_value_reaches_an_internal_error_or_makes_a_folder(name, label, value, place):
    param = next(p for n, p, lab, _ in CASES if n == name and lab == label)
    argv = _line(name, param, label, value)
    _, out = BASES[name]
    result = invoke(*argv, "--json")
    assert result.code == 2, (argv[:8], result.code, result.stderr[-800:])
    message = result.message()
    assert len(message) == 1 and message[0].startswith("error: ") and "Traceback" not in result.stderr, result.stderr
    assert json.loads(result.stdout)["exit"] == 2
    if out is not None:
        assert not (place / out).exists(), f"{argv}: refused, but made {out}"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_usage_error_is_one_paragraph_and_exit_2_with_its_json(name):
    result = invoke(*name.split(), "--no-such-option", "--json")
    assert result.code == 2, result.stderr
    assert result.message() == [
        f"error: dodgeshade {name}: no such option '--no-such-option'; see `dodgeshade {name} --help`."
    ]
    assert "Usage:" not in result.stderr
    assert json.loads(result.stdout) == {
        "error": f"dodgeshade {name}: no such option '--no-such-option'; see `dodgeshade {name} --help`.",
        "exit": 2,
        "kind": "usage",
        "command": f"dodgeshade {name}",
    }


def test_a_bad_choice_names_the_option_in_the_same_paragraph():
    result = invoke("render", "tiny", "--shading", "glossy")
    assert result.code == 2
    (line,) = result.message()
    assert line.startswith("error: dodgeshade render: invalid value for '--shading': 'glossy' is not one of ")
    assert line.endswith("; see `dodgeshade render --help`.")


def test_no_command_is_a_usage_error_listing_the_commands():
    result = invoke()
    assert result.code == 2
    assert result.message()[0].startswith("error: dodgeshade: no command given (the commands: accuracy, batch, ")
    with_json = invoke("--json")  # an option of the commands, not of the group: a usage error, as JSON too
    assert with_json.code == 2 and json.loads(with_json.stdout)["kind"] == "usage"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_failing_with_json_prints_one_error_object_on_stdout(name, place):
    """A bad input (a missing file where the command reads one) with --json and --quiet."""
    base, _ = BASES[name]
    argv = [a.replace("scene.toml", "missing.toml").replace("take.inputs", "missing.inputs") for a in base]
    argv = {
        "batch": ["batch", "missing.toml"],
        "diff": ["diff", "missing", "actual"],
        "error": ["error", "missing", "ref"],
        "golden update": ["golden", "update", "missing", "actual"],
        "bench": ["bench", "--quick", "--only", "sim", "--out", "scene.toml"],  # a file where its folder goes
        "info": ["info", "--platform-does-not-exist"],
    }.get(name, argv)
    result = invoke(*argv, "--quiet", "--json")
    assert result.code == 2, (argv, result.stderr)
    shape = json.loads(result.stdout)  # one object, nothing else on stdout
    (line,) = result.message()
    assert shape["exit"] == 2 and shape["error"] == line.removeprefix("error: ")
    assert shape["kind"] in ("input", "usage") and shape["command"] == f"dodgeshade {name}"
