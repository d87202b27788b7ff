"""The float64 reference's shadows (dodgeshade.reference.shadows, docs/shadows.md "Reference"):
exact shadow rays against analytic answers, the imitated maps against the contract, the
shadow-edge classification, and the shading they feed. No GL here."""

from dataclasses import replace

import numpy as np
import pytest

from dodgeshade.accuracy import scenes as s
from dodgeshade.errors import UserError
from dodgeshade.frame.description import DirectionalLight, PointLight
from dodgeshade.frame.shadows import FrameShadows, ShadowMap
from dodgeshade.reference import shadows as sh
from dodgeshade.reference.render import ReferenceRenderer, wobbled

SUN = DirectionalLight(s.unit((0.4, 1.0, 0.3)), (0.8, 0.8, 0.8))
LAMP = PointLight((1.0, 1.5, 0.5), (0.6, 0.5, 0.4), (1.0, 0.1, 0.05))
BOX = ((-2.0, 0.0, -2.0), (2.0, 1.5, 2.0))
CENTRE, RADIUS = np.array([0.0, 0.8, 0.0]), 0.5


def ball_scene(method="phong", settings=None, width=96, height=72, points=(LAMP, s.OFF)):
    floor = s.quad("floor", (0, 0, 0), (0, 1, 0), size=4.0)
    sphere = s.uv_sphere("sphere", 32, 16)
    model = s.translate(*CENTRE) @ np.diag([RADIUS, RADIUS, RADIUS, 1.0])
    draws = [s.draw("floor", method, None, s.material()), s.draw("sphere", method, model, s.material())]
    f = s.frame(draws, width=width, height=height, eye=(0, 4, 3), target=(0, 0, 0), directional=SUN, points=points)
    return s.with_shadows(f, *BOX, settings), s.resources({"floor": floor, "sphere": sphere})


def floor_points(n=41):
    x, z = np.meshgrid(np.linspace(-1.9, 1.9, n), np.linspace(-1.9, 1.9, n))
    p = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    return p, np.tile([0.0, 1.0, 0.0], (len(p), 1))


def ray_to_centre(p, direction):
    """Distance from the ball's centre to the rays p + t d, t >= 0."""
    t = np.maximum(np.einsum("ij,ij->i", CENTRE - p, direction), 0.0)
    return np.linalg.norm(p + t[:, None] * direction - CENTRE, axis=1)


def test_exact_rays_shadow_the_floor_where_the_analytic_ball_does():
    frame, resources = ball_scene()
    c = sh.casters(frame, resources, wobbled)
    p, n = floor_points()
    lit = sh.exact_lit(frame, c, p, n, np.full(len(p), -1))
    # The 32 x 16 ball lies between radius 0.5 cos(pi/16) and 0.5: test away from that band.
    sun = ray_to_centre(p, np.tile(SUN.direction, (len(p), 1)))
    to_lamp = np.asarray(LAMP.position) - p
    lamp = ray_to_centre(p, to_lamp / np.linalg.norm(to_lamp, axis=1, keepdims=True))
    for k, distance in ((0, sun), (1, lamp)):
        inside, outside = distance < 0.45, distance > 0.501
        assert inside.sum() > 10 and outside.sum() > 100
        assert (lit[inside, k] == 0.0).all() and (lit[outside, k] == 1.0).all()
    assert (lit[:, 2] == 1.0).all()  # the black light shadows nothing


def test_a_point_light_is_shadowed_only_by_what_lies_before_it():
    # A plate at y = 1 over the origin; the lamp above it, below it, and in its very plane.
    plate = s.quad("plate", (0, 0, 0), (0, 1, 0), size=0.5)
    resources = s.resources({"plate": plate})
    p, n = np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    for lamp_y, expected in ((1.5, 0.0), (0.5, 1.0), (1.0, 1.0)):
        lamp = PointLight((0.0, lamp_y, 0.0), (1, 1, 1), (1, 0, 0))
        draws = [s.draw("plate", "phong", s.translate(0, 1.0, 0))]
        f = s.with_shadows(s.frame(draws, directional=SUN, points=(lamp, s.OFF)), *BOX)
        lit = sh.exact_lit(f, sh.casters(f, resources, wobbled), p, n, np.array([-1]))
        assert lit[0, 1] == expected, lamp_y


