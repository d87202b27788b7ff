"""`dodgeshade accuracy`: the figures of docs/accuracy.md, measured here and now: the GL
renderer against the reference on a game scene (per method, 1 and 4 samples, both texture
filters), on every hard case (both lighting models), the seed's formulas against ours, and
the tessellated sphere and torus against their exact surfaces.

GL renders in this process, so the platform must have been chosen before OpenGL was imported
(dodgeshade.render.platform.select_platform); the command line does that.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from dodgeshade.accuracy import analytic
from dodgeshade.accuracy.error_maps import (
    ErrorComparison,
    beyond,
    combine,
    combine_comparisons,
    combine_shadow_comparisons,
    compare_errors,
    compare_shadows,
    metrics,
    table,
)
from dodgeshade.accuracy.hardcases import all_cases, leak_cases, shadow_cases
from dodgeshade.frame.builder import MIRROR_METHODS
from dodgeshade.frame.description import (
    CLIPPED,
    MIRROR,
    SHADOW_PROGRAM,
    WALL_MODES,
    program_key,
    shadow_kernel,
    split_program_key,
    with_feature,
)
from dodgeshade.frame.methods import METHODS, SHADINGS
from dodgeshade.frame.shadows import ShadowSettings
from dodgeshade.reference.render import ReferenceRenderer
from dodgeshade.reference.shading import MODELS, SEED_CHOICES, Model


class GL:
    """GL renderers for one platform, made on demand and kept for the frames that follow."""

    def __init__(self, platform: str = "osmesa"):
        self.platform = platform

    def renderer(
        self,
        resources,
        width,
        height,
        samples,
        lighting="classic",
        capacities=None,
        shadows=(),
        mirror=False,
        curved=False,
        **options,
    ):
        """`shadows`: the PCF kernels (1 for filter none) whose shadowed programs to compile too,
        with the shadow pass (docs/shadows.md); or one frame's ShadowSettings. `mirror`: the floor's
        mirror programs too (docs/reflections.md); `curved`: the chrome and glass programs too, with
        their cube maps; `options`: GLRenderer's own (the mirror's scale and steps)."""
        from dodgeshade.frame.curved import CURVED_METHODS
        from dodgeshade.frame.description import CURVED
        from dodgeshade.render.gl_renderer import GLRenderer

        if isinstance(shadows, ShadowSettings):
            shadows = (shadow_kernel(shadows),)
        methods = {program_key(m, lighting) for m in METHODS}
        if shadows:
            methods |= {program_key(m, lighting, k, w) for m in METHODS for k in shadows for w in ("", *WALL_MODES)}
            methods |= {SHADOW_PROGRAM}
        if mirror:
            lit = {k for k in methods if split_program_key(k)[0] in MIRROR_METHODS}
            methods |= {with_feature(k, CLIPPED) for k in methods if k != SHADOW_PROGRAM and not k.startswith("flat")}
            methods |= {with_feature(k, MIRROR) for k in lit}
        if curved:
            kernels = (0, *shadows)
            walls = ("", *WALL_MODES) if shadows else ("",)
            methods |= {
                with_feature(program_key(m, lighting, k, w if k else ""), CURVED)
                for m in CURVED_METHODS
                for k in kernels
                for w in walls
            }
        return GLRenderer(
            resources,
            width,
            height,
            samples=samples,
            platform=self.platform,
            methods=methods,
            capacities=capacities or {name: 1 for name in resources.meshes},
            **options,
        )

    def image(self, frame, resources, samples=1) -> np.ndarray:
        capacities = {name: 1 for name in resources.meshes}
        for draw in frame.draws:
            capacities[draw.mesh] = max(capacities[draw.mesh], draw.instances)
        renderer = self.renderer(
            resources,
            frame.width,
            frame.height,
            samples,
            frame.lighting,
            capacities,
            shadows=frame.shadows.settings if frame.shadows else (),
            mirror=frame.mirror is not None,
            curved=bool(frame.curved),
        )
        try:
            return renderer.render(frame)[0].copy()
        finally:
            renderer.delete()


@dataclass(frozen=True)
class SceneSpec:
    config: str
    inputs: str | None
    frames: str
    size: tuple[int, int] = (160, 120)


def scene_frames(spec: SceneSpec, shading: str, texture_filter: str, lighting: str = "classic", overrides=None):
    """(frames, resources, capacities) of a config's run, with the filter and model given
    (and any other `overrides`, such as a [shadows] table)."""
    from dodgeshade.config import load_config
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.frame.scene import instance_capacities, load_resources
    from dodgeshade.inputs.script import read_script
    from dodgeshade.runs.reference import described_frames, frame_range

    config = load_config(
        spec.config,
        overrides={"render": {"texture_filter": texture_filter}, "lighting": {"model": lighting}} | (overrides or {}),
    )
    script = read_script(spec.inputs) if spec.inputs else None
    resources = load_resources(config)
    builder = FrameBuilder(config, resources, *spec.size, shading)
    frames = [frame for _, frame in described_frames(config, script, frame_range(config, script, spec.frames), builder)]
    return frames, resources, instance_capacities(config, resources)


def scene_accuracy(gl: GL, spec: SceneSpec, texture_filters=("exact", "fast"), samples_list=(1, 4), lighting="classic"):
    """Rows (label, ErrorComparison over all frames) for every shading, sample count and filter."""
    rows = []
    for texture_filter in texture_filters:
        for shading in SHADINGS:
            frames, resources, capacities = scene_frames(spec, shading, texture_filter, lighting)
            for samples in samples_list:
                renderer = gl.renderer(resources, *spec.size, samples, lighting, capacities)
                reference = ReferenceRenderer(resources, samples)
                try:
                    parts = []
                    for frame in frames:
                        image = renderer.render(frame)[0].copy()
                        ref = reference.render(frame)
                        parts.append(compare_errors(image, ref.color, ref.edges))
                finally:
                    renderer.delete()
                rows.append(
                    (
                        f"{shading}, {samples} sample{'s' if samples > 1 else ''}, {texture_filter}",
                        combine_comparisons(parts),
                    )
                )
    return rows


@dataclass(frozen=True)
class HardCaseResult:
    name: str
    what: str
    lighting: str
    samples: int
    comparison: ErrorComparison
    finite: bool  # no NaN or infinity anywhere in the reference's colours


def hard_case_accuracy(gl: GL, lightings=("classic", "seed"), samples_list=(1, 4), cases=None) -> list[HardCaseResult]:
    out = []
    for case in cases or all_cases():
        frame, resources = case.build("exact")
        for lighting in lightings:
            f = replace(frame, lighting=lighting)
            for samples in samples_list:
                ref = ReferenceRenderer(resources, samples).render(f)
                image = gl.image(f, resources, samples)
                out.append(
                    HardCaseResult(
                        case.name,
                        case.what,
                        lighting,
                        samples,
                        compare_errors(image, ref.color, ref.edges),
                        bool(np.isfinite(ref.exact).all()),
                    )
                )
    return out


def hard_case_table(results: list[HardCaseResult]) -> list[str]:
    """One row per case: the worst interior and silhouette figures over models and samples."""
    lines = [
        "| case | what it exercises | interior max | % > 0 | % > 1 | silhouette max | % > 1 | finite | target |",
        "|---|---|---:|---:|---:|---:|---:|---|---|",
    ]
    by_case: dict[str, list[HardCaseResult]] = {}
    for r in results:
        by_case.setdefault(r.name, []).append(r)
    for name, rs in by_case.items():
        interior = combine([r.comparison.interior for r in rs])
        silhouette = combine([r.comparison.silhouette for r in rs])
        finite = all(r.finite for r in rs)
        verdict = "met" if all(r.comparison.interior.meets_target for r in rs) else "missed"
        lines.append(
            f"| {name} | {rs[0].what} | {interior.max_error} | {100 * interior.over_0:.2f} | "
            f"{100 * interior.over_1:.3f} | {silhouette.max_error} | "
            f"{100 * silhouette.over_1:.3f} | {'yes' if finite else 'NO'} | {verdict} |"
        )
    return lines


def seed_breakdown(scene: SceneSpec | None = None, cases=None) -> list[tuple[str, dict]]:
    """Each of the seed's choices alone, and all of them (the seed preset), against ours, in
    the reference (so only the formulas differ): (scene, {choice: Metrics over all pixels})
    for every hard case and, with `scene`, the game scene's frames together."""

    def row(frames_and_resources):
        out = {}
        for label, model in [(c, Model(**{c: True})) for c in SEED_CHOICES] + [("seed preset", MODELS["seed"])]:
            parts = []
            for frame, resources in frames_and_resources:
                ours = ReferenceRenderer(resources, 1).render(frame).color
                parts.append(metrics(ReferenceRenderer(resources, 1, model).render(frame).color, ours))
            out[label] = combine(parts)
        return out

    rows = []
    if scene is not None:
        frames, resources, _ = scene_frames(scene, "auto", "exact")
        rows.append((f"{scene.config}, frames {scene.frames}", row([(f, resources) for f in frames])))
    for case in cases or all_cases():
        rows.append((case.name, row([case.build("exact")])))
    return rows


