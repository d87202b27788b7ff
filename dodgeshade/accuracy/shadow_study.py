"""Speed against error for shadow maps (docs/shadows.md, "Study"): map_size x filter x bias on
the default scene, GL's frame time against its error to exact shadows (the float64 reference's
shadow rays), interior, shadow-edge and silhouette pixels apart, with the Pareto front.

    python -m dodgeshade.accuracy.shadow_study [--quick] [--inputs SCRIPT] [--out DIR]
    (JSON on stdout; DIR gets shadow_study.md and shadow_study.json)

GL renders in this process (osmesa). Errors are measured at 160 x 120 with 1 sample against the
exact reference of the same frames (pixel classes from the exact image: its silhouettes, its
shadow-edge pixels, the rest interior); times are GL's median ms per frame at the config's
render size and samples (640 x 480, 4 by default), the frames without shadows timed in the same
loop for the ratio.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

from dodgeshade.accuracy.error_maps import combine_shadow_comparisons, compare_shadows

MAP_SIZES = (256, 512, (512, 256), 1024, 2048)  # one size for every map, or (the sun's, a cube face's)
FILTERS = (("none", 1), ("pcf", 3), ("pcf", 5))
BIASES = ((0.005, 1.0), (0.02, 1.5), (0.02, 3.0))
QUICK = {
    "map_sizes": (512, (512, 256), 1024),
    "filters": (("none", 1), ("pcf", 3)),
    "biases": ((0.02, 1.5), (0.02, 3.0)),
}
FRAMES = "0:120:40"  # the follow camera at 0 and 40, party mode (the wobble) at 80
ERROR_SIZE = (160, 120)


def _setting(map_size, filter_kernel, bias) -> dict:
    (filter_name, kernel), (constant, slope) = filter_kernel, bias
    sun, faces = map_size if isinstance(map_size, tuple) else (map_size, map_size)
    return {
        "enabled": True,
        "map_size": sun,
        "point_map_size": faces,
        "filter": filter_name,
        "pcf_kernel": kernel,
        "bias_constant": constant,
        "bias_slope": slope,
    }


def label(s: dict) -> str:
    f = "none" if s["filter"] == "none" else f"pcf {s['pcf_kernel']}"
    size = (
        s["map_size"]
        if s.get("point_map_size", s["map_size"]) == s["map_size"]
        else f"{s['map_size']}/{s['point_map_size']}"
    )
    return f"{size}, {f}, bias {s['bias_constant']:g} + {s['bias_slope']:g} texels"


def _time(renderer, frames, repeats) -> float:
    renderer.render(frames[0])  # warm: the maps' textures, the programs' first use
    spent = []
    for _ in range(repeats):
        for frame in frames:
            started = time.perf_counter()
            renderer.render(frame)
            spent.append((time.perf_counter() - started) * 1e3)
    return statistics.median(spent)


def measure(quick: bool, config_path: str | None = None, inputs: str | None = None) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform("osmesa")
    from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
    from dodgeshade.config import load_config
    from dodgeshade.package_data import bundled_config
    from dodgeshade.reference.render import ReferenceRenderer

    config_path = config_path or str(bundled_config("default"))
    render = load_config(config_path).render
    full = (render.width, render.height)
    small, large = SceneSpec(config_path, inputs, FRAMES, ERROR_SIZE), SceneSpec(config_path, inputs, FRAMES, full)
    grid = QUICK if quick else {"map_sizes": MAP_SIZES, "filters": FILTERS, "biases": BIASES}
    repeats = 3 if quick else 5
    gl = GL("osmesa")

    base = _setting(1024, ("pcf", 3), (0.02, 1.5))
    frames, resources, capacities = scene_frames(small, "auto", "exact", overrides={"shadows": base})
    exact = [ReferenceRenderer(resources, 1, shadows="exact").render(f) for f in frames]
    kernels = sorted({k for _, k in grid["filters"]})
    error_gl = gl.renderer(resources, *ERROR_SIZE, 1, "classic", capacities, kernels)
    timing_frames, timing_resources, timing_capacities = scene_frames(large, "auto", "exact")
    timing_gl = gl.renderer(timing_resources, *full, render.samples, "classic", timing_capacities, kernels)
    plain = [replace(f, shadows=None) for f in timing_frames]
    points, baseline = [], []
    try:
        for map_size in grid["map_sizes"]:
            for filter_kernel in grid["filters"]:
                for bias in grid["biases"]:
                    setting = _setting(map_size, filter_kernel, bias)
                    shadowed, _, _ = scene_frames(small, "auto", "exact", overrides={"shadows": setting})
                    parts = [
                        compare_shadows(error_gl.render(f)[0].copy(), ref.color, ref.edges, ref.shadow_edges)
                        for f, ref in zip(shadowed, exact)
                    ]
                    timed, _, _ = scene_frames(large, "auto", "exact", overrides={"shadows": setting})
                    baseline.append(_time(timing_gl, plain, repeats))
                    ms = _time(timing_gl, timed, repeats)
                    c = combine_shadow_comparisons(parts)
                    points.append({"setting": setting, "ms": ms, "ms_without": baseline[-1], **c.as_dict()})
    finally:
        error_gl.delete()
        timing_gl.delete()
    return {
        "error_size": list(ERROR_SIZE),
        "timing_size": list(full),
        "samples": render.samples,
        "frames": FRAMES,
        "repeats": repeats,
        "ms_without_shadows": statistics.median(baseline),
        "points": points,
    }


def pareto(points: list[dict], side: str) -> list[dict]:
    """The points no other beats on both time and mean error of pixel class `side`, by time."""
    front, best = [], float("inf")
    for p in sorted(points, key=lambda p: (p["ms"], p[side]["mean_error"])):
        if p[side]["mean_error"] < best:
            front.append(p)
            best = p[side]["mean_error"]
    return front


def table(result: dict) -> list[str]:
    fronts = {side: {id(p) for p in pareto(result["points"], side)} for side in ("interior", "shadow_edge")}
    w, h = result["timing_size"]
    lines = [
        f"GL ms per frame at {w}x{h}, {result['samples']} samples (median of {result['repeats']} x 3 frames; "
        f"{result['ms_without_shadows']:.1f} ms without shadows), against exact shadows at "
        f"{result['error_size'][0]}x{result['error_size'][1]}: mean error / max / % over 1 count per pixel class. "
        "Front: on the Pareto front of time against interior (i) or shadow-edge (e) mean error.",
        "",
        "| map, filter, bias | ms | x without | interior mean / max / % > 1 | shadow-edge mean / max / % > 1 "
        "| silhouette mean / max | front |",
        "|---|---:|---:|---|---|---|---|",
    ]
    for p in result["points"]:
        i, e, s = p["interior"], p["shadow_edge"], p["silhouette"]
        front = ("i" if id(p) in fronts["interior"] else "") + ("e" if id(p) in fronts["shadow_edge"] else "")
        lines.append(
            f"| {label(p['setting'])} | {p['ms']:.1f} | {p['ms_without'] / p['ms']:.2f} | "
            f"{i['mean_error']:.3f} / {i['max_error']} / {100 * i['over_1']:.2f} | "
            f"{e['mean_error']:.2f} / {e['max_error']} / {100 * e['over_1']:.1f} | "
            f"{s['mean_error']:.2f} / {s['max_error']} | {front} |"
        )
    return lines


def main(argv: list[str]) -> None:
    quick = "--quick" in argv
    inputs = argv[argv.index("--inputs") + 1] if "--inputs" in argv else None
    result = measure(quick, inputs=inputs)
    if "--out" in argv:
        from dodgeshade.outputs.atomic import write_text_atomic

        out = Path(argv[argv.index("--out") + 1])
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / "shadow_study.json", json.dumps(result, indent=2) + "\n")
        write_text_atomic(out / "shadow_study.md", "\n".join(table(result)) + "\n")
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
