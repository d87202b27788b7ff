"""Class 1: one writer per output folder, for render, batch and reference; the lock dies with
its process, so a killed run's folder is taken over."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import time

import pytest
from PIL import Image

from .helpers import FAST, TINY, assert_clean_error, run_cli, start_cli


def hold_lock(folder):
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / ".dodgeshade.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return fd


@pytest.mark.parametrize("force", [False, True])
def test_render_into_a_folder_another_process_writes_is_refused(tmp_path, force):
    out = tmp_path / "out"
    fd = hold_lock(out)
    try:
        result = run_cli("render", TINY, "--out", out, *FAST, *(["--force"] if force else []))
        assert_clean_error(result, "is being written by another dodgeshade run")
        assert not (out / "manifest.json").exists() and not (out / "frames").exists()
    finally:
        os.close(fd)


def test_reference_and_batch_into_a_locked_folder_are_refused(tmp_path):
    out = tmp_path / "out"
    fd = hold_lock(out)
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(f'[[job]]\nconfig = "{TINY}"\nout = "{out}"\nframes = "0:2"\nsize = "48x36"\n')
    try:
        assert_clean_error(
            run_cli("reference", TINY, "--out", out, "--frames", "0:1", "--size", "24x18", "--force"),
            "is being written by another",
        )
        assert_clean_error(run_cli("batch", jobs, "--force"), "is being written by another")
    finally:
        os.close(fd)


def test_two_renders_started_at_once_one_wins_and_its_folder_is_consistent(tmp_path):
    out = tmp_path / "out"
    a = start_cli("render", TINY, "--out", out, "--frames", "0:12", "--size", "64x48", "--force")
    b = start_cli("render", TINY, "--out", out, "--frames", "0:12", "--size", "80x48", "--force")
    results = [(p.wait(timeout=300), p.stderr.read()) for p in (a, b)]
    codes = sorted(code for code, _ in results)
    # Either one was refused while the other wrote, or (started too far apart to overlap) both ran in turn.
    assert codes in ([0, 2], [0, 0]), results
    for code, err in results:
        if code == 2:
            assert "is being written by another dodgeshade run" in err and "Traceback" not in err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True
    width, height = manifest["size"]
    frames = sorted((out / "frames").iterdir())
    assert len(frames) == 12
    assert {Image.open(f).size for f in frames} == {(width, height)}  # every frame is the manifest's size


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path):
    out = tmp_path / "out"
    first = start_cli("render", TINY, "--out", out, "--frames", "0:120", "--size", "64x48")
    deadline = time.monotonic() + 120
    while not any((out / "frames").glob("frame_*.png")):
        assert time.monotonic() < deadline and first.poll() is None, "the first render ended before it could be killed"
        time.sleep(0.2)
    first.send_signal(signal.SIGKILL)
    first.wait()
    assert (out / ".dodgeshade.lock").exists()  # the file stays; its flock died with the process
    result = run_cli("render", TINY, "--out", out, "--frames", "0:120", "--size", "64x48", "--resume", timeout=600)
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "manifest.json").read_text())["complete"] is True