def test_a_receiver_never_shadows_itself_even_at_grazing_light():
    # The floor casts and receives; the sun 1 degree above its plane: not one point of it in shadow.
    grazing = DirectionalLight(s.unit((1.0, np.tan(np.radians(1.0)), 0.2)), (0.9, 0.9, 0.9))
    floor = s.uv_sphere("unused", 4, 3)  # a second mesh the frame does not draw
    quad = s.quad("floor", (0, 0, 0), (0, 1, 0), size=4.0)
    f = s.frame([s.draw("floor", "phong")], eye=(0, 4, 3), target=(0, 0, 0), directional=grazing)
    f = s.with_shadows(f, *BOX)
    image = ReferenceRenderer(s.resources({"floor": quad, "unused": floor}), shadows="exact").render(f)
    seen = image.visible[..., 0] >= 0
    assert seen.sum() > 1000 and (image.lit[seen] == 1.0).all()


def test_the_wobble_moves_the_exact_shadow():
    frame, resources = ball_scene()
    p, n = floor_points(81)
    still = sh.exact_lit(frame, sh.casters(frame, resources, wobbled), p, n, np.full(len(p), -1))
    swaying = replace(frame, draws=tuple(replace(d, wobble=0.4) for d in frame.draws), wobble_phase=0.3)
    moved = sh.exact_lit(swaying, sh.casters(swaying, resources, wobbled), p, n, np.full(len(p), -1))
    assert (still[:, 0] != moved[:, 0]).sum() > 20


def sun_frame(draws, size, direction=(0.0, 1.0, 0.0)):
    f = s.frame(draws, directional=DirectionalLight(direction, (1, 1, 1)))
    return s.with_shadows(f, *BOX, s.shadow_settings(map_size=size, filter="none"))


def test_an_imitated_map_holds_the_least_depth_of_both_faces_at_texel_centres():
    # Two squares seen by a sun straight above: one facing up at y = 1, one facing down (a
    # back face to the light) at y = 0.5 and wider. Each texel holds the nearer, 1 where none is.
    up = s.quad("up", (0, 1.0, 0), (0, 1, 0), size=1.0)
    down = s.quad("down", (0, 0.5, 0), (0, -1, 0), size=2.0)
    resources = s.resources({"up": up, "down": down})
    f = sun_frame([s.draw("up", "phong"), s.draw("down", "phong")], 64)
    smap = f.shadows.directional
    depths = sh.MapDepths(smap, sh.casters(f, resources, wobbled))
    i, j = np.meshgrid(np.arange(64), np.arange(64))
    z = depths.at(i.ravel(), j.ravel())
    # Expected: the texel centre's world point on each square, through the map's inverse.
    inverse = np.linalg.inv(smap.projection @ smap.view)
    ndc = np.stack([(i.ravel() + 0.5) / 32 - 1, (j.ravel() + 0.5) / 32 - 1], axis=1)
    world = np.c_[ndc, np.zeros(len(ndc)), np.ones(len(ndc))] @ inverse.T
    for y, half, expected_hits in ((1.0, 0.5, "up"), (0.5, 1.0, "down")):
        point = np.c_[world[:, 0], np.full(len(world), y), world[:, 2], np.ones(len(world))]
        zw = 0.5 * (point @ (smap.projection @ smap.view).T)[:, 2] + 0.5
        inside = (np.abs(world[:, 0]) < half - 0.05) & (np.abs(world[:, 2]) < half - 0.05)
        if expected_hits == "up":
            assert np.allclose(z[inside], zw[inside], atol=1e-12, rtol=0)
        else:
            ring = inside & ~((np.abs(world[:, 0]) < 0.55) & (np.abs(world[:, 2]) < 0.55))
            assert ring.sum() > 50 and np.allclose(z[ring], zw[ring], atol=1e-12, rtol=0)
    far = (np.abs(world[:, 0]) > 1.05) | (np.abs(world[:, 2]) > 1.05)
    assert far.sum() > 50 and (z[far] == 1.0).all()


def test_an_imitated_map_takes_only_the_front_face_of_a_front_only_part():
    # The squares above, each front-only: the one facing up (towards the sun) is kept, the one
    # facing down is a back face to the map and is left out, so its ring of texels holds 1.
    up = s.quad("up", (0, 1.0, 0), (0, 1, 0), size=1.0)
    down = s.quad("down", (0, 0.5, 0), (0, -1, 0), size=2.0)
    resources = s.resources({"up": up, "down": down})

    def depths(front_only):
        f = sun_frame([s.draw(name, "phong", shadow_front_only=front_only) for name in ("up", "down")], 64)
        i, j = np.meshgrid(np.arange(64), np.arange(64))
        return sh.MapDepths(f.shadows.directional, sh.casters(f, resources, wobbled)).at(i.ravel(), j.ravel())

    z, z_both = depths((True,)), depths(())
    only_down = (z_both < 1.0) & (z_both > z_both.min() + 1e-9) & (z == 1.0)
    assert only_down.sum() > 50, "the back-facing square is still in the map"
    kept = z < 1.0
    assert kept.sum() > 50 and np.array_equal(z[kept], z_both[kept])  # the front-facing one, unchanged


