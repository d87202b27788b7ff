"""Speed against error for chrome and glass (docs/reflections.md, "Chrome and glass: study"): the
cube map's face size x the lookup's march x a mip-mapped colour cube, on the `reflections` config
with its chrome player and glass enemy in view, GL's frame time against its error to the exact
reference (float64 reflection and refraction rays), the curved pixels whose answer is certain and
the uncertain ones apart, with the Pareto front of each.

    python -m dodgeshade.accuracy.curved_study [--quick] [--out DIR]
    (JSON on stdout; DIR gets curved_study.md and curved_study.json)

GL renders in this process (osmesa), every setting timed in one interleaved loop (so a shared
machine's load falls on them alike), with the same frames drawn without chrome and glass (their
own colour only) in the loop too, for the ratio. The exact reference renders each frame once;
every setting is measured against it.
"""

from __future__ import annotations

import itertools
import statistics
import sys
import time
from dataclasses import replace

import numpy as np

from dodgeshade.frame.curved import CUBE_SCALE
from dodgeshade.reference.surfaces import CURVED_MEAN
from dodgeshade.render.curved_pass import CURVED_MARCH, CURVED_STEPS

FRAMES = (40, 120, 240, 300)  # of the autopilot: the chrome player in all, the glass enemy at 120 and 300
SIZE = (320, 240)
SAMPLES = 1
# The face size: the rule's (frame/curved.py: face_size) times a factor, or one size for every surface.
FACES = (0.5, 1.0, 2.0, 32, 64, 128, 256)
# (march steps, halvings): fewer, the default, more (the march reaches the same distance in each)
MARCHES = ((12, 3), (18, 6), (24, 10))
MIPS = ("", "grad", "shorter", "reflected")  # render/curved_pass.py: MIP_MODES
QUICK = {"faces": (1.0, 64), "marches": ((18, 6),), "mips": MIPS}
CONFIG = "reflections"
# The stated bounds (docs/reflections.md): GL's curved pixels whose exact answer is certain, within
# this many counts mean of the exact reference per frame on the bundled config, and on each curved
# hard case (64 x 48, few pixels; accuracy/hardcases.py: curved_cases) (tests/test_curved_accuracy.py).
CURVED_BOUND = CURVED_MEAN  # what `dodgeshade error` holds the class to (reference/surfaces.py)
CURVED_HARD_BOUND = 10.0


def face_label(face) -> str:
    return f"rule x {face:g}" if isinstance(face, float) else f"{face}"


def label(setting: dict) -> str:
    march, steps = setting["march"]
    mip = f", mip {setting['mip']}" if setting["mip"] else ""
    culled = "" if setting["back_faces"] else ", culled"
    return f"faces {face_label(setting['face'])}, march {march}/{steps}{mip}{culled}"


def with_faces(frame, face):
    """The frame with its curved surfaces' cube faces sized by `face` (a factor of the rule's
    size, at least 4 texels, or one size)."""
    curved = tuple(
        replace(s, face=max(4, int(s.face * face)) if isinstance(face, float) else int(face)) for s in frame.curved
    )
    return replace(frame, curved=curved)


def classes(image: np.ndarray, exact) -> dict:
    """Mean and max error (counts, the largest channel's) on the exact image's curved pixels,
    certain (not `curved_edges`) and uncertain apart."""
    from dodgeshade.accuracy.error_maps import error_map

    error = error_map(image, exact.color)
    out = {}
    for name, mask in (
        ("certain", exact.curved & ~exact.curved_edges),
        ("uncertain", exact.curved & exact.curved_edges),
    ):
        e = error[mask]
        out[name] = {"pixels": int(e.size), "sum": float(e.sum()), "max_error": int(e.max()) if e.size else 0}
    return out


def combined(parts: list[dict]) -> dict:
    """The per-frame classes summed over frames: pixels, mean and max error per class."""
    out = {}
    for name in ("certain", "uncertain"):
        pixels = sum(p[name]["pixels"] for p in parts)
        total = sum(p[name]["sum"] for p in parts)
        out[name] = {
            "pixels": pixels,
            "mean_error": total / pixels if pixels else 0.0,
            "max_error": max(p[name]["max_error"] for p in parts),
        }
    return out


def settings(grid: dict) -> list[dict]:
    """Every face size x mip mode at the default march, then every other march x mip mode at the
    rule's face size, then the cube faces without back faces (culled, as the frame is) at the rule's
    size and each mip mode."""
    default = (CURVED_MARCH, CURVED_STEPS)
    rows = [(default, mip, face, True) for mip, face in itertools.product(grid["mips"], grid["faces"])]
    rows += [
        (march, mip, 1.0, True) for march, mip in itertools.product(grid["marches"], grid["mips"]) if march != default
    ]
    rows += [(default, mip, 1.0, False) for mip in grid["mips"]]
    return [{"face": face, "march": list(march), "mip": mip, "back_faces": back} for march, mip, face, back in rows]


def lookup_key(setting: dict) -> tuple:
    return tuple(setting["march"]), setting["mip"], setting["back_faces"]


