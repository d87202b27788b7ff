"""Where a frame's fragments go, and what culling saves: on the default and crowded scenes in
the follow, top and first-person cameras, per mesh group (walls, floor, actors),
- samples that pass the depth test (GL_SAMPLES_PASSED occlusion queries around each draw
  call), against the samples the image covers: the overdraw llvmpipe shades;
- triangles submitted against triangles in view (some corner inside every clip plane's
  half-space, computed on the CPU in float64) and facing the camera;
- render ms of today's naive algorithm (the whole static meshes in map order) against the
  chunked, culled, front-to-back one, interleaved, per method.
Run as `python -m dodgeshade.bench.culling PLATFORM [--quick]` (JSON), or `--only culling`.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np

SCENES = ("default", "crowded")
CAMERAS = ("follow", "top", "first")
SIZE = (640, 480)
NAIVE_CHUNK = 1 << 30  # one chunk holding every cell: today's meshes, cells in map order


def naive_resources(config, resources):
    """`resources` with today's naive static meshes: the walls and floor whole, cells in map
    order (one chunk each), which the raw-GL bound draws in one call per mesh."""
    import dataclasses

    from dodgeshade.frame.meshes import floor_mesh, wall_mesh

    meshes = dict(resources.meshes)
    meshes["walls"] = wall_mesh(config.arena, NAIVE_CHUNK)
    meshes["floor"] = floor_mesh(config.arena, config.render.floor_uv_scale, NAIVE_CHUNK)
    return dataclasses.replace(resources, meshes=meshes)


def scene_frames(name: str, camera: str, count: int, shading: str = "auto", size=SIZE, chunk_cells: int | None = None):
    """The config's resources and `count` frames of its autopilot game seen from `camera`."""
    from dodgeshade.bench.scenes import autopilot_frames
    from dodgeshade.config import load_config
    from dodgeshade.frame.meshes import floor_mesh, wall_mesh
    from dodgeshade.frame.scene import load_resources
    from dodgeshade.package_data import bundled_config

    config = load_config(bundled_config(name), {"camera": {"mode": camera}, "game": {"lives": 99}})
    resources = load_resources(config)
    if chunk_cells is not None:
        resources.meshes["walls"] = wall_mesh(config.arena, chunk_cells)
        resources.meshes["floor"] = floor_mesh(config.arena, config.render.floor_uv_scale, chunk_cells)
    return config, resources, autopilot_frames(config, resources, shading, count, size, frames_apart=15)


def group_of(mesh: str) -> str:
    return mesh if mesh in ("walls", "floor") else "actors"


def triangles_in_view(frame, resources) -> dict:
    """Per group: triangles submitted by the naive path, those with a part possibly in the view
    volume (no clip plane has all three corners outside), and of those the ones facing the eye."""
    out = {}
    for draw in frame.draws:
        mesh = resources.meshes[draw.mesh]
        g = out.setdefault(group_of(draw.mesh), {"submitted": 0, "in_view": 0, "facing": 0})
        for model in draw.models:
            mv = frame.view @ model
            for part in mesh.parts:
                eye = part.positions @ mv[:3, :3].T + mv[:3, 3]
                clip = np.c_[eye, np.ones(len(eye))] @ frame.projection.T
                corners = clip[part.indices]  # (F, 3, 4)
                w = corners[..., 3]
                outside = np.zeros(len(corners), bool)
                for axis in range(3):
                    for sign in (1.0, -1.0):
                        outside |= np.all(sign * corners[..., axis] > w, axis=1)
                tri = eye[part.indices]
                normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
                facing = np.sum(normal * tri[:, 0], axis=1) < 0.0  # towards the eye at the origin
                g["submitted"] += len(corners)
                g["in_view"] += int(np.count_nonzero(~outside))
                g["facing"] += int(np.count_nonzero(~outside & facing))
    return out


