"""Render speed: our pipeline per shading method (render alone, and end to end with PNG
writing), against stock pyrender drawing the same scene, on each GL platform.

PyOpenGL fixes its platform once per process, so each platform is measured in a child
process (`python -m dodgeshade.bench.render PLATFORM [--quick]`, which prints JSON); within
it, every case is timed in turn, round after round, so machine noise hits all alike.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time

METHODS = ("auto", "phong", "normalmap", "flat")
SIZE = (640, 480)


def _frames(config, resources, shading, count):
    from dodgeshade.describe import FrameBuilder
    from dodgeshade.inputs.autopilot import Autopilot
    from dodgeshade.sim.game import Game

    builder = FrameBuilder(config, resources, *SIZE, shading)
    game = Game(config)
    pilot = Autopilot(game.params, game.seed)
    frames = []
    for index in range(count):
        for _ in range(config["game"]["ticks_per_frame"] * 4):
            game.step(*pilot.keys(game.state))
        frames.append(builder.describe(game.state, index))
    return frames


def measure(platform: str, quick: bool) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform(platform)
    from dodgeshade.bench.stock_pyrender import StockPyrenderScene
    from dodgeshade.config import load_config
    from dodgeshade.render.encode import FrameWriter
    from dodgeshade.render.gl_renderer import GLRenderer
    from dodgeshade.render.output import frame_name
    from dodgeshade.render.run import instance_capacities
    from dodgeshade.resources import bundled_config
    from dodgeshade.scene import load_resources

    config = load_config(bundled_config("default"))
    resources = load_resources(config)
    count = 8 if quick else 20
    rounds = 2 if quick else 5
    stock_count = 2 if (quick or platform == "osmesa") else 5
    frames = {m: _frames(config, resources, m, count) for m in METHODS}
    capacities = instance_capacities(config, resources)
    ours = GLRenderer(resources, *SIZE, samples=config["render"]["samples"], platform=platform,
                      methods={"phong", "normalmap", "flat", "unlit"}, capacities=capacities)  # fmt: skip
    stock = StockPyrenderScene(config, resources, frames["auto"][0], capacities)
    folder = tempfile.TemporaryDirectory(prefix="dodgeshade-bench-")

    def write(index, png):
        with open(f"{folder.name}/{frame_name(index)}", "wb") as handle:
            handle.write(png)

    def render_only(method):
        for frame in frames[method]:
            ours.render(frame)

    def end_to_end(method):
        writer = FrameWriter(write, lambda context, ms: None, level=1)
        for frame in frames[method]:
            color, _, _ = ours.render(frame)
            writer.submit(frame.index, color.copy(), None)
        writer.close()

    def stock_render():
        for frame in frames["auto"][:stock_count]:
            stock.render(frame)

    cases = {}
    for m in METHODS:
        cases[f"render {m}"] = (lambda m=m: render_only(m), count)
        cases[f"end to end {m}"] = (lambda m=m: end_to_end(m), count)
    cases["stock pyrender"] = (stock_render, stock_count)
    for run, _ in cases.values():  # warm up: first uploads, caches, page faults
        run()
    samples = {name: [] for name in cases}
    for _ in range(rounds):
        for name, (run, n) in cases.items():
            started = time.perf_counter()
            run()
            samples[name].append((time.perf_counter() - started) * 1e3 / n)
    ours.delete()
    stock.delete()  # last: pyrender's EGL teardown terminates the display every context shares
    folder.cleanup()
    return {"platform": platform, "gl": ours.gl_info, "size": list(SIZE), "samples": config["render"]["samples"],
            "frames_per_round": count, "rounds": rounds, "ms_per_frame": samples}  # fmt: skip


def bench_render(quick: bool) -> dict:
    results = {}
    for platform in ("osmesa", "egl"):
        args = [sys.executable, "-m", "dodgeshade.bench.render", platform] + (["--quick"] if quick else [])
        done = subprocess.run(args, capture_output=True, text=True, timeout=1800)
        if done.returncode != 0:
            results[platform] = {"error": done.stderr.strip()[-500:]}
            continue
        results[platform] = json.loads(done.stdout.strip().splitlines()[-1])
    return results


def render_table(results: dict) -> list[str]:
    import statistics

    lines = [
        "Render speed, default scene at 640x480 (ms per frame, median of rounds, min - max; end to end includes PNG",
        "writing at level 1, overlapped; stock pyrender draws the same scene with its own shaders, one node per object):",
        "",
        "| platform | method | render ms | end to end ms | end-to-end frames/s | stock pyrender ms | stock / ours |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for platform, r in results.items():
        if "error" in r:
            lines.append(f"| {platform} | (failed: {r['error'][:80]}) | | | | | |")
            continue
        ms = r["ms_per_frame"]
        med = {k: statistics.median(v) for k, v in ms.items()}
        span = {k: f"{min(v):.1f} - {max(v):.1f}" for k, v in ms.items()}
        stock = med["stock pyrender"]
        for m in METHODS:
            render, e2e = med[f"render {m}"], med[f"end to end {m}"]
            lines.append(
                f"| {platform} | {m} | {render:.1f} ({span[f'render {m}']}) | {e2e:.1f} ({span[f'end to end {m}']}) | "
                f"{1000 / e2e:.1f} | {stock:.0f} ({span['stock pyrender']}) | {stock / render:.1f}x |"
            )
    return lines


if __name__ == "__main__":
    print(json.dumps(measure(sys.argv[1], "--quick" in sys.argv[2:])))
