"""Class 6: every user fault is one paragraph and exit 2: special files and oversize files as
every input, deep nesting, bad bytes, and every output option pointed at a missing, read-only,
file-where-folder or full place, checked before anything is written."""

from __future__ import annotations

import json
import os

import pytest

from .helpers import TINY, assert_clean_error, copy_config, fill, run_cli, tmpfs


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rec")
    config = copy_config(folder)
    script = folder / "run.inputs"
    assert run_cli("simulate", config, "--ticks", "20", "--record", script).returncode == 0
    return config, script


def input_commands(tmp_path, config, script, bad):
    """Every command with `bad` in the place of one input, and what the message names."""
    jobs_dir = tmp_path / "jobs"
    jobs_dir.mkdir(exist_ok=True)
    goldens = tmp_path / "goldens"
    (goldens / "frames").mkdir(parents=True, exist_ok=True)
    return [
        ("validate", bad),
        ("simulate", bad, "--ticks", "5"),
        ("simulate", config, "--inputs", bad),
        ("render", bad, "--out", tmp_path / "o1", "--frames", "0:1"),
        ("render", config, "--inputs", bad, "--out", tmp_path / "o2", "--frames", "0:1"),
        ("reference", bad, "--out", tmp_path / "o3", "--frames", "0:1"),
        ("verify", bad),
        ("verify", script, "--config", bad),
        ("batch", bad),
        ("simulate", config, "--ticks", "5", "--from-checkpoint", bad),
    ]


def test_fifos_devices_and_oversize_files_as_any_input(tmp_path, recorded):
    config, script = recorded
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    big = tmp_path / "big.toml"
    with open(big, "wb") as handle:
        handle.truncate(300 << 20)  # sparse: larger than every cap, costs no disk
    for bad, fragment in ((fifo, "named pipe"), ("/dev/zero", "is a device"), (big, "larger than")):
        for command in input_commands(tmp_path, config, script, bad):
            result = run_cli(*command)
            assert_clean_error(result, fragment)
    assert not any((tmp_path / name).exists() for name in ("o1", "o2", "o3"))


def test_a_gates_file_and_a_png_that_are_special_files(tmp_path):
    goldens, actual = tmp_path / "g", tmp_path / "a"
    goldens.mkdir()
    actual.mkdir()
    from PIL import Image

    Image.new("RGB", (4, 4)).save(goldens / "f.png")
    Image.new("RGB", (4, 4)).save(actual / "f.png")
    os.mkfifo(goldens / "dodgeshade-gates.toml")
    assert_clean_error(run_cli("diff", goldens, actual), "named pipe")
    os.unlink(goldens / "dodgeshade-gates.toml")
    (goldens / "dodgeshade-gates.toml").write_text("[gates]\n" + "x = " + "[" * 200 + "]" * 200 + "\n")
    assert_clean_error(run_cli("diff", goldens, actual), "nests tables or arrays")
    os.unlink(goldens / "dodgeshade-gates.toml")
    os.mkfifo(tmp_path / "x.png")
    assert_clean_error(run_cli("diff", tmp_path / "x.png", actual / "f.png"), "named pipe")


def test_deep_nesting_and_bad_bytes_in_every_text_input(tmp_path, recorded):
    config, script = recorded
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    deep_tables = tmp_path / "deep2.toml"
    deep_tables.write_text("a = " + "{b = " * 3000 + "1" + "}" * 3000 + "\n")
    latin = tmp_path / "latin.toml"
    latin.write_bytes(TINY.read_bytes()[:40] + b"# caf\xe9\n" + TINY.read_bytes()[40:])
    latin_script = tmp_path / "latin.inputs"
    latin_script.write_bytes(script.read_bytes() + b"# \xff\n")
    for command, fragment in [
        (("validate", deep), "nests tables or arrays 5000 deep"),
        (("validate", deep_tables), "nests tables or arrays"),
        (("batch", deep), "nests tables or arrays"),
        (("validate", latin), "byte offset 45"),
        (("batch", latin), "not UTF-8"),
        (("verify", latin_script), f"byte offset {len(script.read_bytes()) + 2}"),
        (("simulate", config, "--inputs", latin_script), "0xff"),
    ]:
        assert_clean_error(run_cli(*command), fragment)


