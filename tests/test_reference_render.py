"""The GL renderer against the float64 reference on the game itself (docs/accuracy.md): the
default scene at 160 x 120, every method, 1 and 4 samples, both lighting models."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import ROOT

from dodgeshade.accuracy import scenes as s
from dodgeshade.accuracy.error_maps import TARGET_WITHIN_1, compare_errors
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.errors import UserError
from dodgeshade.frame.description import DirectionalLight
from dodgeshade.reference import raster
from dodgeshade.reference.render import ReferenceRenderer

# Frames 0, 40 and 80 of the golden script: the follow camera, then party mode (p at tick 150).
SCENE = SceneSpec(str(ROOT / "configs/default.toml"), str(ROOT / "tests/golden/inputs/default.inputs"), "0:120:40")


# The seed model on the game's own look; its equations meet every method in the hard cases.
@pytest.mark.parametrize(
    "shading, lighting",
    [("auto", "classic"), ("phong", "classic"), ("normalmap", "classic"), ("flat", "classic"), ("auto", "seed")],
)
def test_default_scene_meets_the_accuracy_target(shading, lighting):
    frames, resources, capacities = scene_frames(SCENE, shading, "exact", lighting)
    for samples in (1, 4):
        gl = GL().renderer(resources, 160, 120, samples, lighting, capacities)
        reference = ReferenceRenderer(resources, samples)
        try:
            for frame in frames:
                image = gl.render(frame)[0].copy()
                ref = reference.render(frame)
                c = compare_errors(image, ref.color, ref.edges)
                where = f"{shading}, {lighting}, frame {frame.index}, {samples} sample(s)"
                assert c.interior.pixels > 0.8 * 160 * 120, where
                assert c.interior.meets_target, (where, c.interior)
                # Same coverage rule: silhouette pixels differ only where one sample fell on the
                # other side of an edge through a vertex that float32 snapped differently.
                assert 1.0 - c.silhouette.over_1 >= TARGET_WITHIN_1, (where, c.silhouette)
        finally:
            gl.delete()


def test_fast_texture_filter_is_within_a_few_counts_but_not_the_target():
    """llvmpipe's 8-bit texture filtering, which the reference does not imitate: close, but
    the reason accuracy runs use render.texture_filter = "exact"."""
    frames, resources, capacities = scene_frames(SCENE, "normalmap", "fast")
    gl = GL().renderer(resources, 160, 120, 1, "classic", capacities)
    try:
        c = compare_errors(
            gl.render(frames[0])[0].copy(),
            *(lambda r: (r.color, r.edges))(ReferenceRenderer(resources, 1).render(frames[0])),
        )
    finally:
        gl.delete()
    # Measured (Mesa 22.3.6): max 2 counts but 0.13% of pixels off by 2, mean 0.11; "exact"
    # gives max 1, mean 2e-5 on the same frame. Missing the target is the claim; a max of 2 alone meets it.
    assert not c.interior.meets_target, c.interior
    assert c.interior.max_error <= 6
    assert 0.05 < c.interior.mean_error < 0.3, c.interior


def test_nan_and_infinity_in_a_frame_are_refused_by_both_renderers_before_drawing():
    quad = s.quad("quad", (0.0, 0.0, -3.0), (0, 0, 1))
    res = s.resources({"quad": quad})
    good = s.frame([s.draw("quad", "phong")])
    bad_model = np.eye(4)
    bad_model[1, 3] = np.nan
    cases = {
        "model matrices": s.frame([s.draw("quad", "phong", bad_model)]),
        "projection": replace(good, projection=np.where(np.eye(4) > 0, np.inf, good.projection)),
        "point light 1's position": s.frame(
            [s.draw("quad", "phong")], points=(s.PointLight((np.inf, 0, 0), (1, 1, 1), (1, 0, 0)), s.OFF)
        ),
        "directional light's colour": s.frame(
            [s.draw("quad", "phong")], directional=DirectionalLight((0, 0, 1), (np.nan, 0, 0))
        ),
        "singular": s.frame([s.draw("quad", "phong", np.diag([1.0, 0.0, 1.0, 1.0]))]),
        "attenuation": s.frame(
            [s.draw("quad", "phong")], points=(s.PointLight((0, 0, 0), (1, 1, 1), (0.0, 0.0, 1.0)), s.OFF)
        ),
    }
    gl = GL().renderer(res, good.width, good.height, 1)
    try:
        assert gl.render(good)[0].any()
        for what, frame in cases.items():
            for render in (gl.render, ReferenceRenderer(res).render):
                with pytest.raises(UserError) as caught:
                    render(frame)
                text = str(caught.value)
                assert text.startswith("frame 0: ") and ("NaN" in text or "singular" in text or "kc must" in text), text
                assert what.split()[0] in text or what == "singular", text
    finally:
        gl.delete()


def test_edges_through_pixel_centres_cover_each_centre_once():
    """The top-left rule on a square of two triangles whose every edge runs through pixel
    centres: the left and bottom edges' centres are in, the right and top ones out, and the
    diagonal's belong to exactly one triangle (the lower one, whose diagonal is a left edge).
    Checked on the rasteriser's fragments, before depth picks one winner per pixel."""

    def clip(x, y):
        return [x / 16 * 2 - 1, y / 16 * 2 - 1, 0.0, 1.0]

    corners = [clip(2.5, 2.5), clip(6.5, 2.5), clip(6.5, 6.5), clip(2.5, 6.5)]
    tris = raster.Triangles(
        np.array([[corners[0], corners[1], corners[2]], [corners[0], corners[2], corners[3]]]), np.array([True, True])
    )
    ids, v = raster.coverage_triangles(tris, 16, 16)
    t, px, py, p = raster.rasterise(ids, v, 16, 16, probes=((0.5, 0.5),))
    fragments = sorted(zip(px.tolist(), py.tolist(), t.tolist()))
    # x = 6.5 and y = 6.5 are left out; on the diagonal (x == y) only triangle 0 covers.
    assert fragments == [(x, y, 0 if x >= y else 1) for x in range(2, 6) for y in range(2, 6)]
    assert (p == 0).all()


