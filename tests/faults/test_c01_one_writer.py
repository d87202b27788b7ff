"""Class 1: one writer per output folder, for render, batch and reference; the lock dies with
its process, so a killed run's folder is taken over."""

from __future__ import annotations

import fcntl
import json
import os
import signal

import pytest
from PIL import Image
from processes import HANG, kill_group, stop_env, wait_stopped

from .helpers import FAST, TINY, assert_clean_error, run_cli, start_cli


def hold_lock(folder):
    """The folder's lock, held by this process. Shared, on purpose: a run that takes it
    exclusively is refused by any holder, but a run that took it shared would be let in here,
    so these tests also catch a writer's lock weakened to a shared one."""
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / ".dodgeshade.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    return fd


def start_stopping(out, frames, point):
    """A render of tiny.toml at 64x48 that stops itself at `point` (dodgeshade/test_hooks.py)."""
    return start_cli(
        "render", TINY, "--out", out, "--frames", frames, "--size", "64x48", env=stop_env(point), start_new_session=True
    )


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


def test_a_render_started_while_another_holds_the_folder_is_refused_and_the_first_completes(tmp_path):
    """The overlap forced: the first render stops itself the moment it holds the lock (a stop
    point), the second starts then, and must be refused; the first, continued, completes."""
    out = tmp_path / "out"
    first = start_stopping(out, "0:12", "lock")
    try:
        wait_stopped(first)
        second = run_cli("render", TINY, "--out", out, "--frames", "0:12", "--size", "80x48", "--force")
        assert_clean_error(second, "is being written by another dodgeshade run", f"process {first.pid}")
        os.kill(first.pid, signal.SIGCONT)
        _, err = first.communicate(timeout=HANG)
        assert first.returncode == 0, err
    finally:
        kill_group(first)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and manifest["size"] == [64, 48]
    frames = sorted((out / "frames").iterdir())
    assert len(frames) == 12 and {Image.open(f).size for f in frames} == {(64, 48)}


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path):
    out = tmp_path / "out"
    first = start_stopping(out, "0:120", "frame:2")
    try:
        wait_stopped(first)  # frames 0 to 2 are in place, 117 to go
    finally:
        kill_group(first)  # kill -9, stopped as it is: no chance to clean up
    assert (out / ".dodgeshade.lock").exists()  # the file stays; its flock died with the process
    assert json.loads((out / "manifest.json").read_text())["complete"] is False
    result = run_cli("render", TINY, "--out", out, "--frames", "0:120", "--size", "64x48", "--resume", timeout=600)
    assert result.returncode == 0, result.stderr
    assert "117 of 120 frames" in result.stdout  # the three recorded before the kill are kept
    assert json.loads((out / "manifest.json").read_text())["complete"] is True
