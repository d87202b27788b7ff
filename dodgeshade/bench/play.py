"""Play frame pacing: whole `dodgeshade play` sessions of the default scene (--ticks, no keys),
each writing its pacing record (`play --pacing`), on the display in DISPLAY or, without one,
on an Xvfb started here. Per session: how late after falling due the ticks were stepped, the
intervals between frames shown, frames shown per second; quoted as the median over sessions
with the range. The tests judge the loop by the same records (no tick early, frames dropped
rather than the game held back); how smooth it is is measured here."""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from dodgeshade.bench.timing import announce
from dodgeshade.package_data import bundled_config
from dodgeshade.play.pacing import PacingLog, early_ticks, pacing_figures
from dodgeshade.play.virtual_display import virtual_display, xvfb_path

SIZES = ("640x480", "1280x960")
SESSIONS = {True: (3, 300), False: (5, 600)}  # --quick or not: sessions per size, ticks per session
HANG_S = 600


@contextlib.contextmanager
def a_display():
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
    elif xvfb_path():
        with virtual_display("1400x1100x24") as name:
            yield name
    else:
        yield None


def play_once(display: str, size: str, ticks: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="dodgeshade-pacing-") as folder:
        record = Path(folder) / "pacing.json"
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "dodgeshade",
                "play",
                str(bundled_config("default")),
                "--ticks",
                str(ticks),
                "--size",
                size,
                "--pacing",
                str(record),
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=HANG_S,
            env=dict(os.environ, DISPLAY=display),
        )
        if done.returncode != 0:
            raise RuntimeError(f"play failed: {done.stderr[-500:]}")
        log = PacingLog.from_json(record.read_text())
    figures = pacing_figures(log)
    figures["early_ticks"] = len(early_ticks(log))
    figures["platform"] = json.loads(done.stdout)["platform"]
    return figures


def bench_play(quick: bool) -> dict:
    sessions, ticks = SESSIONS[quick]
    with a_display() as display:
        if display is None:
            return {"error": "needs an X display (DISPLAY) or Xvfb (Debian: apt-get install xvfb)"}
        runs: dict[str, list[dict]] = {size: [] for size in SIZES}
        for number in range(sessions):  # interleaved
            for size in SIZES:
                announce(f"{size}, session {number + 1} of {sessions}")
                runs[size].append(play_once(display, size, ticks))
    return {"sessions": sessions, "ticks": ticks, "cases": {size: summarise(r) for size, r in runs.items()}}


def _spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def summarise(runs: list[dict]) -> dict:
    """Each figure as the median over the sessions and its range (None where a session had
    too few frames for it)."""

    def over(key, inner=None):
        values = [r[key][inner] if inner else r[key] for r in runs if r[key] is not None]
        return _spread(values) if values else None

    return {
        "platform": runs[0]["platform"],
        "tick_late_ms_median": over("tick_late_ms", "median"),
        "tick_late_ms_p90": over("tick_late_ms", "p90"),
        "frame_interval_ms_median": over("frame_interval_ms", "median"),
        "frame_interval_ms_p90": over("frame_interval_ms", "p90"),
        "frames_per_s": over("frames_per_s"),
        "dropped": [r["dropped"] for r in runs],
        "early_ticks": sum(r["early_ticks"] for r in runs),
    }


def play_table(result: dict) -> list[str]:
    if "error" in result:
        return [f"Play frame pacing: not measured, {result['error']}."]

    def cell(figure):
        return f"{figure['median']:.1f} ({figure['min']:.1f} - {figure['max']:.1f})" if figure else "-"

    lines = [
        f"Play frame pacing: `play` of the default scene, {result['ticks']} ticks a session, median over "
        f"{result['sessions']} sessions (min - max), interleaved; lateness is from a tick falling due to its step:",
        "",
        "| size | platform | tick late ms, median | p90 | frame interval ms, median | p90 | frames/s | ticks dropped | "
        "ticks early |",
        "|---|---|---:|---:|---:|---:|---:|---|---:|",
    ]
    for size, c in result["cases"].items():
        dropped = ", ".join(str(n) for n in c["dropped"])
        lines.append(
            f"| {size} | {c['platform']} | {cell(c['tick_late_ms_median'])} | {cell(c['tick_late_ms_p90'])} | "
            f"{cell(c['frame_interval_ms_median'])} | {cell(c['frame_interval_ms_p90'])} | {cell(c['frames_per_s'])} | "
            f"{dropped} | {c['early_ticks']} |"
        )
    return lines
