"""Every path a command writes, tried against every hostile case a user's workspace offers: an
input (the config, a golden, reference frames), an asset the config names, the same through
`sub/../`, a symbolic link to a user's file or folder, a regular file where a folder goes, a
folder holding the user's files. Each is refused with exit 2 in one paragraph naming the path
(and, with --json, one error object on stdout), before anything is written: the workspace is
byte-identical afterwards, no folder made (docs/reliability.md, "Outputs")."""

from __future__ import annotations

import os

import pytest
from output_cases import assert_refused, invoke, make_workspace, snapshot

JSON = "--json"


# command -> (option, kind, how its command line is made from the workspace and the path).
def _simulate(option):
    return lambda ws, p: ["simulate", ws.config, "--ticks", "30", option, p]


def _play(option):
    return lambda ws, p: ["play", ws.config, "--ticks", "1", option, p]


FILE_OUTPUTS = {
    "simulate --record": _simulate("--record"),
    "simulate --hashes": _simulate("--hashes"),
    "diff --markdown": lambda ws, p: ["diff", ws.golden, ws.actual, "--markdown", p],
    "play --record": _play("--record"),
    "play --screenshot": _play("--screenshot"),
    "play --pacing": _play("--pacing"),
}
FAST = ("--frames", "0:2", "--size", "48x36")
FOLDER_OUTPUTS = {
    "render --out": lambda ws, p: ["render", ws.config, *FAST, "--out", p],
    "render --force --out": lambda ws, p: ["render", ws.config, *FAST, "--force", "--out", p],
    "reference --out": lambda ws, p: ["reference", ws.config, *FAST, "--out", p],
    "diff --report": lambda ws, p: ["diff", ws.golden, ws.actual, "--report", p],
    "error --maps": lambda ws, p: ["error", ws.gl, ws.ref, "--maps", p],
    "accuracy --out": lambda ws, p: ["accuracy", "--config", ws.config, "--quick", "--out", p],
    "bench --out": lambda ws, p: ["bench", "--quick", "--only", "sim", "--out", p],
    "simulate --save-checkpoints": _simulate("--save-checkpoints"),
}


def _input_file(ws, command):
    """The input a file output must never replace: the config, or for diff a golden."""
    return ws.golden / "frame_000000.png" if command.startswith("diff") else ws.config


FILE_CASES = {
    "the config or a golden": lambda ws, c: _input_file(ws, c),
    "an asset the config names": lambda ws, c: ws.asset,
    "an asset through sub/../": lambda ws, c: ws.root / "sub" / ".." / "player.obj",
    "a texture the config names": lambda ws, c: ws.root / "brick_color.png",
    "a symbolic link to a user's file": lambda ws, c: ws.root / "linkfile",
    "a user's file": lambda ws, c: ws.notes,
    "a folder of user files": lambda ws, c: ws.user,
}
FOLDER_CASES = {
    "a folder holding the inputs": lambda ws, c: ws.root,
    "a folder holding the inputs, through sub/../": lambda ws, c: ws.root / "sub" / "..",
    "an input folder": lambda ws, c: ws.ref / "frames" if c.startswith("error") else ws.golden,
    "an asset the config names": lambda ws, c: ws.asset,
    "a regular file": lambda ws, c: ws.notes,
    "a symbolic link to a user's folder": lambda ws, c: ws.root / "linkdir",
    "a folder of user files": lambda ws, c: ws.user,
}
# A checkpoint folder takes the run's tick_N.ckpt beside a user's files (named by tick; a file of
# that name that is not this run's is refused), and `render --force` writes its own files beside
# a user's (it removes only what a previous manifest names): not faults there, tested below.
# (For these two commands "an input folder" is the goldens, which they do not read.)
BESIDE = ("a folder of user files", "an input folder", "a symbolic link to a user's folder")
ALLOWED = {(command, case) for command in ("simulate --save-checkpoints", "render --force --out") for case in BESIDE}


def _names(ws, path) -> tuple[str, ...]:
    return (str(path), os.path.normpath(path), os.path.realpath(path))


def _check(ws, command, args, path, monkeypatch):
    if command.startswith("play"):
        monkeypatch.setenv("DISPLAY", ":dodgeshade-test-no-such-display")  # the checks come before connecting
    before = snapshot(ws.root)
    result = invoke(*args, JSON)
    assert_refused(result, names=_names(ws, path))
    assert snapshot(ws.root) == before, "the refused command changed the workspace"


@pytest.mark.parametrize("case", FILE_CASES)
@pytest.mark.parametrize("command", FILE_OUTPUTS)
def test_a_file_output_over_an_input_or_a_users_file_is_refused_and_nothing_changes(
    command, case, tmp_path, monkeypatch
):
    ws = make_workspace(tmp_path / "ws")
    path = FILE_CASES[case](ws, command)
    _check(ws, command, FILE_OUTPUTS[command](ws, path), path, monkeypatch)


@pytest.mark.parametrize(
    ("command", "case"), [(c, k) for c in FOLDER_OUTPUTS for k in FOLDER_CASES if (c, k) not in ALLOWED]
)
def test_a_folder_output_over_inputs_or_a_users_files_is_refused_and_nothing_changes(
    command, case, tmp_path, monkeypatch
):
    ws = make_workspace(tmp_path / "ws")
    path = FOLDER_CASES[case](ws, command)
    _check(ws, command, FOLDER_OUTPUTS[command](ws, path), path, monkeypatch)