def measure(
    quick: bool = False,
    frames=FRAMES,
    size=SIZE,
    repeats: int | None = None,
    grid: dict | None = None,
    samples: int = SAMPLES,
) -> dict:
    from dodgeshade.render.platform import select_platform

    select_platform("osmesa")
    from dodgeshade.accuracy.study import SceneSpec, scene_frames
    from dodgeshade.config import load_config
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.package_data import bundled_config
    from dodgeshade.reference.render import ReferenceRenderer
    from dodgeshade.render.curved_pass import CurvedLookup
    from dodgeshade.render.gl_renderer import GLRenderer

    config_path = str(bundled_config(CONFIG))
    grid = grid or (QUICK if quick else {"faces": FACES, "marches": MARCHES, "mips": MIPS})
    repeats = repeats or (3 if quick else 5)
    spec = SceneSpec(config_path, "", f"{min(frames)}:{max(frames) + 1}", size)
    drawn, resources, capacities = scene_frames(spec, "auto", "exact")
    scene = [f for f in drawn if f.index in frames]
    exact = [ReferenceRenderer(resources, samples, shadows="exact").render(f) for f in scene]
    methods = FrameBuilder(load_config(config_path), resources, *size).methods(True)
    points = [{"setting": s} for s in settings(grid)]
    lookups = {lookup_key(p["setting"]) for p in points}
    renderers = {
        key: GLRenderer(
            resources,
            *size,
            samples=samples,
            platform="osmesa",
            methods=methods,
            capacities=capacities,
            curved_lookup=CurvedLookup(key[0][0], key[0][1], key[1], key[2]),
        )
        for key in sorted(lookups)
    }
    plain = [replace(f, curved=()) for f in scene]
    try:
        for p in points:
            s = p["setting"]
            gl = renderers[lookup_key(s)]
            p["frames"] = [with_faces(f, s["face"]) for f in scene]
            p["classes"] = [classes(gl.render(f)[0], e) for f, e in zip(p["frames"], exact)]
        any_gl = next(iter(renderers.values()))
        gl_info = dict(any_gl.gl_info)
        spent = {id(p): [] for p in points}
        without = []
        for _ in range(repeats):  # interleaved: every setting, then the frames without chrome and glass
            for p in points:
                spent[id(p)] += _time(renderers[lookup_key(p["setting"])], p["frames"])
            without += _time(any_gl, plain)
    finally:
        for gl in renderers.values():
            gl.delete()
    out = []
    for p in points:
        out.append(
            {
                "setting": p["setting"],
                "ms": statistics.median(spent[id(p)]),
                "faces": [[s.face for s in f.curved] for f in p["frames"]],
                "per_frame": [{k: v for k, v in combined([c]).items()} for c in p["classes"]],
                **combined(p["classes"]),
            }
        )
    return {
        "config": CONFIG,
        "cube_scale": CUBE_SCALE,
        "size": list(size),
        "samples": samples,
        "frames": list(frames),
        "repeats": repeats,
        "ms_without": statistics.median(without),
        "points": out,
        "versions": versions(gl_info),
    }


def _time(renderer, frames) -> list[float]:
    spent = []
    for frame in frames:
        started = time.perf_counter()
        renderer.render(frame)
        spent.append((time.perf_counter() - started) * 1e3)
    return spent


def versions(gl_info: dict) -> dict:
    import OpenGL

    return {"numpy": np.__version__, "PyOpenGL": OpenGL.__version__, **gl_info}


def table(result: dict) -> list[str]:
    from dodgeshade.accuracy.shadow_study import pareto  # the points no other beats on time and mean error

    fronts = {side: {id(p) for p in pareto(result["points"], side)} for side in ("certain", "uncertain")}
    w, h = result["size"]
    frames = ", ".join(str(f) for f in result["frames"])
    lines = [
        f"GL ms per frame at {w}x{h}, {result['samples']} sample{'s' if result['samples'] > 1 else ''} "
        f"(median of {result['repeats']} x "
        f"{len(result['frames'])} frames, interleaved; {result['ms_without']:.1f} ms without chrome and glass), "
        f"against the exact reference on frames {frames} of the `{result['config']}` autopilot: mean / max error "
        "in counts on the curved pixels, certain and uncertain apart. The rule: the power of two at or above "
        f"{result['cube_scale']:g} x the sphere's diameter on screen, clamped to 16 - 256. "
        "Front: on the Pareto front of time against "
        "the certain (c) or the uncertain (u) pixels' mean error.",
        "",
        "| faces | march / halvings | mip | back faces | ms | x without | certain mean / max | uncertain mean / max "
        "| front |",
        "|---|---|---|---|---:|---:|---|---|---|",
    ]
    for p in result["points"]:
        s, c, u = p["setting"], p["certain"], p["uncertain"]
        front = "".join(letter for letter, side in zip("cu", ("certain", "uncertain")) if id(p) in fronts[side])
        lines.append(
            f"| {face_label(s['face'])} | {s['march'][0]} / {s['march'][1]} | {s['mip'] or 'no'} | "
            f"{'drawn' if s['back_faces'] else 'culled'} | "
            f"{p['ms']:.1f} | {result['ms_without'] / p['ms']:.2f} | {c['mean_error']:.2f} / {c['max_error']} | "
            f"{u['mean_error']:.2f} / {u['max_error']} | {front} |"
        )
    return lines


def main(argv: list[str]) -> None:
    from dodgeshade.accuracy.study import study_main

    study_main(argv, lambda quick, inputs=None: measure(quick), table, "curved_study")


if __name__ == "__main__":
    main(sys.argv[1:])
