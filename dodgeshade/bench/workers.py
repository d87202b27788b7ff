"""Throughput with 1 and 2 local workers, each setting a whole `dodgeshade render` of the
default scene (640x480, PNG frames) in a child process: frames per second, CPU use of the
whole process tree (CPU-seconds per wall-second, llvmpipe's threads included), and what
re-simulation from tick 0 costs a shard. The baseline is one worker held to one core."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time

from dodgeshade.package_data import bundled_config
from dodgeshade.runs.workers import split


def _run(frames: str, workers: int, gl_threads: int, one_core: bool) -> dict:
    with tempfile.TemporaryDirectory(prefix="dodgeshade-workers-") as out:
        args = [
            sys.executable,
            "-m",
            "dodgeshade",
            "render",
            str(bundled_config("default")),
            "--out",
            out,
            "--frames",
            frames,
            "--workers",
            str(workers),
            "--gl-threads",
            str(gl_threads),
        ]
        env = dict(os.environ, LP_NUM_THREADS=str(gl_threads))
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        done = subprocess.run(
            args,
            env=env,
            capture_output=True,
            text=True,
            preexec_fn=(lambda: os.sched_setaffinity(0, {0})) if one_core else None,
        )
        wall = time.perf_counter() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            raise RuntimeError(done.stderr[-500:])
        records = [json.loads(line) for line in open(f"{out}/metrics.jsonl")]
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    count = len(records)
    # The first frame of each shard pays for simulating from tick 0 to it.
    firsts = [shard[0] for shard in split([r["frame"] for r in records], workers)]
    by_frame = {r["frame"]: r for r in records}
    return {
        "workers": workers,
        "gl_threads": gl_threads,
        "one_core": one_core,
        "frames": count,
        "wall_s": wall,
        "fps": count / wall,
        "cpu_s": cpu,
        "busy": cpu / wall / (1 if one_core else os.cpu_count()),
        "resimulation_ms": max(by_frame[f]["sim_ms"] for f in firsts),
    }


def bench_workers(quick: bool) -> dict:
    frames = "0:120" if quick else "0:600"
    settings = [(1, 1, True), (1, 1, False), (1, 2, False), (2, 1, False), (2, 2, False)]
    repeats = 1 if quick else 3
    runs = {}
    for _ in range(repeats):
        for workers, threads, one_core in settings:
            r = _run(frames, workers, threads, one_core)
            runs.setdefault((workers, threads, one_core), []).append(r)
    rows = []
    for rs in runs.values():
        best = sorted(rs, key=lambda r: r["fps"])[len(rs) // 2]  # the median run
        rows.append({**best, "fps_min": min(r["fps"] for r in rs), "fps_max": max(r["fps"] for r in rs)})
    return {"frames": frames, "repeats": repeats, "cpus": os.cpu_count(), "rows": rows}


def workers_table(result: dict) -> list[str]:
    rows = result["rows"]
    base = next(r for r in rows if r["one_core"])
    two = max((r for r in rows if r["workers"] == 2), key=lambda r: r["fps"])
    lines = [
        f"Workers: whole renders of the default scene at 640x480 (frames {result['frames']}, PNG), median of "
        f"{result['repeats']} runs; busy = CPU-seconds per wall-second per core:",
        "",
        "| workers | llvmpipe threads each | cores | frames/s (min - max) | busy | re-simulation per shard ms |",
        "|---:|---:|---|---:|---:|---:|",
    ]
    for r in rows:
        cores = "1 (pinned)" if r["one_core"] else str(result["cpus"])
        lines.append(
            f"| {r['workers']} | {r['gl_threads']} | {cores} | {r['fps']:.1f} ({r['fps_min']:.1f} - "
            f"{r['fps_max']:.1f}) | "
            f"{r['busy']:.0%} | {r['resimulation_ms']:.0f} |"
        )
    lines += [
        "",
        f"Best 2-worker setting ({two['gl_threads']} llvmpipe thread(s) each): {two['fps']:.1f} frames/s, "
        f"{two['fps'] / (2 * base['fps']):.2f} x twice the pinned single worker's {base['fps']:.1f}; "
        f"both cores {two['busy']:.0%} busy.",
    ]
    return lines


if __name__ == "__main__":
    print(json.dumps(bench_workers("--quick" in sys.argv[1:])))
