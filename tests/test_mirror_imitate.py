"""The imitating mirror (reference/mirror_imitate.py: GL's pass reproduced, its texture drawn by
the reference's rasteriser): a tool for finding which step differs, so it must be GL's picture:
closer to GL than exact rays are on exact's uncertain pixels (where the mirror texture cannot
show what the rays meet), and within a count of GL on every mirror pixel, smooth and polished.
Exact rays stay the judge (tests/test_reflections.py)."""

import numpy as np
import pytest
from conftest import CONFIGS, ROOT

from dodgeshade.accuracy.hardcases import merged_overrides
from dodgeshade.accuracy.mirror_study import MIRROR_ONLY
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.errors import UserError
from dodgeshade.reference.render import ReferenceRenderer

INPUTS = str(ROOT / "tests/golden/inputs/default.inputs")
FLOORS = {"polished": None, "smooth": {"materials": {"floor": {"reflectivity": 1.0, "normal_map": ""}}}}


@pytest.mark.parametrize("floor", list(FLOORS))
def test_the_imitation_is_gls_mirror_and_closer_to_gl_than_exact_rays_where_they_are_uncertain(floor):
    spec = SceneSpec(str(CONFIGS / "reflections.toml"), INPUTS, "0:81:40", (80, 60))
    frames, resources, capacities = scene_frames(
        spec, "auto", "exact", overrides=merged_overrides(FLOORS[floor] or {}, MIRROR_ONLY)
    )
    renderer = GL("osmesa").renderer(resources, 80, 60, 1, capacities=capacities, mirror=True)
    far_apart = 0
    try:
        for frame in frames:
            image = renderer.render(frame)[0].astype(int)
            exact = ReferenceRenderer(resources, 1).render(frame)
            imitated = ReferenceRenderer(resources, 1, mirror="imitate").render(frame)
            assert np.array_equal(imitated.mirror, exact.mirror)  # the same floor fragments
            to_exact = np.abs(image - exact.color.astype(int)).max(-1)
            to_imitation = np.abs(image - imitated.color.astype(int)).max(-1)
            mirror = exact.mirror & ~exact.edges
            uncertain = mirror & exact.mirror_edges
            assert uncertain.sum() > 20, frame.index
            assert to_imitation[mirror].max() <= 1, (frame.index, to_imitation[mirror].max())
            assert to_imitation[uncertain].mean() <= to_exact[uncertain].mean(), frame.index
            far_apart += to_exact[uncertain].mean() > to_imitation[uncertain].mean() + 0.1
    finally:
        renderer.delete()
    # polished: where exact rays and the texture disagree, the imitation sides with GL (at 80 x 60
    # the smooth mirror's texture shows what exact rays meet, so both agree with GL there)
    assert far_apart >= (1 if floor == "polished" else 0)


def test_an_unknown_mirror_mode_is_refused():
    with pytest.raises(UserError, match="'exact' or 'imitate'"):
        ReferenceRenderer(None, 1, mirror="cube")