def seed_table(rows) -> list[str]:
    labels = list(SEED_CHOICES) + ["seed preset"]
    lines = [
        "| scene | " + " | ".join(labels) + " |",
        "|---|" + "---:|" * len(labels),
        "| (mean error in counts / % of pixels off by more than 2) |" + " |" * len(labels),
    ]
    for name, by_choice in rows:
        cells = [f"{by_choice[c].mean_error:.1f} / {100 * by_choice[c].over_2:.0f}%" for c in labels]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def analytic_accuracy(gl: GL, quick: bool = False):
    levels = (
        {"sphere": ((8, 4), (16, 8), (32, 16)), "torus": ((12, 6), (24, 12), (48, 24))} if quick else analytic.LEVELS
    )
    rows = []
    for surface in ("sphere", "torus"):
        rows += analytic.study(lambda frame, resources: gl.image(frame, resources, 1), (surface,), levels[surface])
    return rows


def shadow_accuracy(gl: GL, scene: SceneSpec, quick: bool = False) -> list[tuple[str, dict]]:
    """GL's shadows (docs/shadows.md, "Accuracy") against exact shadow rays, the judge (the
    three pixel classes, and the pixels away from every exact edge), and against the reference
    imitating its maps, the tool that finds which GL step differs: the scene with [shadows]
    enabled (its defaults) per shading and sample count, then every shadow hard case; rows
    (label, {"exact", "away", "imitate"}) summed over frames and sample counts."""
    rows = []

    def judged(images_and_frames, resources, samples):
        exact_ref = ReferenceRenderer(resources, samples, shadows="exact")
        imitating = ReferenceRenderer(resources, samples, shadows="imitate")
        exact, away, imitate = [], [], []
        for image, frame in images_and_frames:
            ex, im = exact_ref.render(frame), imitating.render(frame)
            j = against_exact(image, ex)
            exact.append(j["classes"])
            away.append(j["away"])
            imitate.append(compare_shadows(image, im.color, im.edges, im.shadow_edges))
        return exact, away, imitate

    for shading in ("auto",) if quick else SHADINGS:
        frames, resources, capacities = scene_frames(scene, shading, "exact", overrides={"shadows": {"enabled": True}})
        for samples in (1,) if quick else (1, 4):
            renderer = gl.renderer(resources, *scene.size, samples, "classic", capacities, frames[0].shadows.settings)
            try:
                images = [(renderer.render(f)[0].copy(), f) for f in frames]
            finally:
                renderer.delete()
            exact, away, imitate = judged(images, resources, samples)
            rows.append(
                (
                    f"game scene, {shading}, {samples} sample{'s' if samples > 1 else ''}",
                    {
                        "exact": combine_shadow_comparisons(exact),
                        "away": combine(away),
                        "imitate": combine_shadow_comparisons(imitate),
                    },
                )
            )
    for case in (shadow_cases() + leak_cases())[:: 3 if quick else 1]:
        frame, resources = case.build("exact")
        exact, away, imitate = [], [], []
        for samples in (1, 4):
            e, a, i = judged([(gl.image(frame, resources, samples), frame)], resources, samples)
            exact, away, imitate = exact + e, away + a, imitate + i
        row = {
            "exact": combine_shadow_comparisons(exact),
            "away": combine(away),
            "imitate": combine_shadow_comparisons(imitate),
        }
        rows.append((case.name, row))
    return rows


