"""GL's chrome and glass against the exact reference (docs/reflections.md, "Chrome and glass:
study"): the bundled `reflections` config's curved pixels whose answer is certain within the
stated bound (accuracy/curved_study.py: CURVED_BOUND) on OSMesa and on EGL, the uncertain ones
reported apart; the mip-mapped cube's error not growing with its face size; and the curved hard
cases (accuracy/hardcases.py: curved_cases) within CURVED_HARD_BOUND."""

from __future__ import annotations

import numpy as np
import pytest

from dodgeshade.accuracy.curved_study import CURVED_BOUND, CURVED_HARD_BOUND, SIZE, with_faces
from dodgeshade.accuracy.error_maps import error_map
from dodgeshade.accuracy.hardcases import curved_cases
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.config import load_config
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.package_data import bundled_config
from dodgeshade.reference.render import ReferenceRenderer

FRAMES = (40, 120)  # the chrome player in both, the glass enemy at 120
DOCS = __import__("pathlib").Path(__file__).parent.parent / "docs" / "reflections.md"


@pytest.fixture(scope="module")
def scene():
    """The frames, their resources and capacities, and the exact reference of each (rendered once)."""
    spec = SceneSpec(str(bundled_config("reflections")), "", f"{FRAMES[0]}:{FRAMES[-1] + 1}", SIZE)
    frames, resources, capacities = scene_frames(spec, "auto", "exact")
    frames = [f for f in frames if f.index in FRAMES]
    reference = ReferenceRenderer(resources, 1, shadows="exact")
    return frames, resources, capacities, [reference.render(f) for f in frames]


def curved_errors(image, exact) -> tuple[np.ndarray, np.ndarray]:
    """GL's error (counts) on the exact image's certain and uncertain curved pixels."""
    error = error_map(image, exact.color)
    return error[exact.curved & ~exact.curved_edges], error[exact.curved & exact.curved_edges]


def gl_for(scene, platform="osmesa", lookup=None):
    from dodgeshade.render.gl_renderer import GLRenderer

    _, resources, capacities, _ = scene
    builder = FrameBuilder(load_config(bundled_config("reflections")), resources, *SIZE)
    methods = builder.methods(True)
    return GLRenderer(
        resources, *SIZE, samples=1, platform=platform, methods=methods, capacities=capacities, curved_lookup=lookup
    )


@pytest.mark.parametrize("platform", ["osmesa", "egl"])
def test_the_bundled_chrome_and_glass_are_within_the_stated_bound_of_exact_rays(platform, scene, record_property):
    """Frames 40 and 120 of the autopilot at the study's size, 1 sample: GL's curved pixels whose
    exact answer is certain within CURVED_BOUND counts mean of the exact reference, on each
    platform; the uncertain ones are reported apart (their mean, as a test property)."""
    frames, _, _, exact = scene
    gl = gl_for(scene, platform)
    try:
        for frame, ref in zip(frames, exact):
            assert frame.curved, frame.index
            certain, uncertain = curved_errors(gl.render(frame)[0], ref)
            assert certain.size > 50 and uncertain.size > 0, frame.index
            assert certain.mean() <= CURVED_BOUND, (frame.index, certain.mean())
            record_property(f"uncertain mean, frame {frame.index}", float(uncertain.mean()))
    finally:
        gl.delete()


def test_the_mip_mapped_cube_keeps_its_error_as_its_faces_grow(scene):
    """Frame 40: without a mip chain the cube's faces draw the stones finer than the exact rays'
    footprint, so the error grows from faces of 32 to 256; read at the footprint's level it does not."""
    from dodgeshade.render.curved_pass import CurvedLookup

    frames, _, _, exact = scene
    means = {}
    for mip in ("", "reflected"):
        gl = gl_for(scene, lookup=CurvedLookup(mip=mip))
        try:
            for face in (32, 256):
                certain, _ = curved_errors(gl.render(with_faces(frames[0], face))[0], exact[0])
                means[mip, face] = certain.mean()
        finally:
            gl.delete()
    assert means["", 256] - means["", 32] > 2.0, means
    assert abs(means["reflected", 256] - means["reflected", 32]) < 1.0, means
    assert means["reflected", 256] < means["", 256] - 2.0, means


