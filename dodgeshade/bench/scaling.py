"""How cost grows: sweeps of enemies, wall cells and resolution, ours against the raw-GL
lower bound in the same process, with straight-line fits (ms per object, ms per megapixel),
so a user can predict a run. Run as `python -m dodgeshade.bench.scaling [--quick]` (JSON)."""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np


def _frames(config, resources, width, height, count):
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.inputs.autopilot import Autopilot
    from dodgeshade.sim.game import Game

    builder = FrameBuilder(config, resources, width, height)
    game = Game(config)
    pilot = Autopilot(game.params, game.seed)
    frames = []
    for index in range(count):
        for _ in range(6):
            game.step(*pilot.keys(game.state))
        frames.append(builder.describe(game.state, index))
    return frames


def _time(renderers, frames, rounds):
    samples = {name: [] for name in renderers}
    for run in renderers.values():
        run(frames[0])
    for _ in range(rounds):
        for name, run in renderers.items():
            started = time.perf_counter()
            for frame in frames:
                run(frame)
            samples[name].append((time.perf_counter() - started) * 1e3 / len(frames))
    return {name: statistics.median(s) for name, s in samples.items()}


def _point(config, width, height, frame_count, rounds, platform):
    from dodgeshade.bench.culling import naive_resources
    from dodgeshade.bench.raw_gl import RawGLRenderer
    from dodgeshade.frame.scene import instance_capacities, load_resources
    from dodgeshade.render.pipeline import open_pipeline

    resources = load_resources(config)
    capacities = instance_capacities(config, resources)
    methods = {"phong", "normalmap", "unlit"}
    samples = config.render.samples
    ours = open_pipeline(config, (width, height), platform=platform, resources=resources, flat_possible=False).renderer
    naive = naive_resources(config, resources)
    raw = RawGLRenderer(
        naive, width, height, samples=samples, platform=platform, methods=methods, capacities=capacities
    )
    # today's naive path in our renderer: the whole meshes, no culling
    unculled = open_pipeline(
        config, (width, height), platform=platform, resources=naive, flat_possible=False, culling=False
    ).renderer
    frames = _frames(config, resources, width, height, frame_count)
    result = _time(
        {"ours": ours.render, "ours, no culling": unculled.render, "raw": raw.render},
        frames,
        rounds,
    )
    ours.delete()
    unculled.delete()
    return result


def fit(xs, ys) -> tuple[float, float]:
    """Least-squares slope and intercept."""
    slope, intercept = np.polyfit(np.asarray(xs, float), np.asarray(ys, float), 1)
    return float(slope), float(intercept)


def measure(quick: bool, platform: str = "osmesa") -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform(platform)
    from dodgeshade.bench.scenes import enemies_scene, walls_scene
    from dodgeshade.config import load_config
    from dodgeshade.package_data import bundled_config

    frames, rounds = (4, 2) if quick else (10, 3)
    size = (320, 240) if quick else (640, 480)
    sweeps = {"enemies": [], "walls": [], "walls, follow camera": [], "resolution": []}
    for n in (1, 50, 200) if quick else (1, 25, 50, 100, 200):
        sweeps["enemies"].append({"x": n, **_point(enemies_scene(n), *size, frames, rounds, platform)})
    for n in (10, 500, 2000) if quick else (10, 250, 500, 1000, 2000):
        config, walls = walls_scene(n)
        sweeps["walls"].append({"x": walls, **_point(config, *size, frames, rounds, platform)})
        config, walls = walls_scene(n, camera="follow")
        sweeps["walls, follow camera"].append({"x": walls, **_point(config, *size, frames, rounds, platform)})
    default = load_config(bundled_config("default"))
    for w, h in ((320, 240), (640, 480), (1280, 720)):
        sweeps["resolution"].append(
            {"x": w * h / 1e6, "size": f"{w}x{h}", **_point(default, w, h, frames, rounds, platform)}
        )
    fits = {}
    for name, points in sweeps.items():
        xs = [p["x"] for p in points]
        fits[name] = {
            who: dict(zip(("slope_ms", "intercept_ms"), fit(xs, [p[who] for p in points])))
            for who in ("ours", "ours, no culling", "raw")
        }
    return {
        "platform": platform,
        "size": list(size),
        "frames": frames,
        "rounds": rounds,
        "sweeps": sweeps,
        "fits": fits,
    }


def bench_scaling(quick: bool) -> dict:
    from dodgeshade.bench.timing import run_child

    result = run_child("dodgeshade.bench.scaling", *(["--quick"] if quick else []))
    if "error" in result:
        raise RuntimeError(f"the scaling benchmark failed: {result['error']}")
    return result


def scaling_table(result: dict) -> list[str]:
    f = result["fits"]
    size = "x".join(map(str, result["size"]))
    unit = {
        "enemies": "per enemy",
        "walls": "per wall cell",
        "walls, follow camera": "per wall cell",
        "resolution": "per megapixel",
    }
    lines = [
        f"How cost grows ({result['platform']}, render ms per frame: ours (culled), ours without culling",
        f"(today's naive path) and the naive raw-GL bound, in the same process; enemies and walls at {size} from",
        "the top camera, every object in view, and walls from the follow camera, which sees a part of the room;",
        "resolution on the default scene):",
        "",
        "| sweep | points (x: ours / no culling / raw ms) | ours ms per unit | no culling | raw | ours / raw "
        "| ours at 0 |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for name, points in result["sweeps"].items():
        shown = ", ".join(
            f"{p.get('size', p['x'])}: {p['ours']:.1f} / {p.get('ours, no culling', float('nan')):.1f} / {p['raw']:.1f}"
            for p in points
        )
        o, r = f[name]["ours"], f[name]["raw"]
        n = f[name].get("ours, no culling", {"slope_ms": float("nan")})
        ratio = o["slope_ms"] / r["slope_ms"] if r["slope_ms"] > 0 else float("nan")
        lines.append(
            f"| {name} ({unit[name]}) | {shown} | {o['slope_ms']:.4f} | {n['slope_ms']:.4f} | {r['slope_ms']:.4f} "
            f"| {ratio:.2f} | {o['intercept_ms']:.1f} |"
        )
    return lines


if __name__ == "__main__":
    print(json.dumps(measure("--quick" in sys.argv[1:])))
