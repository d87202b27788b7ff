"""Speed against error: each shading method at several tessellations and sample counts,
timed by the GL renderer and measured against the exact surface (the analytic sphere and
torus of dodgeshade.accuracy.analytic), plus each method's error against the float64
reference on the default scene. Runs in a child process (`python -m dodgeshade.bench.tradeoff
[--quick]`, JSON) because GL renders in it; `plot` draws the speed-vs-error chart."""

from __future__ import annotations

import json
import statistics
import sys
import time

SAMPLES = (1, 4)


def measure(quick: bool) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform("osmesa")
    from dodgeshade.accuracy import analytic
    from dodgeshade.accuracy.study import GL, SceneSpec, scene_accuracy
    from dodgeshade.package_data import bundled_config

    gl = GL("osmesa")
    repeats = 5 if quick else 20
    levels = (
        {"sphere": ((8, 4), (16, 8), (32, 16), (64, 32)), "torus": ((12, 6), (24, 12), (48, 24))}
        if quick
        else analytic.LEVELS
    )
    points = []
    for samples in SAMPLES:
        timings = {}

        def render(frame, resources, samples=samples, timings=timings):
            renderer = gl.renderer(resources, frame.width, frame.height, samples, frame.lighting)
            try:
                image = renderer.render(frame)[0].copy()
                spent = []
                for _ in range(repeats):
                    started = time.perf_counter()
                    renderer.render(frame)
                    spent.append((time.perf_counter() - started) * 1e3)
                timings[frame.draws[0].mesh, frame.draws[0].method] = statistics.median(spent)
                return image
            finally:
                renderer.delete()

        for surface in ("sphere", "torus"):
            for row in analytic.study(render, (surface,), levels[surface]):
                mesh = (f"{surface}_{row.columns}x{row.rows}", row.method)
                points.append(
                    {
                        "surface": row.surface,
                        "grid": [row.columns, row.rows],
                        "triangles": row.triangles,
                        "method": row.method,
                        "samples": samples,
                        "ms": timings[mesh],
                        "mean_error": row.error.mean_error,
                        "rmse": row.error.rmse,
                        "max_error": row.error.max_error,
                    }
                )
    spec = SceneSpec(str(bundled_config("default")), None, "0:120:40" if quick else "0:120:20")
    scene = scene_accuracy(gl, spec, texture_filters=("exact",), samples_list=SAMPLES)
    return {
        "size": [analytic.WIDTH, analytic.HEIGHT],
        "repeats": repeats,
        "points": points,
        "scene": {name: c.as_dict() for name, c in scene},
    }


def pareto(points: list[dict]) -> list[dict]:
    """The points no other point beats on both time and error, by increasing time."""
    front, best = [], float("inf")
    for p in sorted(points, key=lambda p: (p["ms"], p["mean_error"])):
        if p["mean_error"] < best:
            front.append(p)
            best = p["mean_error"]
    return front


def plot(result: dict) -> bytes:
    """The speed-against-error figure, as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    colours = {"flat": "#d95f02", "phong": "#1b9e77", "normalmap": "#7570b3"}
    markers = {1: "o", 4: "s"}
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, surface in zip(axes, ("sphere", "torus")):
        points = [p for p in result["points"] if p["surface"] == surface]
        for method, colour in colours.items():
            for samples, marker in markers.items():
                chosen = [p for p in points if p["method"] == method and p["samples"] == samples]
                if chosen:
                    ax.scatter(
                        [p["ms"] for p in chosen],
                        [p["mean_error"] for p in chosen],
                        c=colour,
                        marker=marker,
                        s=34,
                        label=f"{method}, {samples} sample{'s' if samples > 1 else ''}",
                        alpha=0.85,
                    )
        front = pareto(points)
        ax.plot([p["ms"] for p in front], [p["mean_error"] for p in front], "k--", lw=1, label="Pareto front")
        for p in front:
            ax.annotate(
                f"{p['triangles']}", (p["ms"], p["mean_error"]), fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
            axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title(f"{surface}: ms/frame against mean error (front labelled with triangle counts)", fontsize=9)
        ax.set_xlabel(f"GL render ms per frame at {result['size'][0]}x{result['size'][1]}")
        ax.grid(True, which="both", alpha=0.25)
    axes[0].set_ylabel("mean error against the exact surface (8-bit counts)")
    axes[1].legend(fontsize=7, loc="upper right")
    figure.tight_layout()
    import io

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    return buffer.getvalue()


def bench_tradeoff(quick: bool) -> dict:
    from dodgeshade.bench.timing import run_child

    result = run_child("dodgeshade.bench.tradeoff", *(["--quick"] if quick else []))
    if "error" in result:
        raise RuntimeError(f"the speed-vs-error benchmark failed: {result['error']}")
    return result


def tradeoff_table(result: dict) -> list[str]:
    lines = [
        f"Speed against error: GL render ms per frame ({result['size'][0]}x{result['size'][1]}, median of "
        f"{result['repeats']}) "
        "and mean / max error in 8-bit counts against the exact surface, per tessellation, method and sample count:",
        "",
        "| surface | triangles | method | samples | ms | mean error | max error | on the Pareto front |",
        "|---|---:|---|---:|---:|---:|---:|---|",
    ]
    for surface in ("sphere", "torus"):
        points = [p for p in result["points"] if p["surface"] == surface]
        front = {id(p) for p in pareto(points)}
        for p in sorted(points, key=lambda p: (p["triangles"], p["method"], p["samples"])):
            lines.append(
                f"| {surface} | {p['triangles']} | {p['method']} | {p['samples']} | {p['ms']:.2f} | "
                f"{p['mean_error']:.2f} | {p['max_error']} | {'yes' if id(p) in front else ''} |"
            )
    lines += [
        "",
        "Each method against the float64 reference on the default scene at 160x120 (interior pixels):",
        "",
        "| method, samples | interior max | interior % within 1 | silhouette max |",
        "|---|---:|---:|---:|",
    ]
    for name, c in result["scene"].items():
        interior, edges = c["interior"], c["silhouette"]
        lines.append(
            f"| {name} | {interior['max_error']} | {100 * (1 - interior['over_1']):.3f} | {edges['max_error']} |"
        )
    return lines


if __name__ == "__main__":
    print(json.dumps(measure("--quick" in sys.argv[1:])))
