"""GL's shadows on the game itself against the float64 reference imitating its maps
(docs/accuracy.md, "Shadows"): the default scene with [shadows] enabled at 160 x 120, frames 0
(the follow camera) and 80 (party mode: the wobble in the shadow pass), each method."""

import numpy as np
import pytest
from conftest import ROOT

from dodgeshade.accuracy.error_maps import TARGET_WITHIN_1, compare_shadows
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.reference.render import ReferenceRenderer

SCENE = SceneSpec(str(ROOT / "configs/default.toml"), str(ROOT / "tests/golden/inputs/default.inputs"), "0:120:80")
SHADOWS = {"shadows": {"enabled": True}}


@pytest.mark.parametrize("shading, samples", [("auto", 1), ("auto", 4), ("phong", 4), ("normalmap", 1), ("flat", 4)])
def test_gl_shadows_meet_the_target_against_the_imitating_reference(shading, samples):
    frames, resources, capacities = scene_frames(SCENE, shading, "exact", overrides=SHADOWS)
    assert [f.index for f in frames] == [0, 80] and all(f.shadows is not None for f in frames)
    gl = GL().renderer(resources, 160, 120, samples, "classic", capacities, frames[0].shadows.settings)
    reference = ReferenceRenderer(resources, samples, shadows="imitate")
    try:
        for frame in frames:
            image = gl.render(frame)[0].copy()
            ref = reference.render(frame)
            assert (ref.lit < 1.0).any(axis=-1).mean() > 0.1, "a shadowed frame with hardly a shadow"
            c = compare_shadows(image, ref.color, ref.edges, ref.shadow_edges)
            where = f"{shading}, frame {frame.index}, {samples} sample(s)"
            assert c.interior.pixels > 0.5 * 160 * 120, where
            assert c.interior.meets_target, (where, c.interior)
            # Measured (Mesa 22.3.6): shadow-edge pixels at most 2 counts, 0.4% over 1 (normal-mapped
            # frame 0, where a PCF tap's float32 comparison flips); silhouettes at most 1 count.
            assert c.shadow_edge.max_error <= 2 and c.shadow_edge.over_1 <= 0.01, (where, c.shadow_edge)
            assert 1.0 - c.silhouette.over_1 >= TARGET_WITHIN_1, (where, c.silhouette)
            assert np.isfinite(ref.exact).all()
    finally:
        gl.delete()
