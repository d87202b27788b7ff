"""Class 3: an output never overwrites an input of the same run or of another job, through
symlinks and `..` too: simulate, render, reference, batch, diff, golden update, error."""

from __future__ import annotations

import os

import numpy as np
from PIL import Image

from .helpers import FAST, TINY, assert_clean_error, copy_config, run_cli, tree


def test_simulate_outputs_onto_its_inputs_are_refused(tmp_path):
    config = copy_config(tmp_path / "c")
    script = tmp_path / "c" / "run.inputs"
    assert run_cli("simulate", config, "--ticks", "20", "--record", script).returncode == 0
    checkpoints = tmp_path / "ckpt"
    assert (
        run_cli(
            "simulate", config, "--ticks", "20", "--save-checkpoints", checkpoints, "--checkpoint-interval", "10"
        ).returncode
        == 0
    )
    checkpoint = checkpoints / "tick_000000000010.ckpt"
    os.symlink(config, tmp_path / "link.toml")
    originals = {p: p.read_bytes() for p in (config, script, checkpoint)}
    cases = [
        (("--record", config), "is the same file as CONFIG"),
        (("--hashes", config), "is the same file as CONFIG"),
        (("--record", tmp_path / "link.toml"), "is the same file as CONFIG"),  # a symlink to the config
        (("--hashes", tmp_path / "c" / ".." / "c" / "scene.toml"), "is the same file as CONFIG"),  # via ..
        (("--inputs", script, "--record", script), "is the same file as --inputs"),
        (("--inputs", script, "--hashes", script), "is the same file as --inputs"),
        (("--record", tmp_path / "x", "--hashes", tmp_path / "x"), "both name"),
        (("--from-checkpoint", checkpoint, "--hashes", checkpoint), "is the same file as --from-checkpoint"),
        (("--from-checkpoint", checkpoint, "--save-checkpoints", checkpoints), "holds the input --from-checkpoint"),
        (("--save-checkpoints", tmp_path / "c"), "holds the input CONFIG"),
    ]
    for args, fragment in cases:
        assert_clean_error(run_cli("simulate", config, "--ticks", "20", *args), fragment)
    assert {p: p.read_bytes() for p in originals} == originals


def test_render_and_reference_out_holding_an_input_is_refused(tmp_path):
    config = copy_config(tmp_path / "proj")
    result = run_cli("render", config, "--out", tmp_path / "proj", *FAST, "--force")
    assert_clean_error(result, "holds the input CONFIG")
    assert_clean_error(
        run_cli("render", config, "--out", tmp_path / "proj" / ".." / "proj", *FAST, "--force"),
        "holds the input CONFIG",
    )
    assert_clean_error(
        run_cli("reference", config, "--out", tmp_path / "proj", "--frames", "0:1", "--force"), "holds the input CONFIG"
    )
    script = tmp_path / "out" / "run.inputs"
    script.parent.mkdir()
    assert run_cli("simulate", config, "--ticks", "20", "--record", script).returncode == 0
    assert_clean_error(
        run_cli("render", config, "--inputs", script, "--out", tmp_path / "out", "--frames", "0:2", "--force"),
        "holds the input --inputs",
    )
    assert script.exists() and config.exists()


def _jobs(path, jobs):
    text = "".join(f'[[job]]\nconfig = "{c}"\nout = "{o}"\nframes = "0:2"\nsize = "48x36"\n' for c, o in jobs)
    path.write_text(text)
    return path


def test_batch_jobs_that_share_nest_or_hold_inputs_are_refused_before_any_renders(tmp_path):
    config = copy_config(tmp_path / "proj")
    first = tmp_path / "first"
    cases = [
        ([(TINY, first), (TINY, first)], "the same out"),
        ([(TINY, first), (TINY, tmp_path / "first" / ".." / "first")], "the same out"),
        ([(TINY, first), (TINY, first / "inner")], "nested outs"),
        ([(TINY, first), (config, tmp_path / "proj")], "holds job 2's config"),
        ([(config, first), (TINY, tmp_path / "proj")], "holds job 1's config"),
        ([(TINY, tmp_path)], "holds the jobs file"),
    ]
    for number, (jobs, fragment) in enumerate(cases):
        path = _jobs(tmp_path / f"jobs{number}.toml", jobs)
        assert_clean_error(run_cli("batch", path, "--force"), fragment)
        assert not first.exists()  # nothing rendered before the check


def test_batch_checks_every_job_before_the_first_renders(tmp_path):
    bad = copy_config(tmp_path / "bad", "\n[bogus]\nx = 1\n")
    jobs = _jobs(tmp_path / "jobs.toml", [(TINY, tmp_path / "a"), (bad, tmp_path / "b")])
    assert_clean_error(run_cli("batch", jobs), "bogus")
    assert not (tmp_path / "a").exists()
    (tmp_path / "b2").mkdir()
    (tmp_path / "b2" / "manifest.json").write_text("{}")
    jobs = _jobs(tmp_path / "jobs2.toml", [(TINY, tmp_path / "a"), (TINY, tmp_path / "b2")])
    assert_clean_error(run_cli("batch", jobs, "--force"), "job 2", "is not a dodgeshade manifest")
    assert not (tmp_path / "a").exists()
    jobs.write_text(jobs.read_text() + 'frames = "0:1"\n')  # job 2 given frames twice: bad TOML
    assert_clean_error(run_cli("batch", jobs), "is not valid TOML")


def _png(path, value=0):
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.full((6, 8, 3), value, np.uint8)).save(path)


def test_diff_report_and_golden_update_never_write_into_their_inputs(tmp_path):
    goldens, actual = tmp_path / "goldens", tmp_path / "actual"
    _png(goldens / "f.png")
    _png(actual / "f.png", 9)
    before = tree(goldens)
    assert_clean_error(run_cli("diff", goldens, actual, "--report", goldens), "--report", "holds the input EXPECTED")
    assert_clean_error(run_cli("diff", goldens, actual, "--report", actual / "."), "holds the input ACTUAL")
    assert_clean_error(run_cli("golden", "update", goldens, goldens), "GOLDEN_DIR", "holds the input ACTUAL_DIR")
    assert_clean_error(run_cli("golden", "update", actual, goldens / ".." / "actual"), "holds the input ACTUAL_DIR")
    assert_clean_error(run_cli("error", goldens, actual, "--maps", actual), "--maps", "holds the input REF_DIR")
    assert tree(goldens) == before and not (actual / "index.html").exists()
