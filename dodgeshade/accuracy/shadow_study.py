"""Speed against error for shadows (docs/shadows.md, "Study"): map_size x filter x bias x
wall_shadows (the walls walked through their grid, or in the maps) on the default scene, GL's
frame time against its error to exact shadows (the float64 reference's shadow rays), interior,
shadow-edge and silhouette pixels apart, and the pixels within NEAR px of a shadow edge (issue
28's target) at two sizes, with the Pareto fronts; and the maps alone on a sphere over a plane.

    python -m dodgeshade.accuracy.shadow_study [--quick] [--inputs SCRIPT] [--out DIR]
    (JSON on stdout; DIR gets shadow_study.md and shadow_study.json)

GL renders in this process (osmesa). Errors are measured with 1 sample against the exact
reference of the same frames: the classes at 160 x 120 (from the exact image: its silhouettes,
its shadow-edge pixels, the rest interior), the near-edge pixels (within NEAR px of the exact
shadow-edge pixels, silhouettes apart) at 160 x 120 and 640 x 480; times are GL's median ms per
frame at the config's render size and samples (640 x 480, 4 by default), the frames without
shadows timed in the same loop for the ratio.
"""

from __future__ import annotations

import itertools
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from dodgeshade.accuracy.error_maps import beyond, combine_shadow_comparisons, compare_shadows, error_map

# one size for every map, or (the sun's, a cube face's)
MAP_SIZES = (256, (512, 128), 512, (1024, 256), 1024, (2048, 512), 2048)
FILTERS = (("none", 1), ("pcf", 3), ("pcf", 5))
BIASES = ((0.005, 1.0), (0.02, 1.5), (0.02, 3.0))
WALLS = ("grid", "maps")
QUICK = {
    "map_sizes": ((512, 128), (1024, 256), (2048, 512)),
    "filters": (("none", 1), ("pcf", 3)),
    "biases": ((0.02, 3.0),),
    "walls": WALLS,
}
FRAMES = "0:120:40"  # the follow camera at 0 and 40, party mode (the wobble) at 80
ERROR_SIZE = (160, 120)
NEAR_SIZES = ((160, 120), (640, 480))  # the near-edge error's (issue 28's target at both)
NEAR = 2  # pixels: "within 2 px of a shadow edge"


def _setting(map_size, filter_kernel, bias, walls="grid") -> dict:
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
        "wall_shadows": walls,
    }


def label(s: dict) -> str:
    f = "none" if s["filter"] == "none" else f"pcf {s['pcf_kernel']}"
    size = (
        s["map_size"]
        if s.get("point_map_size", s["map_size"]) == s["map_size"]
        else f"{s['map_size']}/{s['point_map_size']}"
    )
    walls = f", walls {s['wall_shadows']}" if "wall_shadows" in s else ""
    return f"{size}, {f}, bias {s['bias_constant']:g} + {s['bias_slope']:g} texels{walls}"


def near_edge(images, exacts) -> dict:
    """Mean error, max and share over 1 count of the pixels within NEAR px of an exact shadow
    edge (the reference's shadow-edge pixels that are not ties, grown by NEAR), silhouettes
    apart, over frames; the pixels whose exact answer is itself a tie (ReferenceImage.ties: rays
    along their receiver's surface) apart too, as their own class: their count and error."""
    errors, tied = [], []
    for image, exact in zip(images, exacts):
        error = error_map(image, exact.color)
        ties = exact.ties & ~exact.edges
        near = ~beyond(exact.shadow_edges & ~exact.ties, NEAR) & ~exact.edges & ~ties
        errors.append(error[near].ravel())
        tied.append(error[ties].ravel())
    return {
        **_error_stats(np.concatenate(errors) if errors else np.zeros(0)),
        "ties": _error_stats(np.concatenate(tied) if tied else np.zeros(0)),
    }


def _error_stats(e: np.ndarray) -> dict:
    if e.size == 0:
        return {"pixels": 0, "mean_error": 0.0, "max_error": 0, "over_1": 0.0}
    return {
        "pixels": int(e.size),
        "mean_error": float(e.mean()),
        "max_error": int(e.max()),
        "over_1": float((e > 1).mean()),
    }


def meets_target(near: dict) -> bool:
    """Issue 28's target near shadow edges: mean at most 0.3 counts, at most 1% over 1."""
    return near["mean_error"] <= 0.3 and near["over_1"] <= 0.01