class SampleCounter:
    """Wraps glDrawElementsInstanced with a GL_SAMPLES_PASSED query per call, attributed to the
    mesh group of the bound vertex array; `frame(renderer, frame)` gives samples per group."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.vao_group = {gpu.vao: group_of(name) for (name, _), parts in renderer.meshes.items() for gpu in parts}

    def frame(self, frame) -> tuple[dict, float]:
        import OpenGL.GL as GL

        original = GL.glDrawElementsInstanced
        pending = []

        def counted(*args):
            query = int(np.asarray(GL.glGenQueries(1)).reshape(-1)[0])
            vao = int(GL.glGetIntegerv(GL.GL_VERTEX_ARRAY_BINDING))
            GL.glBeginQuery(GL.GL_SAMPLES_PASSED, query)
            original(*args)
            GL.glEndQuery(GL.GL_SAMPLES_PASSED)
            pending.append((self.vao_group.get(vao, "other"), query))

        GL.glDrawElementsInstanced = counted
        try:
            _, depth, _ = self.renderer.render(frame, depth=True)
        finally:
            GL.glDrawElementsInstanced = original
        samples: dict[str, int] = {}
        for group, query in pending:
            samples[group] = samples.get(group, 0) + int(GL.glGetQueryObjectuiv(query, GL.GL_QUERY_RESULT))
            GL.glDeleteQueries(1, [query])
        covered = float(np.count_nonzero(depth < 1.0)) / depth.size
        return samples, covered


def _renderer(config, resources, platform, culling: bool, size=SIZE, nearest_first: bool = False):
    """Our renderer of `config` on `resources` (the chunked or the naive meshes) with every
    method, and the shadow program where the config casts shadows."""
    from dodgeshade.render.pipeline import open_pipeline

    every = frozenset({"phong", "normalmap", "unlit", "flat"})
    pipeline = open_pipeline(
        config,
        size,
        platform=platform,
        resources=resources,
        extra_methods=every,
        culling=culling,
        nearest_first=nearest_first,
    )
    return pipeline.renderer


def measure(platform: str, quick: bool) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform(platform)
    import dataclasses

    import OpenGL.GL as GL

    from dodgeshade.bench.raw_gl import RawGLRenderer
    from dodgeshade.frame.methods import SHADINGS
    from dodgeshade.frame.scene import instance_capacities

    count, rounds = (3, 2) if quick else (8, 5)
    methods = ("auto",) if quick else SHADINGS
    rows = []
    for scene in SCENES:
        for camera in CAMERAS:
            row = {"scene": scene, "camera": camera, "ms": {}}
            per_method = {}
            for method in methods:
                config, naive_res, naive_frames = scene_frames(scene, camera, count, method, chunk_cells=NAIVE_CHUNK)
                _, res, frames = scene_frames(scene, camera, count, method)
                per_method[method] = (naive_res, naive_frames, res, frames)
            naive_res, naive_frames, res, frames = per_method["auto"]
            naive = _renderer(config, naive_res, platform, culling=False)
            culled = _renderer(config, res, platform, culling=True)
            nearest = _renderer(config, res, platform, culling=True, nearest_first=True)
            # Fragments and triangles: the game's look, every frame.
            stats = {"naive": {}, "culled": {}, "nearest": {}}
            for who, renderer, fs in (
                ("naive", naive, naive_frames),
                ("culled", culled, frames),
                ("nearest", nearest, frames),
            ):
                counter = SampleCounter(renderer)
                for f in fs:
                    samples, covered = counter.frame(f)
                    s = stats[who]
                    for g, n in samples.items():
                        s.setdefault(g, []).append(n / (SIZE[0] * SIZE[1] * 4))
                    s.setdefault("covered", []).append(covered)
                    s.setdefault("triangles", []).append(renderer.render(f)[2].triangles)
                    if who == "naive":  # every rasterised sample: the depth test always passes
                        renderer.context.make_current()
                        GL.glDepthFunc(GL.GL_ALWAYS)
                        everything, _ = counter.frame(f)
                        GL.glDepthFunc(GL.GL_LESS)
                        s.setdefault("rasterised", []).append(sum(everything.values()) / (SIZE[0] * SIZE[1] * 4))
            view = [triangles_in_view(f, naive_res) for f in naive_frames]
            row["samples_per_sample"] = {w: {g: statistics.mean(v) for g, v in s.items()} for w, s in stats.items()}
            row["triangles"] = {
                g: {k: statistics.mean(v[g][k] for v in view) for k in ("submitted", "in_view", "facing")}
                for g in view[0]
            }
            naive.delete()
            culled.delete()
            nearest.delete()
            # Time: each method, naive and culled, the raw-GL naive bound, and a frame with no
            # draws (clear, resolve, readback), interleaved round by round.
            cases = {}
            for method, (nr, nf, r, f) in per_method.items():
                cases[f"naive {method}"] = (_renderer(config, nr, platform, culling=False), nf)
                cases[f"culled {method}"] = (_renderer(config, r, platform, culling=True), f)
            cases["nearest first auto"] = (_renderer(config, res, platform, culling=True, nearest_first=True), frames)
            raw = RawGLRenderer(
                naive_res,
                *SIZE,
                samples=config.render.samples,
                platform=platform,
                methods={"phong", "normalmap", "unlit", "flat"},
                capacities=instance_capacities(config, naive_res),
            )
            cases["raw GL naive auto"] = (raw, naive_frames)
            cases["no draws"] = (cases["culled auto"][0], [dataclasses.replace(f, draws=()) for f in frames])
            for renderer, fs in cases.values():
                renderer.render(fs[0])
            samples_ms = {name: [] for name in cases}
            for _ in range(rounds):
                for name, (renderer, fs) in cases.items():
                    started = time.perf_counter()
                    for fr in fs:
                        renderer.render(fr)
                    samples_ms[name].append((time.perf_counter() - started) * 1e3 / len(fs))
            for name, (renderer, _) in cases.items():
                if name.startswith(("naive", "culled", "nearest")):
                    renderer.delete()
            row["ms"] = samples_ms
            rows.append(row)
    return {"platform": platform, "size": list(SIZE), "frames": count, "rounds": rounds, "rows": rows}


def bench_culling(quick: bool) -> dict:
    from dodgeshade.bench.timing import run_child

    return {p: run_child("dodgeshade.bench.culling", p, *(["--quick"] if quick else [])) for p in ("osmesa", "egl")}


def culling_table(result: dict) -> list[str]:
    lines = [
        "Overdraw and culling (640x480, 4 samples): samples per covered sample that pass the depth test (walls,",
        "floor, actors: total), naive (whole meshes, map order), culled (the chunks in view, in map order) and",
        "culled nearest chunk first, and that are rasterised at all (naive, depth test off); wall and floor triangles",
        "submitted naive / culled, in view and facing the camera (means over the frames); render ms of the game's",
        "look: naive, culled, nearest first, the raw-GL naive bound and a frame with no draws (clear, resolve,",
        "readback).",
        "",
        "| platform | scene | camera | covered | passing naive: walls + floor + actors = total | passing culled "
        "| passing nearest first | rasterised naive | static triangles: naive / culled / in view / facing | naive ms "
        "| culled ms | nearest first ms | raw GL ms | no draws ms | culled / naive | culled / raw GL |",
        "|---|---|---|---:|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for platform, r in result.items():
        if "error" in r:
            lines.append(f"| {platform} | (failed: {r['error'][:80]}) |" + " |" * 14)
            continue
        for row in r["rows"]:
            n, c = row["samples_per_sample"]["naive"], row["samples_per_sample"]["culled"]
            cov = n["covered"]
            groups = ("walls", "floor", "actors")
            passing = " + ".join(f"{n.get(g, 0.0) / cov:.2f}" for g in groups)
            total_n = sum(n.get(g, 0.0) for g in groups) / cov
            total_c = sum(c.get(g, 0.0) for g in groups) / cov
            near = row["samples_per_sample"]["nearest"]
            total_near = sum(near.get(g, 0.0) for g in groups) / cov
            t = row["triangles"]
            static = {k: sum(t[g][k] for g in ("walls", "floor") if g in t) for k in ("submitted", "in_view", "facing")}
            culled_tris = c["triangles"] - sum(t[g]["submitted"] for g in t if g == "actors")
            med = {k: statistics.median(v) for k, v in row["ms"].items()}
            naive_ms, culled_ms, raw_ms = med["naive auto"], med["culled auto"], med["raw GL naive auto"]
            lines.append(
                f"| {platform} | {row['scene']} | {row['camera']} | {cov:.2f} | {passing} = {total_n:.3f} | "
                f"{total_c:.3f} | {total_near:.3f} | {n['rasterised'] / cov:.2f} | {static['submitted']:.0f} / "
                f"{culled_tris:.0f} / {static['in_view']:.0f} / {static['facing']:.0f} | {naive_ms:.1f} | "
                f"{culled_ms:.1f} | {med['nearest first auto']:.1f} | {raw_ms:.1f} "
                f"| {med['no draws']:.1f} | {culled_ms / naive_ms:.2f} | {culled_ms / raw_ms:.2f} |"
            )
    methods = sorted(
        {k[6:] for r in result.values() if "rows" in r for k in r["rows"][0]["ms"] if k.startswith("naive ")}
    )
    if len(methods) > 1:
        lines += ["", "Culled / naive render ms per method (the default scene):", ""]
        lines += ["| platform | camera | " + " | ".join(methods) + " |", "|---|---|" + "---:|" * len(methods)]
        for platform, r in result.items():
            for row in r.get("rows", []):
                if row["scene"] != "default":
                    continue
                med = {k: statistics.median(v) for k, v in row["ms"].items()}
                cells = " | ".join(f"{med[f'culled {m}'] / med[f'naive {m}']:.2f}" for m in methods)
                lines.append(f"| {platform} | {row['camera']} | {cells} |")
    return lines


if __name__ == "__main__":
    print(json.dumps(measure(sys.argv[1], "--quick" in sys.argv[2:])))