def test_map_queries_are_the_same_in_any_order_and_size_one_works():
    frame, resources = ball_scene(settings=s.shadow_settings(map_size=1))
    c = sh.casters(frame, resources, wobbled)
    one = sh.MapDepths(frame.shadows.directional, c)
    assert one.at(np.array([0]), np.array([0]))[0] < 1.0  # the floor covers the single texel's centre
    big, _ = ball_scene(settings=s.shadow_settings(map_size=200))
    a, b = sh.MapDepths(big.shadows.directional, c), sh.MapDepths(big.shadows.directional, c)
    i, j = np.arange(0, 200, 3), np.arange(199, -1, -3)
    forward = a.at(i, j)
    assert np.array_equal(b.at(i[::-1], j[::-1])[::-1], forward) and np.array_equal(a.at(i, j), forward)


@pytest.mark.parametrize("kernel", [1, 3, 5])
def test_pcf_averages_k_squared_taps(kernel):
    settings = s.shadow_settings(map_size=128, filter="pcf" if kernel > 1 else "none", pcf_kernel=kernel)
    frame, resources = ball_scene(settings=settings)
    p, n = floor_points(81)
    lit, _ = sh.Imitation(frame, sh.casters(frame, resources, wobbled)).lit(p, n, np.zeros(len(p), bool))
    steps = lit[:, :2] * kernel * kernel
    assert np.allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    partial = (lit[:, 0] > 0) & (lit[:, 0] < 1)
    assert (partial.sum() > 0) == (kernel > 1)


def test_imitation_agrees_with_the_exact_rays_away_from_shadow_edges():
    settings = s.shadow_settings(map_size=1024, filter="none", bias_slope=1.0)
    frame, resources = ball_scene(settings=settings)
    exact = ReferenceRenderer(resources, shadows="exact").render(frame)
    imitated = ReferenceRenderer(resources, shadows="imitate").render(frame)
    calm = ~(exact.shadow_edges | imitated.shadow_edges | exact.edges)
    assert calm.sum() > 0.5 * calm.size
    agree = (exact.lit[calm] == imitated.lit[calm]).all(axis=-1).mean()
    assert agree > 0.99, agree
    assert (exact.lit[calm, 0] == 0).sum() > 50  # there is a shadow to agree on (82 pixels here)


def test_shadow_edges_follow_the_shadow_and_uncertain_taps():
    frame, resources = ball_scene(settings=s.shadow_settings(map_size=512, filter="none", bias_slope=1.0))
    image = ReferenceRenderer(resources, shadows="exact").render(frame)
    lit = image.lit[..., 0]
    boundary = np.zeros(lit.shape, bool)
    boundary[1:] |= lit[1:] != lit[:-1]
    boundary[:-1] |= lit[1:] != lit[:-1]
    assert boundary.sum() > 20 and (image.shadow_edges >= boundary).all()
    assert image.shadow_edges.mean() < 0.2
    # No bias at all: the floor's taps compare with its own depth, so nearly all of it is uncertain.
    unbiased = s.shadow_settings(map_size=512, filter="none", bias_constant=0.0, bias_slope=0.0)
    frame, resources = ball_scene(settings=unbiased, points=(s.OFF, s.OFF))
    image = ReferenceRenderer(resources, shadows="imitate").render(frame)
    floor = image.visible[..., 0] >= 0
    assert image.shadow_edges[floor].mean() > 0.5


@pytest.mark.parametrize("method", ["phong", "normalmap", "flat"])
def test_maps_without_casters_change_no_pixel(method):
    frame, resources = ball_scene(method)
    bare = replace(frame, shadows=None, draws=tuple(replace(d, casts_shadow=False) for d in frame.draws))
    idle = replace(bare, shadows=frame.shadows)  # maps, but nothing cast into them
    for mode in sh.MODES:
        renderer = ReferenceRenderer(resources, 4, shadows=mode)
        a, b = renderer.render(bare), renderer.render(idle)
        assert np.array_equal(a.color, b.color) and np.array_equal(a.exact, b.exact)
        assert not b.shadow_edges.any() and (b.lit == 1.0).all()


