"""`scripts/dev test --load N` (or DODGESHADE_TEST_LOAD=N): the suite with N CPU-bound processes
spinning beside it, and none of them left behind however the script ends: at the end of the
run, on Ctrl-C, or killed with kill -9."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import ROOT
from processes import HANG, alive, default_sigint, wait_gone

# The suite the script runs here: one test that hands the load's pids to this test, then waits
# until it is told to finish.
PROBE = """
import os, pathlib, time

def test_probe():
    pids = os.environ["DODGESHADE_TEST_LOAD_PIDS"]
    pathlib.Path(os.environ["PROBE_PIDS"]).write_text(pids)
    release = pathlib.Path(os.environ["PROBE_RELEASE"])
    deadline = time.monotonic() + 300
    while not release.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
"""


def cpu_ticks(pid: int) -> int:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime + stime


def parent_of(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def start(tmp_path, *load, env=None):
    probe = tmp_path / "probe_test.py"
    probe.write_text(PROBE)
    environment = {k: v for k, v in os.environ.items() if k != "DODGESHADE_TEST_LOAD"}
    environment.update(PROBE_PIDS=str(tmp_path / "pids"), PROBE_RELEASE=str(tmp_path / "release"), **(env or {}))
    command = [str(ROOT / "scripts" / "dev"), "test", *load, str(probe), "-q", "-p", "no:cacheprovider"]
    return subprocess.Popen(
        command,
        cwd=ROOT,
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=default_sigint,  # a shell started with SIGINT ignored cannot trap it
    )


def spinners(process, tmp_path) -> list[int]:
    """The load's pids, once the probe has them; each a child of the script, burning CPU."""
    deadline = time.monotonic() + HANG
    while not (tmp_path / "pids").exists():
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    pids = [int(p) for p in (tmp_path / "pids").read_text().split()]
    first = {pid: cpu_ticks(pid) for pid in pids}
    assert all(parent_of(pid) == process.pid for pid in pids)
    while not all(cpu_ticks(pid) > first[pid] for pid in pids):  # spinning, however loaded the machine
        assert time.monotonic() < deadline, "the load's processes do not run"
        time.sleep(0.1)
    return pids


@pytest.mark.parametrize("how", ["the run ends", "ctrl-c", "kill -9"])
def test_the_load_spins_beside_the_suite_and_goes_with_the_script(tmp_path, how):
    # The flag in two cases, the environment variable in one.
    load = ("--load", "2") if how != "ctrl-c" else ()
    process = start(tmp_path, *load, env={"DODGESHADE_TEST_LOAD": "2"} if how == "ctrl-c" else None)
    try:
        pids = spinners(process, tmp_path)
        assert len(pids) == 2
        if how == "the run ends":
            (tmp_path / "release").touch()
            assert process.wait(timeout=HANG) == 0, process.communicate()
        elif how == "ctrl-c":  # what a terminal does: SIGINT to the whole foreground group
            os.killpg(process.pid, signal.SIGINT)
            assert process.wait(timeout=HANG) == 130, process.communicate()
        else:
            os.kill(process.pid, signal.SIGKILL)  # no trap runs: the spinners must notice by themselves
            process.wait()
            (tmp_path / "release").touch()  # let the orphaned pytest finish
        assert wait_gone(pids, timeout=60) == [], f"the load outlived scripts/dev ({how})"
    finally:
        (tmp_path / "release").touch()
        try:
            os.killpg(process.pid, signal.SIGKILL)  # whatever of the group is left
        except ProcessLookupError:
            pass
        process.wait()
    assert not any(alive(pid) for pid in pids)


def test_a_load_that_is_not_a_count_is_refused():
    done = subprocess.run(
        [str(ROOT / "scripts" / "dev"), "test", "--load", "two"], cwd=ROOT, capture_output=True, text=True, timeout=HANG
    )
    assert done.returncode == 2 and "--load takes a count of processes, not 'two'" in done.stderr
