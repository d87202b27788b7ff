"""Speed against error for the floor's mirror (docs/reflections.md, "Study"): the mirror
texture's scale (its size over the frame's) x the floor's lookup refinements (MIRROR_STEPS) on
configs/reflections.toml, GL's frame time against its error to exact reflected rays on the
mirror's certain and uncertain pixels (as `dodgeshade error` classes them), with the Pareto
fronts.

    python -m dodgeshade.accuracy.mirror_study [--quick] [--inputs SCRIPT] [--out DIR]
    (JSON on stdout; DIR gets mirror_study.md and mirror_study.json)

GL renders in this process (osmesa). Errors: ERROR_SIZE, SAMPLES samples, the frames FRAMES
against the exact reference of the same frames. Times: GL's ms per frame at TIMING_SIZE with
SAMPLES samples over the frames TIMED, every setting's renderer and the scene without the mirror
(the floor's reflectivity 0) in turn in every round (interleaved), the median of the rounds.
"""

from __future__ import annotations

import itertools
import os
import statistics
import sys
import time
from datetime import UTC, datetime

SCALES = (0.5, 1.0, 2.0)
STEPS = (1, 3, 6)
ERROR_SIZE = (320, 240)
TARGET_SIZE = (640, 480)  # the issue's: each frame's certain pixels within MEAN_TARGET there
MEAN_TARGET = 2.0
TIMING_SIZE = (640, 480)
SAMPLES = 4
FRAMES = "0:81:40"
TIMED = "0:120:15"  # the frames timed: 8 of the golden script's 120
# the study is the mirror's: the chrome player and the glass enemy drawn with their own colour
MIRROR_ONLY = {"materials": {"chrome": {"reflectivity": 0.0}, "glass": {"transparency": 0.0}}}
SIDES = {"mirror": "c", "mirror_edge": "u"}  # the pixel classes a front is taken on, and its letter


def label(scale: float, steps: int) -> str:
    return f"scale {scale:g}, {steps} step{'s' if steps > 1 else ''}"


def measure(quick: bool, inputs: str | None = None) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform("osmesa")
    from dodgeshade.accuracy.error_maps import combine_class_comparisons, compare_to_reference
    from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
    from dodgeshade.package_data import bundled_config
    from dodgeshade.reference.render import ReferenceRenderer
    from dodgeshade.versions import package_versions

    config_path = str(bundled_config("reflections"))
    frames_arg = "40:41" if quick else FRAMES
    gl = GL("osmesa")
    grid = list(itertools.product(SCALES, STEPS))
    points = [{"scale": scale, "steps": steps} for scale, steps in grid]
    for size, key in ((ERROR_SIZE, None), (TARGET_SIZE, "at_target_size")):
        spec = SceneSpec(config_path, inputs, frames_arg, size)
        frames, resources, capacities = scene_frames(spec, "auto", "exact", overrides=MIRROR_ONLY)
        exact = [ReferenceRenderer(resources, SAMPLES).render(f) for f in frames]
        for p in points:
            renderer = gl.renderer(
                resources,
                *size,
                SAMPLES,
                capacities=capacities,
                mirror=True,
                mirror_scale=p["scale"],
                mirror_steps=p["steps"],
            )
            try:
                parts = [compare_to_reference(renderer.render(f)[0].copy(), ref) for f, ref in zip(frames, exact)]
            finally:
                renderer.delete()
            if key is None:  # the frames together, by class
                c = combine_class_comparisons(parts)
                p.update({side: c.classes[side].as_dict() for side in SIDES})
            else:  # the size: each frame's certain and uncertain means (its target is per frame)
                p[key] = {side: [c.classes[side].pixel_mean for c in parts] for side in SIDES}
        del exact

    timed = {}
    timing = SceneSpec(config_path, inputs, TIMED, TIMING_SIZE)
    floor_off = {"materials": {**MIRROR_ONLY["materials"], "floor": {"reflectivity": 0.0}}}
    for name, overrides in (("with", MIRROR_ONLY), ("without", floor_off)):
        frames_of, res, caps = scene_frames(timing, "auto", "exact", overrides=overrides)
        timed[name] = (res, caps, frames_of)
    renderers = {}
    load_before = load_average()
    try:
        res, caps, plain = timed["without"]
        renderers["without"] = (gl.renderer(res, *TIMING_SIZE, SAMPLES, capacities=caps), plain)
        gl_info = renderers["without"][0].gl_info
        res, caps, mirrored = timed["with"]
        for scale, steps in grid:
            r = gl.renderer(
                res, *TIMING_SIZE, SAMPLES, capacities=caps, mirror=True, mirror_scale=scale, mirror_steps=steps
            )
            renderers[label(scale, steps)] = (r, mirrored)
        cases = {name: (lambda r=r, fs=fs: [r.render(f) for f in fs], len(fs)) for name, (r, fs) in renderers.items()}
        wall = _interleave(cases, 2 if quick else 3)
    finally:
        for r, _ in renderers.values():
            r.delete()
    ms_without = statistics.median(wall["without"])
    for p in points:
        p["ms"] = statistics.median(wall[label(p["scale"], p["steps"])])
        p["ms_rounds"] = wall[label(p["scale"], p["steps"])]
    return {
        "when": datetime.now(UTC).isoformat(timespec="seconds"),
        "load_average": {"before": load_before, "after": load_average()},
        "gl": gl_info,
        "versions": {name: package_versions()[name] for name in ("PyOpenGL", "numpy")},
        "config": "configs/reflections.toml",
        "inputs": inputs,
        "frames": frames_arg,
        "error_size": list(ERROR_SIZE),
        "target_size": list(TARGET_SIZE),
        "timing_size": list(TIMING_SIZE),
        "samples": SAMPLES,
        "timed_frames": len(timed["with"][2]),
        "timed": TIMED,
        "rounds": len(wall["without"]),
        "ms_without_mirror": ms_without,
        "ms_without_rounds": wall["without"],
        "points": points,
    }


