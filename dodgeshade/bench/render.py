"""Render speed: our pipeline per shading method (render alone, and end to end with PNG
writing), against stock pyrender drawing the same scene, on each GL platform.

PyOpenGL fixes its platform once per process, so each platform is measured in a child
process (`python -m dodgeshade.bench.render PLATFORM [--quick]`, which prints JSON); within
it, every case is timed in turn, round after round, so machine noise hits all alike.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time

import numpy as np

from dodgeshade.bench.scenes import autopilot_frames
from dodgeshade.frame.methods import METHODS, SHADINGS

SIZES = ((320, 240), (640, 480), (1280, 720))
STOCK_SIZE = (640, 480)
SHADOW_TARGET = 0.7  # frame rate with shadows / without (issue 28)
WALLS_IN_MAPS = "shadows render auto, walls in maps"


def encoders() -> dict:
    """The frame encodings offered (PNG at each level, raw .npy), and Pillow's for comparison."""
    import io

    from PIL import Image

    from dodgeshade.image_files import encode_png, npy_bytes

    def pillow(image, level=1):
        buffer = io.BytesIO()
        Image.fromarray(image).save(buffer, format="PNG", compress_level=level)
        return buffer.getvalue()

    def huffman_only(image):
        """The level-1 encoder before ISA-L: the same Sub-filtered rows, zlib's Huffman coding alone."""
        import struct
        import zlib

        from dodgeshade.image_files import png_file

        height, width, _ = image.shape
        flat = image.reshape(height, width * 3)
        rows = np.empty((height, width * 3 + 1), dtype=np.uint8)
        rows[:, 0], rows[:, 1:4] = 1, flat[:, :3]
        np.subtract(flat[:, 3:], flat[:, :-3], out=rows[:, 4:])
        packer = zlib.compressobj(1, zlib.DEFLATED, 15, 9, zlib.Z_HUFFMAN_ONLY)
        data = packer.compress(rows.data) + packer.flush()
        header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
        return png_file(header, data)

    out = {f"png level {level}": (lambda image, level=level: encode_png(image, level)) for level in (0, 1, 3, 6, 9)}
    out[BEFORE_PNG] = huffman_only
    out["npy"] = npy_bytes
    out["Pillow png level 1"] = pillow
    return out


BEFORE_PNG = "png level 1 before (zlib, Huffman only)"


def encode_table(results: dict) -> list[str]:
    import statistics

    lines = [
        "Frame encoding alone (640x480 frames of the default scene, one thread, ms per frame):",
        "",
        "| encoding | ms (median) | min - max | KiB per frame | size / before |",
        "|---|---:|---:|---:|---:|",
    ]
    for _, r in results.items():
        ms = r.get("ms_per_frame", {}).get("640x480", {})
        sizes = r.get("encoded_bytes", {})
        before = sizes.get(BEFORE_PNG)
        for name, values in ms.items():
            if name.startswith("encode "):
                size = sizes.get(name[7:])
                size_cells = f"{size / 1024:.0f} | {size / before:.2f}" if size and before else " | "
                lines.append(
                    f"| {name[7:]} | {statistics.median(values):.1f} | {min(values):.1f} - {max(values):.1f} | "
                    f"{size_cells} |"
                )
        if len(lines) > 4:
            break
    return lines


def _interleave(cases: dict, rounds: int) -> tuple[dict[str, list[float]], dict[str, list[float]]]:
    """Wall and CPU ms per frame of each case (CPU: all the process's threads, llvmpipe's
    included), one sample per round; every case runs once first to warm up."""
    for run, _ in cases.values():
        run()
    wall = {name: [] for name in cases}
    cpu = {name: [] for name in cases}
    for _ in range(rounds):
        for name, (run, n) in cases.items():
            started, started_cpu = time.perf_counter(), time.process_time()
            run()
            wall[name].append((time.perf_counter() - started) * 1e3 / n)
            cpu[name].append((time.process_time() - started_cpu) * 1e3 / n)
    return wall, cpu