def test_the_docs_state_the_bounds():
    text = " ".join(DOCS.read_text().split())
    assert f"within {CURVED_BOUND:g} counts mean" in text
    assert f"within {CURVED_HARD_BOUND:g} counts mean" in text


CASES = {case.name: case for case in curved_cases()}
WALL = "curved: reflectors inside a wall cell"


def case_errors(name: str):
    frame, resources = CASES[name].build("exact")
    exact = ReferenceRenderer(resources, 1, shadows="exact").render(frame)
    return exact, GL("osmesa").image(frame, resources, 1)


def test_glass_of_index_one_equals_exact_in_eight_bits():
    """T = 1, n = 1: the object vanishes in both, so GL's curved pixels are the exact ones."""
    exact, image = case_errors("curved: glass of index 1")
    assert exact.curved.sum() > 200
    assert np.array_equal(image[exact.curved], exact.color[exact.curved])


@pytest.mark.parametrize("name", ["curved: total internal reflection", "curved: the eye inside a refractor", WALL])
def test_a_curved_hard_case_is_within_the_stated_bound(name, record_property):
    """The certain curved pixels within CURVED_HARD_BOUND counts mean of exact; the uncertain
    ones reported apart. The reflectors half inside a wall cell meet it because the cube faces
    draw back faces: a ray leaving the glass inside the wall meets the wall's inside, as the exact
    ray does."""
    exact, image = case_errors(name)
    certain, uncertain = curved_errors(image, exact)
    assert certain.size > 100 and uncertain.size > 0
    assert certain.mean() <= CURVED_HARD_BOUND, (name, certain.mean(), uncertain.mean())
    record_property("uncertain mean", float(uncertain.mean()))


def test_the_study_grid_varies_each_setting_once_around_the_default():
    from dodgeshade.accuracy import curved_study as study

    rows = study.settings({"faces": study.FACES, "marches": study.MARCHES, "mips": study.MIPS})
    keys = [(r["face"], tuple(r["march"]), r["mip"], r["back_faces"]) for r in rows]
    assert len(keys) == len(set(keys)) == len(study.FACES) * 4 + 2 * 4 + 4
    default = (study.CURVED_MARCH, study.CURVED_STEPS)
    assert {(f, m) for f, d, m, b in keys if d == default and b} == {(f, m) for f in study.FACES for m in study.MIPS}
    assert {d for _, d, _, _ in keys} == set(study.MARCHES)


def test_every_march_reaches_as_far_and_each_mip_mode_compiles_its_own_defines():
    from dodgeshade.render.curved_pass import CURVED_REACH, CURVED_T0, MIP_MODES, CurvedLookup

    for march in (12, 18, 24):
        growth = float(next(d for d in CurvedLookup(march=march).defines() if d.startswith("CURVED_GROWTH")).split()[1])
        assert CURVED_T0 * (2.0 ** (growth * march) - 1.0) == pytest.approx(CURVED_REACH)
    assert len({CurvedLookup(mip=m).defines() for m in MIP_MODES}) == len(MIP_MODES)


def test_the_committed_studys_fronts_hold_no_dominated_setting():
    import json

    from dodgeshade.accuracy.shadow_study import pareto
    from dodgeshade.doc_tables import CURVED_RECORD

    points = json.loads(CURVED_RECORD.read_text())["points"]
    for side in ("certain", "uncertain"):
        for p in pareto(points, side):
            assert not any(q["ms"] < p["ms"] and q[side]["mean_error"] < p[side]["mean_error"] for q in points)


def test_with_faces_scales_the_rules_size_or_fixes_it():
    from dataclasses import dataclass

    from dodgeshade.frame.curved import CurvedSurface

    @dataclass(frozen=True)
    class Frame:
        curved: tuple

    frame = Frame(
        tuple(CurvedSurface(0, i, (0.0, 0.0, 0.0), 1.0, 0.5, 0.0, 1.0, face) for i, face in enumerate((16, 64)))
    )
    assert [s.face for s in with_faces(frame, 2.0).curved] == [2 * s.face for s in frame.curved]
    assert [s.face for s in with_faces(frame, 128).curved] == [128] * len(frame.curved)