def _interleave(cases: dict, rounds: int) -> dict[str, list[float]]:
    """ms per frame of each case (run, frame count), one sample per round, every case in turn;
    each runs once first to warm up (its programs' first use, the textures)."""
    for run, _ in cases.values():
        run()
    wall = {name: [] for name in cases}
    for _ in range(rounds):
        for name, (run, n) in cases.items():
            started = time.perf_counter()
            run()
            wall[name].append((time.perf_counter() - started) * 1e3 / n)
    return wall


def load_average() -> list[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


def pareto(points: list[dict], side: str) -> list[dict]:
    """The points no other beats on both time and mean error (of each pixel's largest channel)
    on pixel class `side`, by time."""
    from dodgeshade.accuracy.study import time_error_front

    return time_error_front(points, lambda p: p[side]["pixel_mean"])


def choice(points: list[dict]) -> tuple[float, int]:
    """The default the study picks: the least work (the smallest texture, then the fewest steps)
    whose certain pixels meet the target in every frame at the issue's size; where none does, the
    one nearest it (the smallest worst frame)."""

    def worst(p):
        return max(p["at_target_size"]["mirror"])

    meeting = [p for p in points if worst(p) <= MEAN_TARGET]
    best = min(meeting, key=lambda p: (p["scale"], p["steps"])) if meeting else min(points, key=worst)
    return best["scale"], best["steps"]


def table(result: dict) -> list[str]:
    fronts = {side: {(p["scale"], p["steps"]) for p in pareto(result["points"], side)} for side in SIDES}
    chosen = choice(result["points"]) if all("at_target_size" in p for p in result["points"]) else None
    (ew, eh), (tw, th) = result["error_size"], result["timing_size"]
    lines = [
        "| mirror scale | steps | ms | frame rate x without | certain px | certain mean / max / % > 1 "
        "| uncertain px | uncertain mean / max | certain mean at 640 x 480, by frame | front |",
        "|---:|---:|---:|---:|---:|---|---:|---|---|---|",
    ]
    for p in result["points"]:
        c, u = p["mirror"], p["mirror_edge"]
        front = "".join(letter for side, letter in SIDES.items() if (p["scale"], p["steps"]) in fronts[side])
        at = p.get("at_target_size", {}).get("mirror")
        big = " / ".join(f"{m:.2f}" for m in at) if at else "-"
        big += " (met)" if at and max(at) <= MEAN_TARGET else ""
        front += " default" if (p["scale"], p["steps"]) == chosen else ""
        lines.append(
            f"| {p['scale']:g} | {p['steps']} | {p['ms']:.1f} | {result['ms_without_mirror'] / p['ms']:.2f} | "
            f"{c['pixels']:,} | {c['pixel_mean']:.2f} / {c['max_error']} / {100 * c['over_1']:.1f} | {u['pixels']:,} | "
            f"{u['pixel_mean']:.2f} / {u['max_error']} | {big} | {front} |"
        )
    lines += [
        "",
        f"GL ms per frame at {tw} x {th}, {result['samples']} samples (median of {result['rounds']} interleaved rounds "
        f"of {result['timed_frames']} frames, {result.get('timed', TIMED)}; {result['ms_without_mirror']:.1f} ms "
        "without the mirror), "
        f"errors against exact rays at {ew} x {eh}, {result['samples']} samples, frames {result['frames']}, in counts "
        "of each pixel's largest channel. Front: on the Pareto front of time against the certain (c) or uncertain "
        "(u) pixels' mean; default: the least work (smallest texture, then fewest steps) whose certain pixels meet "
        f"the target (mean at most {MEAN_TARGET:g} counts) in every frame at {TARGET_SIZE[0]} x {TARGET_SIZE[1]}. "
        f"Measured {result.get('when', '?')} on {result.get('gl', {}).get('renderer', '?')}, "
        f"PyOpenGL {result.get('versions', {}).get('PyOpenGL', '?')}, numpy "
        f"{result.get('versions', {}).get('numpy', '?')}, load average {_load(result)}: a shared machine, so the "
        "times are one process's interleaved rounds, for comparing the settings with each other.",
    ]
    return lines


def _load(result: dict) -> str:
    load = result.get("load_average") or {}
    return (
        " to ".join(
            ", ".join(f"{v:.1f}" for v in values) for values in (load.get("before"), load.get("after")) if values
        )
        or "?"
    )


def main(argv: list[str]) -> None:
    from dodgeshade.accuracy.study import study_main

    study_main(argv, measure, table, "mirror_study")


if __name__ == "__main__":
    main(sys.argv[1:])