def measure(platform: str, quick: bool) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform(platform)
    from dodgeshade.bench.culling import naive_resources
    from dodgeshade.bench.raw_gl import RawGLRenderer
    from dodgeshade.bench.stock_pyrender import StockPyrenderScene
    from dodgeshade.config import load_config
    from dodgeshade.frame.scene import instance_capacities, load_resources
    from dodgeshade.image_files import encode_png
    from dodgeshade.package_data import bundled_config
    from dodgeshade.render.pipeline import open_pipeline
    from dodgeshade.runs.frame_writer import FrameWriter
    from dodgeshade.runs.output import frame_name
    from dodgeshade.versions import package_versions

    config = load_config(bundled_config("default"))
    resources = load_resources(config)
    count = 8 if quick else 20
    rounds = 2 if quick else 5
    stock_count = 2 if (quick or platform == "osmesa") else 5
    capacities = instance_capacities(config, resources)
    samples_per_pixel = config.render.samples
    methods = frozenset(METHODS)
    folder = tempfile.TemporaryDirectory(prefix="dodgeshade-bench-")

    def write(index, png):
        with open(f"{folder.name}/{frame_name(index)}", "wb") as handle:
            handle.write(png)

    results, cpu_results = {}, {}
    encoded_bytes = {}
    gl_info = None
    for size in SIZES if not quick else (STOCK_SIZE,):
        frames = {m: autopilot_frames(config, resources, m, count, size) for m in SHADINGS}
        ours = open_pipeline(config, size, platform=platform, resources=resources, extra_methods=methods).renderer
        # the yardstick: today's naive algorithm (whole static meshes, map order) in the fewest calls
        raw = RawGLRenderer(
            naive_resources(config, resources),
            *size,
            samples=samples_per_pixel,
            platform=platform,
            methods=methods,
            capacities=capacities,
        )
        gl_info = ours.gl_info
        stock = StockPyrenderScene(config, resources, frames["auto"][0], capacities) if size == STOCK_SIZE else None
        encoded = [ours.render(f)[0].copy() for f in frames["auto"]]
        shadowed = None
        if size == STOCK_SIZE:  # the default scene with shadows (configs/shadows.toml) against without
            shadow_config = load_config(bundled_config("shadows"))
            shadow_frames = autopilot_frames(shadow_config, resources, "auto", count, size)
            shadowed = open_pipeline(shadow_config, size, platform=platform, resources=resources).renderer
            # the same with the walls drawn into the maps (wall_shadows = "maps"), for the grid's cost
            mapped_config = load_config(bundled_config("shadows"), overrides={"shadows": {"wall_shadows": "maps"}})
            mapped_frames = autopilot_frames(mapped_config, resources, "auto", count, size)
            mapped = open_pipeline(mapped_config, size, platform=platform, resources=resources).renderer

        def render_only(method, renderer):
            for frame in frames[method]:
                renderer.render(frame)

        def end_to_end(method):
            writer = FrameWriter(write, lambda context, ms: None, level=1)
            for frame in frames[method]:
                color, _, _ = ours.render(frame)
                writer.submit(frame.index, color.copy(), None)
            writer.close()

        def encode_only():
            for image in encoded:
                encode_png(image, 1)

        cases = {}
        for m in SHADINGS:
            cases[f"render {m}"] = (lambda m=m: render_only(m, ours), count)
            cases[f"raw GL {m}"] = (lambda m=m: render_only(m, raw), count)
            cases[f"end to end {m}"] = (lambda m=m: end_to_end(m), count)
        cases["PNG encode"] = (encode_only, count)
        if size == STOCK_SIZE:
            for name, encode in encoders().items():
                cases[f"encode {name}"] = (lambda encode=encode: [encode(image) for image in encoded], count)
                encoded_bytes[name] = sum(len(encode(image)) for image in encoded) / len(encoded)
        if shadowed is not None:
            cases["shadows render auto"] = (lambda: [shadowed.render(f) for f in shadow_frames], count)
            cases[WALLS_IN_MAPS] = (lambda: [mapped.render(f) for f in mapped_frames], count)
        if stock is not None:
            cases["stock pyrender"] = (lambda: [stock.render(f) for f in frames["auto"][:stock_count]], stock_count)
        key = "x".join(map(str, size))
        results[key], cpu_results[key] = _interleave(cases, rounds)
        ours.delete()
        if shadowed is not None:
            shadowed.delete()
            mapped.delete()
        if stock is not None:
            stock.delete()  # after ours: pyrender's EGL teardown terminates the display every context shares
    folder.cleanup()
    # Stock pyrender's speed depends on PyOpenGL's major version (3.1.x: its shader cache misses under OSMesa).
    versions = {name: package_versions()[name] for name in ("PyOpenGL", "pyrender-maintained", "numpy")}
    return {
        "platform": platform,
        "gl": gl_info,
        "versions": versions,
        "samples": samples_per_pixel,
        "frames_per_round": count,
        "rounds": rounds,
        "cpus": os.cpu_count(),
        "ms_per_frame": results,
        "cpu_ms_per_frame": cpu_results,
        "encoded_bytes": encoded_bytes,
    }


def bench_render(quick: bool) -> dict:
    from dodgeshade.bench.timing import run_child

    return {p: run_child("dodgeshade.bench.render", p, *(["--quick"] if quick else [])) for p in ("osmesa", "egl")}


