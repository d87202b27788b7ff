"""GL's chrome and glass against the exact reference (docs/reflections.md, "Chrome and glass:
study"): the bundled `reflections` config's curved pixels whose answer is certain within the
stated bound (accuracy/curved_study.py: CURVED_BOUND) on OSMesa and on EGL, the uncertain ones
reported apart; and the curved hard cases (accuracy/hardcases.py: curved_cases)."""

from __future__ import annotations

import numpy as np
import pytest

from dodgeshade.accuracy.curved_study import CURVED_BOUND, SIZE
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


@pytest.mark.parametrize("platform", ["osmesa", "egl"])
def test_the_bundled_chrome_and_glass_are_within_the_stated_bound_of_exact_rays(platform, scene, record_property):
    """Frames 40 and 120 of the autopilot at the study's size, 1 sample: GL's curved pixels whose
    exact answer is certain within CURVED_BOUND counts mean of the exact reference, on each
    platform; the uncertain ones are reported apart (their mean, as a test property)."""
    from dodgeshade.render.gl_renderer import GLRenderer

    frames, resources, capacities, exact = scene
    builder = FrameBuilder(load_config(bundled_config("reflections")), resources, *SIZE)
    gl = GLRenderer(
        resources, *SIZE, samples=1, platform=platform, methods=builder.methods(True), capacities=capacities
    )
    try:
        for frame, ref in zip(frames, exact):
            assert frame.curved, frame.index
            certain, uncertain = curved_errors(gl.render(frame)[0], ref)
            assert certain.size > 200 and uncertain.size > 0, frame.index
            assert certain.mean() <= CURVED_BOUND, (frame.index, certain.mean())
            record_property(f"uncertain mean, frame {frame.index}", float(uncertain.mean()))
    finally:
        gl.delete()


def test_the_docs_state_the_bound():
    assert f"within {CURVED_BOUND:g} counts mean" in DOCS.read_text()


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


@pytest.mark.parametrize(
    "name",
    [
        "curved: total internal reflection",
        "curved: the eye inside a refractor",
        pytest.param(
            WALL,
            marks=pytest.mark.xfail(
                strict=True,
                reason="missed: the cube maps' centre lies inside the wall, so they show the wall's inside "
                "(docs/reflections.md, 'Chrome and glass: study')",
            ),
        ),
    ],
)
def test_a_curved_hard_case_is_within_the_stated_bound(name):
    """The certain curved pixels within CURVED_BOUND counts mean of exact, every pixel finite
    (8 bits); the reflectors half inside a wall cell are a stated miss (strict: it fails once fixed)."""
    exact, image = case_errors(name)
    certain, uncertain = curved_errors(image, exact)
    assert certain.size > 100 and uncertain.size > 0
    assert certain.mean() <= CURVED_BOUND, (name, certain.mean(), uncertain.mean())
