"""The cost of reflections (docs/reflections.md): configs/reflections.toml at 640 x 480 with 4
samples (the floor's mirror, the chrome player's and the glass enemy's cube maps) against the same
scene without reflections (the floor's reflectivity, the chrome's and the glass's keys 0: no
mirror pass, no cube maps), the same autopilot frames, rounds interleaved, in a child process per
GL platform (`python -m dodgeshade.bench.reflections PLATFORM [--quick]`, which prints JSON)."""

from __future__ import annotations

import json
import statistics
import sys

SIZE = (640, 480)
SAMPLES = 4
MIRROR_TARGET = 0.5  # frame rate with reflections / without (issue 29)
WITH, WITHOUT = "reflections", "no reflections"
# the bundled config's reflections turned off: the floor's mirror, the chrome and the glass
NO_REFLECTIONS = {
    "materials": {"floor": {"reflectivity": 0.0}, "chrome": {"reflectivity": 0.0}, "glass": {"transparency": 0.0}}
}


def measure(platform: str, quick: bool) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform(platform)
    from dodgeshade.bench.render import _interleave
    from dodgeshade.bench.scenes import autopilot_frames
    from dodgeshade.config import load_config
    from dodgeshade.frame.scene import load_resources
    from dodgeshade.package_data import bundled_config
    from dodgeshade.render.pipeline import open_pipeline
    from dodgeshade.versions import package_versions

    count = 8 if quick else 20
    rounds = 3 if quick else 5
    configs = {
        WITH: load_config(bundled_config("reflections")),
        WITHOUT: load_config(bundled_config("reflections"), overrides=NO_REFLECTIONS),
    }
    pipelines, frames = {}, {}
    for name, config in configs.items():
        resources = load_resources(config)  # each its own: the materials (the floor's F0) come with them
        pipelines[name] = open_pipeline(config, SIZE, platform=platform, samples=SAMPLES, resources=resources)
        frames[name] = autopilot_frames(config, resources, "auto", count, SIZE)
    mirrored = {name: sum(f.mirror is not None for f in frames[name]) for name in configs}
    curved = {name: sum(bool(f.curved) for f in frames[name]) for name in configs}
    plain = pipelines[WITHOUT].renderer
    if mirrored[WITHOUT] or curved[WITHOUT] or plain.mirror is not None or plain.cubes is not None:
        raise RuntimeError("the scene without reflections has a mirror or cube maps")

    def render(name):
        for frame in frames[name]:
            pipelines[name].renderer.render(frame)

    cases = {name: (lambda name=name: render(name), count) for name in configs}
    wall, cpu = _interleave(cases, rounds)
    gl_info = pipelines[WITH].renderer.gl_info
    for pipeline in pipelines.values():
        pipeline.renderer.delete()
    return {
        "platform": platform,
        "gl": gl_info,
        "versions": {name: package_versions()[name] for name in ("PyOpenGL", "numpy")},
        "size": list(SIZE),
        "samples": SAMPLES,
        "frames_per_round": count,
        "frames_with_mirror": mirrored[WITH],
        "frames_with_curved": curved[WITH],
        "rounds": rounds,
        "ms_per_frame": wall,
        "cpu_ms_per_frame": cpu,
    }


def bench_reflections(quick: bool) -> dict:
    from dodgeshade.bench.timing import run_child

    args = ["--quick"] if quick else []
    return {p: run_child("dodgeshade.bench.reflections", p, *args) for p in ("osmesa", "egl")}


def frame_rate_ratio(result: dict) -> float:
    """Frame rate with reflections / without: the median rounds' ms, without / with."""
    ms = result["ms_per_frame"]
    return statistics.median(ms[WITHOUT]) / statistics.median(ms[WITH])


def reflections_table(results: dict) -> list[str]:
    lines = [
        "Reflections, configs/reflections.toml at 640x480, 4 samples (the floor's mirror, the chrome and the glass), "
        "against the same scene without them (render ms per frame: median of interleaved rounds; target: frame rate "
        f"with reflections at least {MIRROR_TARGET}x of without):",
        "",
        "| platform | without ms | with reflections ms | frame rate with / without | CPU ms without | CPU ms with "
        "| frames with a mirror |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for platform, r in results.items():
        if "error" in r:
            lines.append(f"| {platform} | failed: {r['error'][:120]} | | | | | |")
            continue
        ms, cpu = r["ms_per_frame"], r["cpu_ms_per_frame"]
        lines.append(
            f"| {platform} | {statistics.median(ms[WITHOUT]):.1f} | {statistics.median(ms[WITH]):.1f} | "
            f"{frame_rate_ratio(r):.2f}x | {statistics.median(cpu[WITHOUT]):.1f} | {statistics.median(cpu[WITH]):.1f} "
            f"| {r['frames_with_mirror']} of {r['frames_per_round']} |"
        )
    return lines


def target_rows(results: dict) -> list[tuple[str, str, bool]]:
    """(target, measured, met) per platform, for the bench's targets table."""
    rows = []
    for platform, r in results.items():
        if "error" in r:
            continue
        ratio = frame_rate_ratio(r)
        rows.append(
            (
                f"{platform}: frame rate with reflections at least {MIRROR_TARGET}x of without (reflections, 640x480, "
                f"{SAMPLES} samples)",
                f"{ratio:.2f}x",
                ratio >= MIRROR_TARGET,
            )
        )
    return rows


if __name__ == "__main__":
    print(json.dumps(measure(sys.argv[1], "--quick" in sys.argv[2:])))