def test_wrongly_typed_jobs_values(tmp_path):
    """A [[job]] is checked by the render spec's own schema (dodgeshade.runs.spec), so a bad
    value is located and worded as a config's would be."""
    jobs = tmp_path / "jobs.toml"
    for line, fragment in [
        ("frames = 3", "key job[1].frames: expected a string"),
        ("size = [1, 2]", 'key job[1].size: expected "WIDTHxHEIGHT" (such as "160x120"), each side from 16'),
        ("size = 7", 'key job[1].size: expected "WIDTHxHEIGHT"'),
        ('samples = "4"', "key job[1].samples: expected an integer from 1 to 16"),
        ("samples = true", "key job[1].samples: expected an integer from 1 to 16"),
        ("samples = 99", "key job[1].samples: expected an integer from 1 to 16, found 99"),
        ("png_level = 1.5", "key job[1].png_level: expected an integer from 0 to 9"),
        ('format = "jpg"', 'key job[1].format: expected one of "png", "npy"'),
        ("shading = 3", 'key job[1].shading: expected one of "auto"'),
        ("depth = 1", "key job[1].depth: expected true or false"),
        ('out = ""', "key job[1].out: expected a string that is not empty"),
    ]:
        out_line = "" if line.startswith("out") else f'out = "{tmp_path / "o"}"\n'
        jobs.write_text(f'[[job]]\nconfig = "{TINY}"\n{out_line}{line}\n')
        assert_clean_error(run_cli("batch", jobs), fragment)
    jobs.write_text(f'[[job]]\nconfig = "{TINY}"\n')
    assert_clean_error(run_cli("batch", jobs), 'key job[1]: "out" is missing')
    jobs.write_text("job = 3\n")
    assert_clean_error(run_cli("batch", jobs), "holds no [[job]] tables")
    jobs.write_text('defaults = 3\n[[job]]\nconfig = "x"\nout = "y"\n')
    assert_clean_error(run_cli("batch", jobs), "defaults must be a table")
    assert not (tmp_path / "o").exists()


def output_commands(config, place):
    """Every command and output option, writing to `place`."""
    return [
        ("simulate", config, "--ticks", "5", "--record", place / "r.inputs"),
        ("simulate", config, "--ticks", "5", "--hashes", place / "h.txt"),
        ("simulate", config, "--ticks", "5", "--save-checkpoints", place / "ck", "--checkpoint-interval", "2"),
        ("render", config, "--out", place / "out", "--frames", "0:1", "--size", "24x18"),
        ("reference", config, "--out", place / "ref", "--frames", "0:1", "--size", "24x18"),
        ("bench", "--quick", "--only", "sim", "--out", place / "bench"),
    ]


def test_every_output_option_on_a_read_only_file_system(tmp_path, recorded):
    config, _ = recorded
    with tmpfs(read_only=True) as place:
        for command in output_commands(config, place):
            assert_clean_error(run_cli(*command), "read-only")


def test_every_output_option_on_a_full_disk(tmp_path, recorded):
    config, _ = recorded
    with tmpfs("256k") as place:
        fill(place)
        for command in output_commands(config, place):
            assert_clean_error(run_cli(*command), "full")
        (place / "filler").unlink()
        (place / "filler2").unlink()
        assert not [p for p in place.iterdir()]  # nothing was created


def test_a_disk_that_fills_during_a_run(tmp_path, recorded):
    config, _ = recorded
    with tmpfs("160k") as place:
        result = run_cli("render", config, "--out", place / "out", "--frames", "0:120", "--size", "64x48")
        assert_clean_error(result, "cannot write", "--resume")
        manifest = json.loads((place / "out" / "manifest.json").read_text())
        assert manifest["complete"] is False
        assert not [p for p in (place / "out" / "frames").iterdir() if p.name.endswith(".partial")]
        result = run_cli("simulate", config, "--ticks", "200000", "--hashes", place / "h.txt")
        assert_clean_error(result, "cannot be written")
        assert not (place / "h.txt").exists() and not (place / ".h.txt.partial").exists()


def test_file_where_a_folder_is_needed_and_missing_folders(tmp_path, recorded):
    config, _ = recorded
    a_file = tmp_path / "file"
    a_file.write_text("x")
    for command, fragment in [
        (("render", config, "--out", a_file, "--frames", "0:1"), "is not a folder"),
        (("render", config, "--out", a_file / "sub", "--frames", "0:1"), "is a file, not a folder"),
        (("reference", config, "--out", a_file, "--frames", "0:1"), "is not a folder"),
        (("simulate", config, "--ticks", "5", "--save-checkpoints", a_file / "ck"), "is a file, not a folder"),
        (("simulate", config, "--ticks", "5", "--record", tmp_path / "missing" / "r.inputs"), "does not exist"),
        (("simulate", config, "--ticks", "5", "--hashes", a_file / "h.txt"), "is not a folder"),
        (("bench", "--quick", "--only", "sim", "--out", a_file / "b"), "is a file, not a folder"),
    ]:
        assert_clean_error(run_cli(*command), fragment)
    assert a_file.read_text() == "x"


def test_nothing_is_created_when_an_argument_is_bad(tmp_path, recorded):
    config, _ = recorded
    for command in [
        ("render", config, "--out", tmp_path / "o", "--frames", "0:99999"),
        ("render", config, "--out", tmp_path / "o", "--size", "0x0"),
        ("render", config, "--out", tmp_path / "o", "--inputs", tmp_path / "none.inputs"),
        ("render", config, "--out", tmp_path / "o", "--frames", "0:1", "--resume"),
        ("reference", config, "--out", tmp_path / "o", "--frames", "5:1"),
        (
            "simulate",
            config,
            "--ticks",
            "5",
            "--save-checkpoints",
            tmp_path / "o",
            "--from-checkpoint",
            tmp_path / "no",
        ),
    ]:
        result = run_cli(*command)
        assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
        assert not (tmp_path / "o").exists()