def sphere_over_plane(width: int, height: int, settings):
    """A sphere over a plane under the sun and a point light, the maps fitted to the sphere as
    the frame builder fits them to its casters (no walls: the maps alone)."""
    from dodgeshade.accuracy import scenes as s
    from dodgeshade.frame.description import DirectionalLight, PointLight

    sphere = s.uv_sphere("sphere", 32, 20)
    floor = s.quad("floor", (0.0, 0.0, 0.0), (0, 1, 0), size=4.0)
    model = s.translate(0.0, 0.7, 0.0) @ np.diag([0.4, 0.4, 0.4, 1.0])
    draws = [
        s.draw("floor", "phong", None, s.material()),
        s.draw("sphere", "phong", model, s.material(diffuse=(0.3, 0.5, 0.8))),
    ]
    sun = DirectionalLight(s.unit((0.5, 1.0, 0.4)), (0.7, 0.7, 0.7))
    lamp = PointLight((-0.6, 1.8, 0.3), (0.6, 0.5, 0.4), (1.0, 0.1, 0.05))
    f = s.frame(
        draws,
        width=width,
        height=height,
        eye=(0.0, 2.6, 2.8),
        target=(0.0, 0.3, 0.0),
        directional=sun,
        points=(lamp, s.OFF),
    )
    resources = s.resources({"floor": floor, "sphere": sphere}, {})
    frame = s.with_shadows(f, (-2, 0, -2), (2, 1.2, 2), settings, casters={"sphere"}, resources=resources, fitted=True)
    return frame, resources


def sphere_study(gl, grid) -> list[dict]:
    """The maps alone (map size x filter, the default bias) on the sphere over a plane: the
    near-edge error at NEAR_SIZES."""
    from dodgeshade.config import load_config
    from dodgeshade.config.settings import ShadowSettings
    from dodgeshade.package_data import bundled_config
    from dodgeshade.reference.render import ReferenceRenderer

    rows = []
    exact = {}
    shadows = load_config(bundled_config("shadows")).shadows
    for map_size in grid["map_sizes"]:
        for filter_kernel in grid["filters"]:
            table = _setting(map_size, filter_kernel, (shadows.bias_constant, shadows.bias_slope))
            table.pop("wall_shadows")
            settings = ShadowSettings(
                True,
                table["map_size"],
                table["filter"],
                table["pcf_kernel"],
                table["bias_constant"],
                table["bias_slope"],
                shadows.casters,
                table["point_map_size"],
            )
            row = {"setting": table}
            for size in NEAR_SIZES:
                frame, resources = sphere_over_plane(*size, settings)
                if size not in exact:
                    exact[size] = ReferenceRenderer(resources, 1, shadows="exact").render(frame)
                row[f"near_{size[0]}"] = near_edge([gl.image(frame, resources, 1)], [exact[size]])
            rows.append(row)
    return rows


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
    grid = QUICK if quick else {"map_sizes": MAP_SIZES, "filters": FILTERS, "biases": BIASES, "walls": WALLS}
    repeats = 3 if quick else 5
    gl = GL("osmesa")

    base = _setting(1024, ("pcf", 3), (0.02, 1.5))
    frames, resources, capacities = scene_frames(small, "auto", "exact", overrides={"shadows": base})
    exact = [ReferenceRenderer(resources, 1, shadows="exact").render(f) for f in frames]
    kernels = sorted({k for _, k in grid["filters"]})
    error_gl = gl.renderer(resources, *ERROR_SIZE, 1, "classic", capacities, kernels)
    near_specs = {size: SceneSpec(config_path, inputs, FRAMES, size) for size in NEAR_SIZES}
    near_exact, near_gl = {}, {}
    for size, spec in near_specs.items():
        f, r, caps = scene_frames(spec, "auto", "exact", overrides={"shadows": base})
        near_exact[size] = (
            exact if size == ERROR_SIZE else [ReferenceRenderer(r, 1, shadows="exact").render(x) for x in f]
        )
        near_gl[size] = error_gl if size == ERROR_SIZE else gl.renderer(r, *size, 1, "classic", caps, kernels)
    timing_frames, timing_resources, timing_capacities = scene_frames(large, "auto", "exact")
    timing_gl = gl.renderer(timing_resources, *full, render.samples, "classic", timing_capacities, kernels)
    plain = [replace(f, shadows=None) for f in timing_frames]
    points, baseline = [], []
    try:
        for map_size, filter_kernel, bias, walls in itertools.product(
            grid["map_sizes"], grid["filters"], grid["biases"], grid["walls"]
        ):
            setting = _setting(map_size, filter_kernel, bias, walls)
            shadowed, _, _ = scene_frames(small, "auto", "exact", overrides={"shadows": setting})
            images = [error_gl.render(f)[0].copy() for f in shadowed]
            parts = [compare_shadows(i, ref.color, ref.edges, ref.shadow_edges) for i, ref in zip(images, exact)]
            near = {}
            for size, spec in near_specs.items():
                if size != ERROR_SIZE:
                    drawn, _, _ = scene_frames(spec, "auto", "exact", overrides={"shadows": setting})
                    images = [near_gl[size].render(f)[0].copy() for f in drawn]
                near[f"near_{size[0]}"] = near_edge(images, near_exact[size])
            timed, _, _ = scene_frames(large, "auto", "exact", overrides={"shadows": setting})
            baseline.append(_time(timing_gl, plain, repeats))
            ms = _time(timing_gl, timed, repeats)
            c = combine_shadow_comparisons(parts)
            points.append({"setting": setting, "ms": ms, "ms_without": baseline[-1], **c.as_dict(), **near})
        sphere = sphere_study(gl, grid)
    finally:
        for renderer in {id(r): r for r in (error_gl, timing_gl, *near_gl.values())}.values():
            renderer.delete()
    return {
        "error_size": list(ERROR_SIZE),
        "timing_size": list(full),
        "samples": render.samples,
        "frames": FRAMES,
        "repeats": repeats,
        "ms_without_shadows": statistics.median(baseline),
        "near_sizes": [list(size) for size in NEAR_SIZES],
        "points": points,
        "sphere": sphere,
    }