@pytest.mark.parametrize("case", ["a folder of user files", "a symbolic link to a user's folder"])
def test_force_renders_beside_a_users_files_and_leaves_them_alone(case, tmp_path):
    ws = make_workspace(tmp_path / "ws")
    folder = FOLDER_CASES[case](ws, "render")
    before = {n: (ws.user / n).read_bytes() for n in os.listdir(ws.user)}
    result = invoke(*FOLDER_OUTPUTS["render --force --out"](ws, folder), "--quiet")
    assert result.code == 0, result.stderr
    assert {n: (ws.user / n).read_bytes() for n in before} == before
    assert sorted(set(os.listdir(ws.user)) - set(before)) == [
        ".dodgeshade.lock",
        "frames",
        "manifest.json",
        "metrics.jsonl",
    ]


@pytest.mark.parametrize("case", ["a folder of user files", "a symbolic link to a user's folder"])
def test_checkpoints_go_beside_a_users_files_and_leave_them_alone(case, tmp_path):
    ws = make_workspace(tmp_path / "ws")
    folder = FOLDER_CASES[case](ws, "simulate")
    before = {n: (ws.user / n).read_bytes() for n in os.listdir(ws.user)}
    result = invoke("simulate", ws.config, "--ticks", "60", "--checkpoint-interval", "30", "--save-checkpoints", folder)
    assert result.code == 0, result.stderr
    assert {n: (ws.user / n).read_bytes() for n in before} == before
    assert sorted(set(os.listdir(ws.user)) - set(before)) == ["tick_000000000030.ckpt", "tick_000000000060.ckpt"]


@pytest.mark.parametrize(
    ("command", "inside"),
    [("diff --report", lambda ws: ws.golden / "frames"), ("error --maps", lambda ws: ws.ref / "frames" / "maps")],
)
def test_a_report_inside_an_input_folder_is_refused(command, inside, tmp_path, monkeypatch):
    """`diff --report G/frames` would hide a golden from the next diff; `error --maps REF/frames/x`
    would put heat maps among the reference frames."""
    ws = make_workspace(tmp_path / "ws")
    path = inside(ws)
    _check(ws, command, FOLDER_OUTPUTS[command](ws, path), path, monkeypatch)


def test_validate_reads_a_dangling_link_named_like_a_bundled_config_as_the_users_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "default").symlink_to(tmp_path / "nowhere")
    assert_refused(invoke("validate", "default"), names=("default",))


@pytest.mark.parametrize("entry", ["folder", "dangling link"])
@pytest.mark.parametrize("command", ["validate", "simulate", "render", "reference"])
def test_a_bundled_name_shadowed_by_a_folder_or_link_here_says_both(command, entry, tmp_path, monkeypatch):
    """`./default` read first, and not a file: the refusal names the bundled config it hides and
    how to reach it, and nothing is written."""
    monkeypatch.chdir(tmp_path)
    if entry == "folder":
        (tmp_path / "default").mkdir()
    else:
        (tmp_path / "default").symlink_to(tmp_path / "nowhere")
    extra = (
        ["--out", tmp_path / "out", "--frames", "0:1", "--size", "16x16"] if command in ("render", "reference") else []
    )
    before = snapshot(tmp_path)
    result = invoke(command, "default", *extra)
    assert_refused(result, "names the bundled config 'default'", "run from another folder", names=("default",))
    assert snapshot(tmp_path) == before


# Cases only one rule refuses (the others would let them through), so that each rule is proven alone.
def test_an_output_onto_its_own_input_of_the_same_kind_is_refused(tmp_path):
    """`--record` onto the very script `--inputs` reads: an earlier script, so only the rule that
    an output is never an input refuses it."""
    ws = make_workspace(tmp_path / "ws")
    script = ws.root / "take.inputs"
    assert invoke("simulate", ws.config, "--ticks", "30", "--record", script).code == 0
    before = snapshot(ws.root)
    result = invoke("simulate", ws.config, "--inputs", script, "--record", ws.root / "sub" / ".." / "take.inputs")
    assert_refused(result, "never replaces an input", names=("take.inputs",))
    assert snapshot(ws.root) == before


@pytest.mark.parametrize("command", ["simulate --record", "simulate --hashes", "play --record"])
def test_an_output_where_an_asset_would_be_found_first_is_refused(command, tmp_path, monkeypatch):
    """enemy.obj is not next to the config (the packaged one is used): a file written there
    would take the asset's place in the next run."""
    ws = make_workspace(tmp_path / "ws")
    path = ws.root / "enemy.obj"
    _check(ws, command, FILE_OUTPUTS[command](ws, path), path, monkeypatch)


@pytest.mark.parametrize("command", ["render --out", "reference --out"])
def test_a_run_folder_where_an_asset_would_be_found_first_is_refused(command, tmp_path, monkeypatch):
    ws = make_workspace(tmp_path / "ws")
    path = ws.root / "enemy.obj"
    _check(ws, command, FOLDER_OUTPUTS[command](ws, path), path, monkeypatch)


def test_a_link_to_an_earlier_output_of_the_same_kind_is_not_replaced(tmp_path):
    """The link is the user's (to a script of theirs elsewhere): --record replaces only a
    regular file, never the link."""
    ws = make_workspace(tmp_path / "ws")
    theirs = tmp_path / "theirs.inputs"
    assert invoke("simulate", ws.config, "--ticks", "30", "--record", theirs).code == 0
    (ws.root / "take.inputs").symlink_to(theirs)
    before, kept = snapshot(ws.root), theirs.read_bytes()
    result = invoke("simulate", ws.config, "--ticks", "60", "--record", ws.root / "take.inputs")
    assert_refused(result, "symbolic link", names=("take.inputs",))
    assert snapshot(ws.root) == before and theirs.read_bytes() == kept