@pytest.mark.parametrize("method", ["phong", "normalmap", "flat"])
def test_shadow_darkens_only_the_lights_it_blocks(method):
    frame, resources = ball_scene(method)
    shadowed = ReferenceRenderer(resources, shadows="exact").render(frame)
    plain = ReferenceRenderer(resources).render(replace(frame, shadows=None))
    dark = (shadowed.lit[..., 0] == 0) & ~shadowed.edges & ~shadowed.shadow_edges
    lit = (shadowed.lit == 1).all(axis=-1) & ~shadowed.edges
    assert dark.sum() > 50
    assert (shadowed.exact[dark].sum(axis=-1) < plain.exact[dark].sum(axis=-1) - 0.05).all()
    assert np.array_equal(shadowed.exact[lit], plain.exact[lit])
    # Ambient is never shadowed: every shadowed pixel keeps at least the ambient's share.
    assert (shadowed.exact[dark] >= 0.2 * np.array([0.7, 0.6, 0.5]) * 0.2 - 1e-12).all()


def test_major_face_picks_x_before_y_before_z_and_flags_near_ties():
    v = np.array([[1.0, 1.0, 1.0], [-1.0, 0.5, 0.2], [0.1, -2.0, 2.0], [0.0, 0.0, -3.0], [1.0, 1.0 - 1e-9, 0.0]])
    face, tie = sh.major_face(v)
    assert face.tolist() == [0, 1, 3, 5, 0]
    assert tie.tolist() == [True, False, True, False, True]


def test_a_point_at_the_light_is_lit_not_nan():
    # A receiver exactly at a point light, no bias: q - light = 0; every face says "outside".
    lamp = PointLight((0.0, 0.0, 0.0), (1, 1, 1), (1, 0, 0))
    f = s.with_shadows(
        s.frame([s.draw("floor", "phong")], directional=SUN, points=(lamp, s.OFF)),
        *BOX,
        s.shadow_settings(bias_constant=0.0, bias_slope=0.0),
    )
    resources = s.resources({"floor": s.quad("floor", (0, 0, 0), (0, 1, 0), size=4.0)})
    p, n = np.zeros((1, 3)), np.array([[0.0, 1.0, 0.0]])
    lit, _ = sh.Imitation(f, sh.casters(f, resources, wobbled)).lit(p, n, np.zeros(len(p), bool))
    exact = sh.exact_lit(f, sh.casters(f, resources, wobbled), p, n, np.array([-1]))
    assert lit[0, 1] == 1.0 and exact[0, 1] == 1.0


def test_missing_maps_leave_their_light_unshadowed():
    frame, resources = ball_scene()
    none = replace(frame, shadows=FrameShadows(frame.shadows.settings, None, (None, None)))
    image = ReferenceRenderer(resources, shadows="imitate").render(none)
    assert (image.lit == 1.0).all()
    faces: tuple[ShadowMap | None, ...] = (None,) * 6
    partial = replace(frame, shadows=FrameShadows(frame.shadows.settings, frame.shadows.directional, (faces, None)))
    image = ReferenceRenderer(resources, shadows="imitate").render(partial)
    assert (image.lit[..., 1] == 1.0).all() and (image.lit[..., 0] < 1.0).any()


def test_an_unknown_shadow_mode_is_refused():
    with pytest.raises(UserError, match="exact"):
        ReferenceRenderer(s.resources({}), shadows="soft")


def test_an_exact_ray_along_its_receivers_surface_is_marked_uncertain():
    """The sun exactly in a receiver's tangent plane: the ray runs along the surface, and the
    rounding of the receiver's position decides what it meets, so exact rays mark it uncertain
    (a shadow-edge pixel where the light matters); a degree off the plane they do not."""
    frame, _ = ball_scene()
    wall_normal = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    p = np.array([[0.0, 0.5, 1.0], [0.3, 0.2, 1.0]])
    along = replace(frame, directional=DirectionalLight(s.unit((0.6, 0.8, 0.0)), (0.8, 0.8, 0.8)))
    off = replace(frame, directional=DirectionalLight(s.unit((0.6, 0.8, 0.02)), (0.8, 0.8, 0.8)))
    assert sh.along_surface(along, p, wall_normal, np.zeros(len(p), bool))[:, 0].all()
    assert not sh.along_surface(off, p, wall_normal, np.zeros(len(p), bool))[:, 0].any()
    assert not sh.along_surface(along, p, wall_normal, np.zeros(len(p), bool))[:, 1:].any()  # the lamp is off the plane