AWAY = 2  # pixels: how far from every exact shadow edge and silhouette a pixel is "away from edges"


def against_exact(image, exact) -> dict:
    """GL's `image` against the exact reference image `exact` (a ReferenceImage traced with
    shadows="exact"): the three pixel classes (error_maps.compare_shadows) and, apart, the
    pixels more than AWAY pixels from every exact shadow edge and silhouette, where no shadow
    map's texels can excuse a difference."""
    c = compare_shadows(image, exact.color, exact.edges, exact.shadow_edges)
    away = beyond(exact.edges | exact.shadow_edges, AWAY)
    return {"classes": c, "away": metrics(image, exact.color, away)}


def shadow_case_judgement(gl: GL, cases, samples=(1, 4)) -> list[dict]:
    """Each shadow hard case against exact shadows (and, as the tool that finds which GL step
    differs, against the reference imitating GL's maps), per sample count."""
    rows = []
    for case in cases:
        frame, resources = case.build("exact")
        for n in samples:
            image = gl.image(frame, resources, n)
            exact = ReferenceRenderer(resources, n, shadows="exact").render(frame)
            imitated = ReferenceRenderer(resources, n, shadows="imitate").render(frame)
            judged = against_exact(image, exact)
            rows.append(
                {
                    "name": case.name,
                    "samples": n,
                    "exact": judged["classes"].as_dict(),
                    "away": judged["away"].as_dict(),
                    "imitate": compare_shadows(image, imitated.color, imitated.edges, imitated.shadow_edges).as_dict(),
                }
            )
    return rows