def test_a_wall_at_the_far_plane_differs_only_on_pixels_marked_as_its_outline():
    """A wall facing the eye within 0.012 radians of the far plane (near 0.001): its depth spans
    a few 24-bit steps either side of the cleared 1.0, where GL's float32 depth and clipping
    round either way (the search's far-cut case). GL draws some samples there that the
    reference does not and leaves out others; the reference marks every such pixel as a
    silhouette pixel (raster.FAR_BAND), and agrees exactly everywhere else."""
    import math

    import gl_helpers as g

    from dodgeshade.frame.description import perspective

    res = g.resources({"quad": g.quad(size=4.0)})
    differ = outline = 0
    for samples in (1, 4):
        gl = g.renderer(res, 64, 48, samples=samples, methods=("unlit",))
        reference = ReferenceRenderer(res, samples)
        try:
            for k, far in enumerate(np.linspace(1.999, 2.001, 12)):
                a = 0.004 * (1 + k % 3)
                yaw = np.array(
                    [[math.cos(a), 0, math.sin(a), 0], [0, 1, 0, 0], [-math.sin(a), 0, math.cos(a), 0], [0, 0, 0, 1]]
                )
                wall = g.draw("quad", "unlit", g.translate(0.0, 0.0, -2.0) @ yaw, g.material(diffuse=(1.0, 1.0, 1.0)))
                frame = replace(
                    g.frame([wall], width=64, height=48),
                    projection=perspective(math.radians(40.0), 64 / 48, 0.001, float(far)),
                )
                image, ref = gl.render(frame)[0].copy(), reference.render(frame)
                off = (image != ref.color).any(axis=2)
                assert not (off & ~ref.edges).any(), (samples, far, np.argwhere(off & ~ref.edges))
                assert (~ref.edges).sum() > 500  # most of the wall is interior
                differ, outline = differ + off.sum(), outline + ref.edges.sum()
        finally:
            gl.delete()
    assert differ > 100  # GL's rounding at the far plane is real: without the marks, interior errors