def stock_versions(result: dict) -> str:
    """What a platform's figures were measured with: PyOpenGL, pyrender and numpy, and the GL driver."""
    v = result.get("versions") or {}
    gl = result.get("gl") or {}
    return (
        f"PyOpenGL {v.get('PyOpenGL')}, pyrender-maintained {v.get('pyrender-maintained')}, "
        f"numpy {v.get('numpy')}, {gl.get('renderer')} OpenGL {gl.get('version')}"
    )


def render_table(results: dict) -> list[str]:
    import statistics

    lines = [
        "Render speed, default scene (ms per frame: median of rounds, min - max). End to end: render, PNG encoding at",
        "level 1 and writing, overlapped on writer threads; 'e2e / bound' is its frame rate against 1 / max(render, "
        "encode);",
        "'e2e / CPU bound' against what the CPUs allow: CPUs / (render CPU ms + encode CPU ms), llvmpipe's threads "
        "included.",
        "Raw GL: today's naive algorithm (every wall and floor triangle, in map order) with the same shaders in the",
        "fewest calls, the yardstick. Stock pyrender: the same scene with pyrender's own shaders and renderer, one "
        "node",
        "per object, at 640x480.",
        *[f"{platform}: {stock_versions(r)}." for platform, r in results.items() if "error" not in r],
        "",
        "| platform | size | method | render ms | raw GL ms | ours / raw | end to end ms | e2e frames/s | e2e / "
        "bound | e2e / CPU bound | stock ms | stock / ours |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for platform, r in results.items():
        if "error" in r:
            lines.append(f"| {platform} | | (failed: {r['error'][:80]}) | | | | | | | | |")
            continue
        for size, ms in r["ms_per_frame"].items():
            med = {k: statistics.median(v) for k, v in ms.items()}
            cpu = {k: statistics.median(v) for k, v in r["cpu_ms_per_frame"][size].items()}
            span = {k: f"{min(v):.1f} - {max(v):.1f}" for k, v in ms.items()}
            stock = med.get("stock pyrender")
            encode = med["PNG encode"]
            for m in SHADINGS:
                render, raw, e2e = med[f"render {m}"], med[f"raw GL {m}"], med[f"end to end {m}"]
                bound = 1000 / max(render, encode)
                cpu_bound = 1000 * r["cpus"] / (cpu[f"render {m}"] + cpu["PNG encode"])
                stock_cells = f"{stock:.0f} | {stock / render:.1f}x" if stock else "| "
                lines.append(
                    f"| {platform} | {size} | {m} | {render:.1f} ({span[f'render {m}']}) | "
                    f"{raw:.1f} | {render / raw:.2f} | "
                    f"{e2e:.1f} ({span[f'end to end {m}']}) | {1000 / e2e:.1f} | {(1000 / e2e) / bound:.2f} | "
                    f"{min(1.0, (1000 / e2e) / cpu_bound):.2f} | {stock_cells} |"
                )
    return lines


def shadow_table(results: dict) -> list[str]:
    """The frame-rate cost of shadows (configs/shadows.toml: the default scene with [shadows] on;
    its walls' shadows walked through their grid, and, for comparison, drawn into the maps)."""
    import statistics

    lines = [
        "Shadows, default scene at 640x480 (configs/shadows.toml against configs/default.toml, the game's own shading,",
        f"render ms per frame: median of rounds; target: frame rate with shadows at least {SHADOW_TARGET}x of "
        'without; walls in maps: the same with wall_shadows = "maps"):',
        "",
        "| platform | without ms | with shadows ms | frame rate with / without | CPU ms without | CPU ms with "
        "| walls in maps ms | its frame rate / without |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for platform, r in results.items():
        ms = r.get("ms_per_frame", {}).get("x".join(map(str, STOCK_SIZE)), {})
        cpu = r.get("cpu_ms_per_frame", {}).get("x".join(map(str, STOCK_SIZE)), {})
        if "shadows render auto" not in ms:
            continue
        off, on = statistics.median(ms["render auto"]), statistics.median(ms["shadows render auto"])
        cpu_off, cpu_on = statistics.median(cpu["render auto"]), statistics.median(cpu["shadows render auto"])
        mapped = f"{statistics.median(ms[WALLS_IN_MAPS]):.1f}" if WALLS_IN_MAPS in ms else "-"
        mapped_ratio = f"{off / statistics.median(ms[WALLS_IN_MAPS]):.2f}" if WALLS_IN_MAPS in ms else "-"
        lines.append(
            f"| {platform} | {off:.1f} | {on:.1f} | {off / on:.2f} | {cpu_off:.1f} | {cpu_on:.1f} "
            f"| {mapped} | {mapped_ratio} |"
        )
    return lines


if __name__ == "__main__":
    print(json.dumps(measure(sys.argv[1], "--quick" in sys.argv[2:])))
