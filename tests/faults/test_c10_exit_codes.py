"""Class 10: exit codes a CI script can trust: 0 ok, 1 differences only, 2 bad input, 130
interrupted, 3 an internal error with its traceback in a file (or on the terminal with --debug)."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
from pathlib import Path

from processes import HANG, stop_env, wait_stopped

from .helpers import ROOT, TINY, run_cli, start_cli

# A bug planted in a child process only: the command's library function raises.
BUGGY = """
import sys
import dodgeshade.runs.simulation as simulate
def broken(*args, **kwargs):
    raise ZeroDivisionError("planted bug")
simulate.simulate = broken
from dodgeshade.cli import main
sys.argv = ["dodgeshade"] + sys.argv[1:]
main()
"""


def run_buggy(*args):
    return subprocess.run(
        [sys.executable, "-c", BUGGY, *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=60
    )


def test_an_internal_error_exits_3_with_one_line_and_a_traceback_file():
    result = run_buggy("simulate", TINY, "--ticks", "5")
    assert result.returncode == 3
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("internal error") and "ZeroDivisionError: planted bug" in lines[0]
    path = Path(re.search(r"the traceback is in (\S+?) \(please", lines[0]).group(1))
    text = path.read_text()
    assert "Traceback (most recent call last)" in text and "planted bug" in text
    path.unlink()


def test_debug_prints_the_traceback_instead():
    result = run_buggy("--debug", "simulate", TINY, "--ticks", "5")
    assert result.returncode == 3
    assert "Traceback (most recent call last)" in result.stderr and "internal error" in result.stderr.splitlines()[-1]


def test_bad_input_is_2_on_every_command_never_1(tmp_path):
    missing = tmp_path / "missing"
    for command in [
        ("validate", missing),
        ("simulate", missing),
        ("render", missing, "--out", tmp_path / "o"),
        ("verify", missing),
        ("batch", missing),
        ("reference", missing, "--out", tmp_path / "o"),
        ("diff", missing, missing),
        ("golden", "update", missing, missing),
        ("error", missing, missing),
        ("simulate", TINY, "--ticks", "0"),
        ("render", TINY, "--out", tmp_path / "o", "--size", "nope"),
        ("bench", "--only", "nope"),
    ]:
        result = run_cli(*command)
        assert result.returncode == 2, (command, result.returncode, result.stderr)
        assert "Traceback" not in result.stderr


def test_an_interrupted_render_exits_130_and_says_so_in_its_manifest(tmp_path):
    out = tmp_path / "out"
    process = start_cli("render", TINY, "--out", out, "--size", "64x48", env=stop_env("frame:2"))
    try:
        wait_stopped(process)  # mid-run for certain: frame 2 is in place, 117 to go
        process.send_signal(signal.SIGINT)  # waits, pending, until the run goes on
        process.send_signal(signal.SIGCONT)
        assert process.wait(timeout=HANG) == 130
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert "Traceback" not in process.stderr.read()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is False and manifest.get("interrupted") is True


def test_differences_are_1(tmp_path):
    import numpy as np
    from PIL import Image

    (tmp_path / "g").mkdir()
    (tmp_path / "a").mkdir()
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(tmp_path / "g" / "f.png")
    Image.fromarray(np.full((8, 8, 3), 200, np.uint8)).save(tmp_path / "a" / "f.png")
    assert run_cli("diff", tmp_path / "g", tmp_path / "a").returncode == 1