def pareto(points: list[dict], side: str) -> list[dict]:
    """The points no other beats on both time and mean error of pixel class `side` (or of the
    near-edge pixels, "near_640"), by time."""
    points = [p for p in points if side in p]
    front, best = [], float("inf")
    for p in sorted(points, key=lambda p: (p["ms"], p[side]["mean_error"])):
        if p[side]["mean_error"] < best:
            front.append(p)
            best = p[side]["mean_error"]
    return front


def _near(p: dict, key: str) -> str:
    n = p.get(key)
    if n is None:
        return "-"
    return f"{n['mean_error']:.3f} / {100 * n['over_1']:.2f}{' (met)' if meets_target(n) else ''}"


def _ties(p: dict, key: str) -> str:
    ties = (p.get(key) or {}).get("ties")
    if ties is None:
        return "-"
    return f"{ties['pixels']:,} / {100 * ties['over_1']:.2f}"


def table(result: dict) -> list[str]:
    sides = ("interior", "shadow_edge", "near_640")
    fronts = {side: {id(p) for p in pareto(result["points"], side)} for side in sides}
    w, h = result["timing_size"]
    lines = [
        f"GL ms per frame at {w}x{h}, {result['samples']} samples (median of {result['repeats']} x 3 frames; "
        f"{result['ms_without_shadows']:.1f} ms without shadows), against exact shadows at "
        f"{result['error_size'][0]}x{result['error_size'][1]}: mean error / max / % over 1 count per pixel class; "
        f"near an edge: the pixels within {NEAR} px of an exact shadow edge, mean / % over 1 at 160x120 and 640x480 "
        "(met: mean <= 0.3 and <= 1% over 1), exact's ties apart (pixels whose exact rays run along their "
        "receiver's surface, at 640x480: pixels / % over 1). Front: on the Pareto front of time against interior (i), "
        "shadow-edge (e) or near-edge at 640x480 (n) mean error.",
        "",
        "| setting | ms | x without | interior mean / max / % > 1 | shadow-edge mean / max / % > 1 "
        "| silhouette mean / max | near edge 160 | near edge 640 | ties 640 | front |",
        "|---|---:|---:|---|---|---|---|---|---|---|",
    ]
    for p in result["points"]:
        i, e, s = p["interior"], p["shadow_edge"], p["silhouette"]
        front = "".join(letter for letter, side in zip("ien", sides) if id(p) in fronts[side])
        lines.append(
            f"| {label(p['setting'])} | {p['ms']:.1f} | {p['ms_without'] / p['ms']:.2f} | "
            f"{i['mean_error']:.3f} / {i['max_error']} / {100 * i['over_1']:.2f} | "
            f"{e['mean_error']:.2f} / {e['max_error']} / {100 * e['over_1']:.1f} | "
            f"{s['mean_error']:.2f} / {s['max_error']} | {_near(p, 'near_160')} | {_near(p, 'near_640')} | "
            f"{_ties(p, 'near_640')} | {front} |"
        )
    if result.get("sphere"):
        lines += [
            "",
            "A sphere over a plane (the maps alone, fitted to the sphere; the default bias), near an edge, "
            "mean / % over 1:",
            "",
            "| maps, filter | near edge 160 | near edge 640 |",
            "|---|---|---|",
        ]
        for row in result["sphere"]:
            lines.append(f"| {label(row['setting'])} | {_near(row, 'near_160')} | {_near(row, 'near_640')} |")
    return lines


def write_run(argv: list[str], name: str, result: dict, lines: list[str]) -> None:
    """A study's run: with `--out DIR` in argv, DIR/name.json and DIR/name.md (its table); the
    JSON on stdout."""
    if "--out" in argv:
        from dodgeshade.outputs.atomic import write_text_atomic

        out = Path(argv[argv.index("--out") + 1])
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / f"{name}.json", json.dumps(result, indent=2) + "\n")
        write_text_atomic(out / f"{name}.md", "\n".join(lines) + "\n")
    print(json.dumps(result))


def main(argv: list[str]) -> None:
    quick = "--quick" in argv
    inputs = argv[argv.index("--inputs") + 1] if "--inputs" in argv else None
    result = measure(quick, inputs=inputs)
    write_run(argv, "shadow_study", result, table(result))


if __name__ == "__main__":
    main(sys.argv[1:])