def shadow_table(rows) -> list[str]:
    """Against exact: interior and shadow-edge pixels, and those away from every exact edge
    (max, % over 1 count); against the imitation: interior and its target verdict."""
    lines = [
        "| frames | exact: interior px | max | % > 1 | shadow-edge px | max | mean | % > 1 | away px | max | % > 1 "
        "| imitate: interior max | % > 1 | target |",
        "|---|" + "---:|" * 13 + "---|",
    ]
    for name, r in rows:
        i, e, a, m = r["exact"].interior, r["exact"].shadow_edge, r["away"], r["imitate"].interior
        lines.append(
            f"| {name} | {i.pixels} | {i.max_error} | {100 * i.over_1:.3f} | {e.pixels} | {e.max_error} | "
            f"{e.mean_error:.3f} | {100 * e.over_1:.2f} | {a.pixels} | {a.max_error} | {100 * a.over_1:.3f} | "
            f"{m.max_error} | {100 * m.over_1:.3f} | {'met' if m.meets_target else 'missed'} |"
        )
    return lines


PARTS = ("the game scene", "hard cases", "shadows", "the seed's formulas", "tessellations")


def report(gl: GL, scene: SceneSpec, quick: bool = False, echo=print, progress=None) -> dict:
    """Everything above, as markdown sections (echoed as they are done, unless `echo` is None)
    and a JSON-able dict. `progress`, a dodgeshade.progress.Progress over PARTS, is told each part."""
    sections, data = [], {}
    if progress is not None:
        progress.describe(PARTS[0])

    def section(title, lines):
        text = f"### {title}\n\n" + "\n".join(lines) + "\n"
        sections.append(text)
        if echo is not None:
            echo(text)
        if progress is not None:
            progress.update(len(sections))
            progress.describe(PARTS[len(sections)] if len(sections) < len(PARTS) else "")

    scene_rows = scene_accuracy(gl, scene, texture_filters=("exact",) if quick else ("exact", "fast"))
    section(
        f"{scene.config} at {scene.size[0]}x{scene.size[1]}, frames {scene.frames}: GL against the reference",
        table(scene_rows, "method"),
    )
    data["scene"] = {name: c.as_dict() for name, c in scene_rows}
    cases = all_cases()[::4] if quick else None
    hard = hard_case_accuracy(gl, cases=cases)
    section(
        "hard cases: GL against the reference (worst of both lighting models, 1 and 4 samples)", hard_case_table(hard)
    )
    data["hard_cases"] = [
        {"name": r.name, "lighting": r.lighting, "samples": r.samples, "finite": r.finite, **r.comparison.as_dict()}
        for r in hard
    ]
    shadows = shadow_accuracy(gl, scene, quick)
    section(
        "shadows: GL against exact shadow rays (pixel classes, and pixels more than 2 from every exact edge) "
        "and against the reference imitating its maps",
        shadow_table(shadows),
    )
    data["shadows"] = {
        name: {"exact": r["exact"].as_dict(), "away": r["away"].as_dict(), "imitate": r["imitate"].as_dict()}
        for name, r in shadows
    }
    seed = seed_breakdown(scene, cases)
    section(
        "the seed's formulas against ours, one choice at a time (reference, 1 sample, all pixels)", seed_table(seed)
    )
    data["seed_vs_classic"] = {name: {c: m.as_dict() for c, m in by.items()} for name, by in seed}
    study = analytic_accuracy(gl, quick)
    section("tessellations against the exact surfaces (GL, 1 sample, pixels both cover)", analytic.study_table(study))
    data["analytic"] = [
        {
            "surface": r.surface,
            "grid": [r.columns, r.rows],
            "triangles": r.triangles,
            "method": r.method,
            "only_one_covers": r.coverage_only_one,
            **r.error.as_dict(),
        }
        for r in study
    ]
    data["markdown"] = "\n".join(sections)
    return data


def study_main(argv: list[str], measure, table, stem: str) -> None:
    """The command line of a study module (`python -m dodgeshade.accuracy.STEM [--quick]
    [--inputs SCRIPT] [--out DIR]`): JSON on stdout; DIR gets STEM.md and STEM.json."""
    import json
    from pathlib import Path

    quick = "--quick" in argv
    inputs = argv[argv.index("--inputs") + 1] if "--inputs" in argv else None
    result = measure(quick, inputs=inputs)
    if "--out" in argv:
        from dodgeshade.outputs.atomic import write_text_atomic

        out = Path(argv[argv.index("--out") + 1])
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / f"{stem}.json", json.dumps(result, indent=2) + "\n")
        write_text_atomic(out / f"{stem}.md", "\n".join(table(result)) + "\n")
    print(json.dumps(result))


def time_error_front(points: list[dict], error) -> list[dict]:
    """The points (each with its "ms") no other beats on both time and `error(point)`, by time."""
    front, best = [], float("inf")
    for p in sorted(points, key=lambda p: (p["ms"], error(p))):
        if error(p) < best:
            front.append(p)
            best = error(p)
    return front
