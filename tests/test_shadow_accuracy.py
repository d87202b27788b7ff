"""GL's shadows on the game itself (docs/accuracy.md, "Shadows"): the default scene with
[shadows] enabled at 160 x 120, frames 0 (the follow camera) and 80 (party mode: the wobble in
the shadow pass). Against exact shadow rays, the judge: away from shadow edges the frames are
the exact ones. Against the reference imitating the maps (the tool that finds which GL step
differs), each method within the target."""

import numpy as np
import pytest
from conftest import ROOT

from dodgeshade.accuracy.error_maps import TARGET_WITHIN_1, beyond, compare_shadows, error_map, metrics
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.reference.render import ReferenceRenderer

SCENE = SceneSpec(str(ROOT / "configs/default.toml"), str(ROOT / "tests/golden/inputs/default.inputs"), "0:120:80")
# The config's defaults (filter none since the GL branch measured its frame rate), and PCF 3.
SHADOWS = {"none": {"shadows": {"enabled": True}}, "pcf": {"shadows": {"enabled": True, "filter": "pcf"}}}
# A shadow-edge pixel may see one tap compare the other way in GL's float32: the whole of a
# light's term with no filter, 1/9 of it with PCF 3. Measured (Mesa 22.3.6): no filter, up to 5
# counts on 2.5% of the shadow-edge pixels (6% in frame 0), where the sun's term is weak
# (surfaces nearly edge-on to it, whose comparisons are near ties); PCF 3, 2 counts on 0.13%.
SHADOW_EDGE = {"none": (6, 0.08), "pcf": (2, 0.01)}


@pytest.mark.parametrize(
    "shading, samples, filter",
    [
        ("auto", 1, "none"),
        ("auto", 4, "none"),
        ("phong", 4, "none"),
        ("flat", 4, "none"),
        ("auto", 1, "pcf"),
        ("normalmap", 4, "pcf"),
    ],
)
def test_gl_shadows_meet_the_target_against_the_imitating_reference(shading, samples, filter):
    frames, resources, capacities = scene_frames(SCENE, shading, "exact", overrides=SHADOWS[filter])
    assert [f.index for f in frames] == [0, 80] and all(f.shadows is not None for f in frames)
    assert frames[0].shadows.settings.filter == filter
    gl = GL().renderer(resources, 160, 120, samples, "classic", capacities, frames[0].shadows.settings)
    reference = ReferenceRenderer(resources, samples, shadows="imitate")
    try:
        for frame in frames:
            image = gl.render(frame)[0].copy()
            check_imitated(
                image, reference.render(frame), filter, f"{shading}, {filter}, frame {frame.index}, {samples} sample(s)"
            )
    finally:
        gl.delete()


def check_imitated(image, ref, filter, where):
    """GL's frame against the imitating reference's (also scripts/mutate-glsl's oracle)."""
    worst, share = SHADOW_EDGE[filter]
    assert (ref.lit < 1.0).any(axis=-1).mean() > 0.1, "a shadowed frame with hardly a shadow"
    c = compare_shadows(image, ref.color, ref.edges, ref.shadow_edges)
    assert c.interior.pixels > 0.5 * 160 * 120, where
    assert c.interior.meets_target, (where, c.interior)
    assert c.shadow_edge.max_error <= worst and c.shadow_edge.over_1 <= share, (where, c.shadow_edge)
    # Silhouettes as without shadows, but for those that are shadow edges too (held as those).
    plain = metrics(image, ref.color, ref.edges & ~ref.shadow_edges)
    assert 1.0 - plain.over_1 >= TARGET_WITHIN_1 and c.silhouette.max_error <= worst, (where, c.silhouette)
    assert np.isfinite(ref.exact).all()


@pytest.mark.parametrize("samples, filter", [(1, "none"), (4, "pcf")])
def test_gl_shadows_are_the_exact_ones_away_from_shadow_edges(samples, filter):
    """Against exact shadows the maps' texels move a shadow's edge by up to a pixel or two, so
    pixels near an exact shadow edge or silhouette may flip; beyond 2 pixels of every one, GL
    is within 3 counts and over 1 count on at most 0.05% of them. Measured (Mesa 22.3.6): at most
    1 count on 9,000 - 14,000 such pixels a frame (before exact rays along their receiver's
    surface were marked uncertain, 4 pixels at up to 3 counts in frame 0). (The interior class
    against exact, with the texel band: max 1, but 3 counts on 0.015% with pcf in the party
    frame 80; docs/shadows.md, "Accuracy".) A leak (light where exact rays find a caster) is far
    from every edge, and fails this."""
    frames, resources, capacities = scene_frames(SCENE, "auto", "exact", overrides=SHADOWS[filter])
    gl = GL().renderer(resources, 160, 120, samples, "classic", capacities, frames[0].shadows.settings)
    exact = ReferenceRenderer(resources, samples, shadows="exact")
    try:
        for frame in frames:
            image = gl.render(frame)[0].copy()
            check_exact(image, exact.render(frame), f"{filter}, frame {frame.index}, {samples} sample(s)")
    finally:
        gl.delete()


def check_exact(image, ref, where):
    """GL's frame against exact shadow rays, away from every edge (also scripts/mutate-glsl's oracle)."""
    assert (ref.lit < 1.0).any(axis=-1).mean() > 0.1, "a shadowed frame with hardly a shadow"
    away = beyond(ref.edges | ref.shadow_edges, 2)
    errors = error_map(image, ref.color)[away]
    assert away.sum() > 0.4 * 160 * 120, where
    assert errors.max() <= 3 and (errors > 1).mean() <= 0.0005, (where, errors.max(), (errors > 1).sum())
