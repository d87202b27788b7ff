"""Memory: peak resident memory of a whole render of the default scene at 640x480, for a short
and a long run (it must not grow with the run), each in a fresh child process
(`python -m dodgeshade.bench.memory FRAMES` prints JSON)."""

from __future__ import annotations

import json
import resource
import sys
import tempfile


def measure(frames: int) -> dict:
    from dodgeshade.config import load_config
    from dodgeshade.package_data import bundled_config
    from dodgeshade.runs.render import render_run
    from dodgeshade.runs.spec import RenderSpec, RunOptions

    config = load_config(bundled_config("default"), overrides={"game": {"ticks": 2 * frames, "lives": 99}})
    with tempfile.TemporaryDirectory(prefix="dodgeshade-memory-") as out:
        summary = render_run(RenderSpec.load(config), RunOptions(out=out, force=True))
    return {"frames": summary.frames, "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def bench_memory(quick: bool) -> dict:
    from dodgeshade.bench.timing import run_child

    return {
        "runs": [
            {"frames": n, **run_child("dodgeshade.bench.memory", str(n))}
            for n in ((100, 300) if quick else (100, 2000))
        ]
    }


def memory_table(result: dict) -> list[str]:
    from dodgeshade.render.framebuffer import framebuffer_bytes

    lines = [
        "Peak resident memory of a whole render (default scene, 640x480, PNG frames), each in a fresh process:",
        "",
        "| frames | peak RSS MiB |",
        "|---:|---:|",
    ]
    for run in result["runs"]:
        lines.append(
            f"| {run['frames']} | {run['peak_rss_mib']:.0f} |"
            if "error" not in run
            else f"| {run['frames']} | failed |"
        )
    lines += [
        "",
        f"Frame-buffer memory estimate (the one that refuses absurd sizes): 640x480 at 4 samples "
        f"{framebuffer_bytes(640, 480, 4) / 2**20:.1f} MiB, 1280x720 {framebuffer_bytes(1280, 720, 4) / 2**20:.1f} "
        f"MiB; "
        "a size needing more than 1 GiB is refused.",
    ]
    return lines


if __name__ == "__main__":
    print(json.dumps(measure(int(sys.argv[1]))))
