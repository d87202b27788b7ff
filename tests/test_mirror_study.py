"""The mirror's settings the study varies (render/mirror_pass.py: the texture's scale, the floor's
lookup refinements) and the study's arithmetic (accuracy/mirror_study.py: the Pareto fronts, the
table); docs/reflections.md's Study table is generated from its committed record."""

import json

import numpy as np
import pytest
from conftest import CONFIGS, ROOT

from dodgeshade.accuracy import mirror_study
from dodgeshade.accuracy.error_maps import compare_to_reference
from dodgeshade.accuracy.hardcases import merged_overrides
from dodgeshade.accuracy.mirror_study import MIRROR_ONLY
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.reference.render import ReferenceRenderer
from dodgeshade.render.mirror_pass import MIRROR_SCALE, MIRROR_STEPS, mirror_size

SMOOTH = {"materials": {"floor": {"reflectivity": 1.0, "normal_map": ""}}}


def test_the_mirror_texture_is_the_scale_of_the_frame_at_least_a_texel():
    assert mirror_size(640, 480, 1.0) == (640, 480)
    assert mirror_size(640, 480, 0.5) == (320, 240) and mirror_size(641, 481, 2.0) == (1282, 962)
    assert mirror_size(1, 1, 0.25) == (1, 1)


def test_the_defaults_are_the_studys_choice():
    """The committed study's pick (mirror_study.choice: the least work whose certain pixels meet
    the target in every frame at 640 x 480) is the renderer's default, and it meets the target."""
    record = json.loads((ROOT / "docs" / "measurements" / "mirror-study.json").read_text())
    assert {(p["scale"], p["steps"]) for p in record["points"]} == {(a, b) for a in (0.5, 1.0, 2.0) for b in (1, 3, 6)}
    assert mirror_study.choice(record["points"]) == (MIRROR_SCALE, MIRROR_STEPS)
    chosen = next(p for p in record["points"] if (p["scale"], p["steps"]) == (MIRROR_SCALE, MIRROR_STEPS))
    assert max(chosen["at_target_size"]["mirror"]) <= 2.0 and chosen["mirror"]["pixel_mean"] <= 2.0


def test_the_choice_is_the_least_work_that_meets_the_target_or_the_nearest():
    def at(scale, steps, *means):
        return {"scale": scale, "steps": steps, "at_target_size": {"mirror": list(means)}}

    points = [at(0.5, 6, 2.4, 1.0), at(1.0, 3, 2.04, 1.6), at(1.0, 6, 1.97, 1.6), at(2.0, 1, 1.5, 1.5)]
    assert mirror_study.choice(points) == (1.0, 6)
    assert mirror_study.choice([at(0.5, 1, 3.0), at(1.0, 1, 2.5), at(2.0, 6, 2.6)]) == (1.0, 1)  # none meets


def point(scale, steps, ms, certain, uncertain):
    def stats(mean):
        return {"pixels": 100, "pixel_mean": mean, "max_error": 9, "over_1": 0.1}

    return {"scale": scale, "steps": steps, "ms": ms, "mirror": stats(certain), "mirror_edge": stats(uncertain)}


def test_the_front_keeps_the_points_no_other_beats_on_time_and_error():
    points = [point(0.5, 1, 10.0, 3.0, 5.0), point(1, 1, 12.0, 2.0, 6.0), point(1, 3, 14.0, 2.5, 4.0)]
    assert [(p["scale"], p["steps"]) for p in mirror_study.pareto(points, "mirror")] == [(0.5, 1), (1, 1)]
    assert [(p["scale"], p["steps"]) for p in mirror_study.pareto(points, "mirror_edge")] == [(0.5, 1), (1, 3)]
    result = {
        "points": points,
        "error_size": [320, 240],
        "timing_size": [640, 480],
        "samples": 4,
        "rounds": 3,
        "timed_frames": 8,
        "ms_without_mirror": 6.0,
        "frames": "0:81:40",
    }
    lines = mirror_study.table(result)
    assert lines[2] == "| 0.5 | 1 | 10.0 | 0.60 | 100 | 3.00 / 9 / 10.0 | 100 | 5.00 / 9 | - | cu |"
    assert lines[4].endswith("| - | u |")
    for p, means in zip(points, ([2.5, 2.1], [1.9, 1.2], [2.2, 1.0])):
        p["at_target_size"] = {"mirror": means, "mirror_edge": means}
    lines = mirror_study.table(result)
    assert lines[3].endswith("| 1.90 / 1.20 (met) | c default |")


@pytest.fixture(scope="module")
def smooth_frame():
    spec = SceneSpec(str(CONFIGS / "reflections.toml"), None, "40:41", (80, 60))
    frames, resources, capacities = scene_frames(spec, "auto", "exact", overrides=merged_overrides(SMOOTH, MIRROR_ONLY))
    return frames[0], resources, capacities, ReferenceRenderer(resources, 1).render(frames[0])


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_a_scaled_mirror_texture_is_sampled_at_the_frames_pixels(scale, smooth_frame):
    """The smooth mirror (exact to a count at scale 1) at another scale is looked up where the
    frame's pixel is: at twice the frame's size the bilinear read averages the four texels
    around the pixel's centre (a box filter across reflected edges: within a count mean); at
    half, a texel spans four pixels and the mirror blurs, more off than at 1 but within a few
    counts (a lookup at the texture's own coordinates shows the wrong place: tens of counts)."""
    frame, resources, capacities, ref = smooth_frame
    gl = GL("osmesa")

    def error(s):
        r = gl.renderer(resources, 80, 60, 1, capacities=capacities, mirror=True, mirror_scale=s)
        try:
            return compare_to_reference(r.render(frame)[0].copy(), ref).classes["mirror"]
        finally:
            r.delete()

    at_one, scaled = error(1.0), error(scale)
    assert at_one.max_error <= 1
    assert at_one.pixel_mean < scaled.pixel_mean < (1.0 if scale > 1 else 4.0), (at_one, scaled)


def test_the_steps_reach_the_floors_program():
    """One refinement and three draw the polished floor apart; the same count twice, alike."""
    spec = SceneSpec(str(CONFIGS / "reflections.toml"), None, "40:41", (80, 60))
    frames, resources, capacities = scene_frames(spec, "auto", "exact", overrides=MIRROR_ONLY)
    gl = GL("osmesa")
    images = []
    for steps in (1, 3, 3):
        r = gl.renderer(resources, 80, 60, 1, capacities=capacities, mirror=True, mirror_steps=steps)
        try:
            images.append(r.render(frames[0])[0].copy())
        finally:
            r.delete()
    assert not np.array_equal(images[0], images[1]) and np.array_equal(images[1], images[2])
