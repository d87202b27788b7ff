"""Ctrl-C latency: how long `dodgeshade render` of the default scene takes, after SIGINT (sent
to its process group, as a terminal does), to say it was interrupted and to exit with status
130; and how many frames it wrote after the signal (those already handed to the frame
writer). The tests check what happens on Ctrl-C (tests/test_distributed.py); how fast is
measured here. The gap between the message and the exit is the interpreter's own shutdown,
which every command pays."""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from dodgeshade.bench.timing import announce
from dodgeshade.package_data import bundled_config

CASES = {  # name -> extra render arguments
    "serial, 160x120": ("--size", "160x120"),
    "serial, 640x480": ("--size", "640x480"),
    "2 workers, 640x480": ("--size", "640x480", "--workers", "2"),
}
FRAMES_BEFORE = 10  # frames in place before the signal is sent
ROUNDS = {True: 3, False: 7}  # --quick or not
HANG_S = 600.0


def _frames(out: Path) -> int:
    folder = out / "frames"
    return len([p for p in folder.iterdir() if not p.name.startswith(".")]) if folder.is_dir() else 0


def _first_line_time(stream, said: list[float]) -> None:
    """When the first line (the 'interrupted' message) arrives; the rest is read to the end."""
    for _ in stream:
        if not said:
            said.append(time.perf_counter())


def interrupt_once(extra: tuple[str, ...]) -> dict:
    """One render, interrupted once FRAMES_BEFORE frames are in place."""
    with tempfile.TemporaryDirectory(prefix="dodgeshade-interrupt-") as folder:
        out = Path(folder) / "out"
        command = [sys.executable, "-m", "dodgeshade", "render", str(bundled_config("default")), "--out", str(out)]
        process = subprocess.Popen(
            [*command, "--quiet", *extra],  # all 900 frames: far more than are drawn before the signal
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            # SIGINT's default action, as from a terminal, even if the bench runs with it ignored
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        try:
            deadline = time.monotonic() + HANG_S
            while _frames(out) < FRAMES_BEFORE:
                if process.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"the render ended or hung before the signal: {process.stderr.read()[-500:]}")
                time.sleep(0.005)
            before = _frames(out)
            said: list[float] = []
            reader = threading.Thread(target=_first_line_time, args=(process.stderr, said), daemon=True)
            sent = time.perf_counter()
            reader.start()
            os.killpg(process.pid, signal.SIGINT)
            code = process.wait(timeout=HANG_S)
            latency = time.perf_counter() - sent
            reader.join(HANG_S)
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
        manifest = json.loads((out / "manifest.json").read_text())
        return {
            "latency_s": latency,
            "message_s": said[0] - sent if said else None,
            "exit": code,
            "frames_after_signal": _frames(out) - before,
            "interrupted": manifest.get("interrupted") is True,
        }


def bench_interrupt(quick: bool) -> dict:
    rounds = ROUNDS[quick]
    runs: dict[str, list[dict]] = {name: [] for name in CASES}
    for round_ in range(rounds):  # interleaved, so that the machine's noise hits every case alike
        for name, extra in CASES.items():
            announce(f"{name}, round {round_ + 1} of {rounds}")
            runs[name].append(interrupt_once(extra))
    return {"rounds": rounds, "frames_before": FRAMES_BEFORE, "cases": {n: summarise(r) for n, r in runs.items()}}


def summarise(runs: list[dict]) -> dict:
    ms = [1e3 * r["latency_s"] for r in runs]
    message = [1e3 * r["message_s"] for r in runs if r["message_s"] is not None]
    after = [r["frames_after_signal"] for r in runs]
    return {
        "latency_ms": ms,
        "median_ms": statistics.median(ms),
        "min_ms": min(ms),
        "max_ms": max(ms),
        "message_ms": message,
        "message_median_ms": statistics.median(message) if message else None,
        "message_min_ms": min(message) if message else None,
        "message_max_ms": max(message) if message else None,
        "frames_after_signal": after,
        "every_exit_130": all(r["exit"] == 130 for r in runs),
        "every_manifest_interrupted": all(r["interrupted"] for r in runs),
    }


def interrupt_table(result: dict) -> list[str]:
    lines = [
        f"Ctrl-C latency: `render` of the default scene, SIGINT to its process group once "
        f"{result['frames_before']} frames are in place, until it exits; median of {result['rounds']} rounds, "
        "interleaved:",
        "",
        "| case | ms to the message (median) | min - max | ms to exit (median) | min - max | "
        "frames written after the signal | exit 130, manifest interrupted |",
        "|---|---:|---:|---:|---:|---|---|",
    ]
    for name, c in result["cases"].items():
        clean = "yes" if c["every_exit_130"] and c["every_manifest_interrupted"] else "NO"
        after = ", ".join(str(n) for n in c["frames_after_signal"])
        said = (
            f"{c['message_median_ms']:.0f} | {c['message_min_ms']:.0f} - {c['message_max_ms']:.0f}"
            if c["message_median_ms"] is not None
            else "- | -"
        )
        lines.append(
            f"| {name} | {said} | {c['median_ms']:.0f} | {c['min_ms']:.0f} - {c['max_ms']:.0f} | {after} | {clean} |"
        )
    return lines
