"""GL shadows (docs/shadows.md): the programs a run compiles with shadows off and on, shadowed
frames of the game, and on small hand-made scenes: the shadow falls away from the light, and the
party wobble of a caster moves its shadow."""

import dataclasses

import gl_helpers as g
import numpy as np
import pytest
from conftest import CONFIGS

from dodgeshade.config import load_config
from dodgeshade.frame.description import SHADOW_PROGRAM, DirectionalLight
from dodgeshade.frame.scene import load_resources
from dodgeshade.frame.shadows import FrameShadows, ShadowMap, ShadowSettings, light_view, ortho, sun_map, visible_region
from dodgeshade.render.pipeline import open_pipeline
from dodgeshade.sim.game import Game

SIZE = (160, 120)
SETTINGS = ShadowSettings(True, 256, "pcf", 3, 0.02, 1.5, frozenset({"walls", "player", "enemies"}))


def game_renderer(enabled: bool, shading="auto", **shadows):
    config = load_config(CONFIGS / "default.toml", overrides={"shadows": {"enabled": enabled, **shadows}})
    pipeline = open_pipeline(config, SIZE, platform="osmesa", samples=4, shading=shading)
    return config, pipeline.builder, pipeline.renderer


def state_after(config, ticks: int):
    game = Game(config)
    for _ in range(ticks):
        game.step(0)
    return game.state


def test_shadows_off_compile_no_shadow_program_and_run_no_pass():
    config, builder, renderer = game_renderer(False)
    try:
        assert SHADOW_PROGRAM not in builder.methods(True) and renderer.shadow_pass is None
        frame = builder.describe(state_after(config, 10), 0)
        assert frame.shadows is None and not any(d.casts_shadow for d in frame.draws)
        renderer.render(frame)
        assert renderer.shadow_stats is None
        assert renderer.program_count() == len(builder.methods(True)) == 4  # phong, normalmap, flat, unlit
        assert not any("+shadows" in key for key in renderer.programs.programs)
    finally:
        renderer.delete()


def test_shadows_on_compile_the_shadowed_programs_once_and_draw_the_maps():
    config, builder, renderer = game_renderer(True, map_size=128, filter="pcf", pcf_kernel=5)
    try:
        # the kernel is compiled in (5 x 5 taps), and the walls' grid walk: still ("grid") and, as the
        # default config has party mode, swaying ("sway")
        lit = {f"{m}+shadows5+{walls}" for m in ("phong", "normalmap", "flat") for walls in ("grid", "sway")}
        assert set(renderer.programs.programs) == lit | {"unlit", SHADOW_PROGRAM}
        state = state_after(config, 10)
        for index in range(3):
            renderer.render(builder.describe(state, index))
            assert renderer.program_count() == 8
        stats = renderer.shadow_stats
        # the sun's map and at most 6 faces per point light, less the faces that see nothing in view
        assert 1 < stats.maps <= 13 and stats.calls > 0 and stats.triangles > 0
    finally:
        renderer.delete()


@pytest.mark.parametrize(
    "shading, filter", [("phong", "none"), ("normalmap", "none"), ("flat", "none"), ("phong", "pcf")]
)
def test_shadows_only_take_light_away_and_leave_some_of_it(shading, filter):
    """Against the same frame unshadowed: no pixel brighter (a count of rounding aside), some much
    darker, most about the same; every lit method, and the PCF kernel."""
    images = []
    for enabled in (False, True):
        config, builder, renderer = game_renderer(enabled, shading, map_size=256, filter=filter)
        try:
            images.append(renderer.render(builder.describe(state_after(config, 100), 0))[0].astype(int))
        finally:
            renderer.delete()
    off, on = images
    assert np.isfinite(on).all() and on.max() > 60 and on.min() < 40
    assert (on <= off + 1).all(), "a shadow added light"
    darker = (on.sum(axis=2) < off.sum(axis=2) - 30).mean()
    assert 0.01 < darker < 0.6, f"{darker:.1%} of the pixels are shadowed"


def box_mesh(name="box"):
    """A unit cube centred on the origin, outward normals, as six quads."""
    from dodgeshade.frame.meshes import MeshData, make_submesh

    positions, normals, indices = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.roll(np.eye(3), 1, axis=0)[axis], np.roll(np.eye(3), 2, axis=0)[axis]
            if np.dot(np.cross(u, v), n) < 0:  # counter-clockwise seen from outside
                u, v = v, u
            base = len(positions)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                positions.append(tuple(0.5 * (n + du * u + dv * v)))
                normals.append(tuple(n))
            indices += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return MeshData(name, (make_submesh(name, positions, normals, None, indices),))


SUN = DirectionalLight(tuple(np.array([0.6, 0.0, 0.8])), (0.9, 0.9, 0.9))  # from +x, in front


def shadowed_scene(caster_at, wobble=0.0, phase=0.0, method="phong"):
    """A receiver wall facing the camera at z = -6, a box caster in front of it, the sun from +x."""
    res = g.resources({"wall": g.quad(6.0), "box": box_mesh()})
    receiver = g.draw("wall", method, g.translate(0.0, 0.0, -6.0), g.material(diffuse=(0.8, 0.8, 0.8)))
    caster = g.draw("box", method, g.translate(*caster_at), g.material(), casts_shadow=True, wobble=wobble)
    f = g.frame([receiver, caster], 96, 96, ambient=(0.1, 0.1, 0.1), directional=SUN)
    f = dataclasses.replace(f, wobble_phase=phase)
    arena = ((-3.0, -3.0, -6.0), (3.6, 3.0, -3.5))
    region = visible_region(f.view, f.projection, arena)
    x, y, z = caster_at
    caster_box = ((x - 1.0, y - 1.0, z - 1.0), (x + 1.0, y + 1.0, z + 1.0))
    sun = sun_map(SUN.direction, region, [caster_box], SETTINGS.map_size)
    f = dataclasses.replace(f, shadows=FrameShadows(SETTINGS, sun, (None, None)))
    return g.render(res, f, methods=(f"{method}+shadows3", SHADOW_PROGRAM)).astype(int).sum(axis=2), f


def test_a_casters_shadow_falls_on_the_side_away_from_the_light():
    image, f = shadowed_scene((0.0, 0.0, -4.5))
    # The box's centre, 1.5 in front of the receiver, shadows it 1.5 * 0.6 / 0.8 to the -x side.
    shadow = g.project((-1.125, 0.0, -6.0), f)
    mirror = g.project((1.125, 0.0, -6.0), f)
    at = lambda p: image[int(p[1]), int(p[0])]  # noqa: E731
    assert at(shadow) < 0.5 * at(mirror), (at(shadow), at(mirror))
    # the light side of the box is in front of its shadow: the mirror point is lit by the sun
    assert at(mirror) > 3 * 0.1 * 0.8 * 255


def test_the_party_wobble_moves_the_shadow_of_a_caster_out_of_view():
    # The box stands right of the view (invisible); only its shadow on the wall shows.
    still = [shadowed_scene((2.6, 0.0, -4.5), 0.0, phase)[0] for phase in (0.0, 0.25)]
    assert (still[0] == still[1]).all(), "without wobble the phase changes nothing"
    swaying = [shadowed_scene((2.6, 0.0, -4.5), 0.3, phase)[0] for phase in (0.0, 0.25)]
    assert (swaying[0] < still[0].max() * 0.6).any(), "the shadow is in view"
    moved = np.abs(swaying[0] - swaying[1]) > 60
    assert moved.sum() > 20, "the wobble did not move the shadow"


def test_the_seed_lighting_model_and_every_kernel_compile_with_shadows():
    keys = ("phong:seed+shadows1", "normalmap:seed+shadows3", "flat:seed+shadows5", "phong+shadows9", SHADOW_PROGRAM)
    renderer = g.renderer(g.resources({"quad": g.quad()}), methods=keys)
    try:
        assert set(renderer.programs.programs) == set(keys) and renderer.shadow_pass is not None
    finally:
        renderer.delete()


def test_front_faces_only_of_the_closed_casters_leave_the_default_frames_unchanged():
    """The pass takes only the front faces of closed parts (and of the walls, no light being
    below the floor): for a closed surface the nearest face along a line from the light is a
    front face, so the frames are those of maps with both faces, to the byte."""
    config, builder, renderer = game_renderer(True, filter="none")
    try:
        game = Game(config)
        for ticks in (10, 90, 200):
            while game.state.tick < ticks:
                game.step(0)
            frame = builder.describe(game.state, 0)
            assert any(any(d.shadow_front_only) for d in frame.draws)
            both = dataclasses.replace(
                frame, draws=tuple(dataclasses.replace(d, shadow_front_only=()) for d in frame.draws)
            )
            assert np.array_equal(renderer.render(frame)[0], renderer.render(both)[0]), ticks
            # the pass draws a caster's parts that share a rule in one call: the walls, the
            # player (four parts) and the enemies (two closed parts and an open one), per map
            stats = renderer.shadow_stats
            assert stats.maps > 0 and stats.calls <= 4 * stats.maps
    finally:
        renderer.delete()


def test_a_front_only_part_facing_away_from_the_light_casts_nothing():
    """An open square between the sun and the wall, turned away from the sun: with both faces
    it shadows the wall; front-only it is a back face to the map and casts nothing."""
    res = g.resources({"wall": g.quad(6.0), "square": g.quad(1.5)})
    receiver = g.draw("wall", "phong", g.translate(0.0, 0.0, -6.0), g.material(diffuse=(0.8, 0.8, 0.8)))
    turned = np.diag([-1.0, 1.0, -1.0, 1.0])  # half a turn about y: it faces -z, away from the sun
    turned[:3, 3] = (0.0, 0.0, -4.5)
    images = {}
    for front_only in ((), (True,), None):
        draws = [receiver]
        if front_only is not None:
            draws.append(
                g.draw("square", "phong", turned, g.material(), casts_shadow=True, shadow_front_only=front_only)
            )
        f = g.frame(draws, 96, 96, ambient=(0.1, 0.1, 0.1), directional=SUN)
        region = visible_region(f.view, f.projection, ((-3.0, -3.0, -6.0), (3.6, 3.0, -3.5)))
        sun = sun_map(SUN.direction, region, [((-1.0, -1.0, -5.0), (1.0, 1.0, -4.0))], SETTINGS.map_size)
        f = dataclasses.replace(f, shadows=FrameShadows(SETTINGS, sun, (None, None)))
        image = g.render(res, f, methods=("phong+shadows3", SHADOW_PROGRAM)).astype(int).sum(axis=2)
        images[front_only] = image
    shadow = g.project((-1.125, 0.0, -6.0), f)  # the same camera in all three
    at = lambda image: image[int(shadow[1]), int(shadow[0])]  # noqa: E731
    assert at(images[()]) < 0.5 * at(images[None]), "with both faces the square shadows the wall"
    assert at(images[(True,)]) == at(images[None]), "front-only, turned away, it still casts"


def test_each_maps_own_instances_give_the_frames_of_every_instance_in_every_map():
    """The crowded arena, played by the autopilot: each map takes only the caster instances that
    can reach it and what the camera sees, at rows of the casters' buffers of its own; the frames
    are those of every map taking every instance (at one set of rows), to the byte. (Frame 22
    is one where a map's rows read wrongly change pixels.)"""
    from dodgeshade.bench.scenes import autopilot_frames

    config = load_config(CONFIGS / "crowded.toml", overrides={"shadows": {"enabled": True}})
    resources = load_resources(config)
    size = (320, 240)
    frames = autopilot_frames(config, resources, "auto", 24, size)[19:]
    renderers = [
        open_pipeline(config, size, platform="osmesa", samples=4, resources=resources).renderer,
        open_pipeline(config, size, platform="osmesa", samples=4, resources=resources, cull_instances=False).renderer,
    ]
    try:
        culled = 0
        for frame in frames:
            own, every = (r.render(frame)[0] for r in renderers)
            assert np.array_equal(own, every), frame.index
            culled += renderers[0].shadow_stats.culled
            assert renderers[1].shadow_stats.culled == 0
        assert culled > 0, "no map left an instance out: the rows were never apart"
    finally:
        for r in renderers:
            r.delete()


def _empty_faces(frame):
    """The frame with every point-light face it left out (None) given a map of the whole face that
    no caster reaches: drawn, cleared, and so lit everywhere; the light's depth range and its
    coarsest texel (the bias) are those of its other faces."""
    from dodgeshade.frame.shadows import CUBE_FACES, ShadowMap, light_view

    points = []
    for i, faces in enumerate(frame.shadows.points):
        if faces is None:
            points.append(None)
            continue
        some = next(f for f in faces if f is not None)
        whole = some.projection.copy()
        whole[0, 0], whole[0, 2], whole[1, 1], whole[1, 2] = 1.0, 0.0, 1.0, 0.0  # 90 degrees, centred
        texel = max(f.texel_world for f in faces if f is not None)
        light = frame.points[i].position
        points.append(
            tuple(
                f if f is not None else ShadowMap(light_view(light, axis, up), whole, some.size, texel)
                for f, (axis, up) in zip(faces, CUBE_FACES)
            )
        )
    return dataclasses.replace(frame, shadows=dataclasses.replace(frame.shadows, points=tuple(points)))


def test_a_cube_face_without_a_map_is_lit():
    """With the walls out of the maps (casters = ["player", "enemies"]) a point light's faces that
    nothing can cast into have no map: the shader's face mask takes such a face as lit, never
    reading its layer (never drawn, or holding an earlier frame's depths). So the frames are those
    of the same faces given maps that hold nothing, to the byte."""
    from dodgeshade.bench.scenes import autopilot_frames

    config = load_config(CONFIGS / "shadows.toml", overrides={"shadows": {"casters": ["player", "enemies"]}})
    resources = load_resources(config)
    frames = autopilot_frames(config, resources, "auto", 3, SIZE, frames_apart=10)
    assert any(faces is not None and None in faces for f in frames for faces in f.shadows.points)
    renderers = [open_pipeline(config, SIZE, platform="osmesa", resources=resources).renderer for _ in range(2)]
    try:
        for frame in frames:
            left_out, drawn_empty = renderers[0].render(frame)[0], renderers[1].render(_empty_faces(frame))[0]
            assert np.array_equal(left_out, drawn_empty), frame.index
    finally:
        for r in renderers:
            r.delete()


def test_a_point_beyond_the_sun_maps_window_by_more_than_half_a_texel_is_lit():
    """The lookup's edge rule (shaders/shadows.glsl: outside_map): within half a texel of the map's
    window a point takes the edge texel, farther out it is lit. A map of 4 x 4 texels fitted inside
    a caster's shadow (every texel holds the caster), on a wall the sun lights: the wall is dark
    exactly over the window widened by half a texel on each side, and lit around it."""
    size, half = 4, 0.6  # texel 0.3 world units, margin 0.15
    settings = dataclasses.replace(SETTINGS, map_size=size, filter="none", pcf_kernel=1)
    res = g.resources({"wall": g.quad(6.0), "box": box_mesh()})
    wall = g.draw("wall", "phong", g.translate(0.0, 0.0, -6.0), g.material(diffuse=(0.8, 0.8, 0.8)))
    box = g.draw("box", "phong", g.translate(2.0, 0.0, -3.0, scale=(2.0, 2.0, 2.0)), g.material(), casts_shadow=True)
    f = g.frame([wall, box], 192, 192, ambient=(0.1, 0.1, 0.1), directional=SUN)
    view = light_view((0.0, 0.0, 0.0), tuple(-c for c in SUN.direction), (0.0, 1.0, 0.0))
    cx, cy, _ = (view @ np.array([2.0, 0.0, -3.0, 1.0]))[:3]  # the box's centre, seen from the sun
    depths = [(view @ np.array([x, y, z, 1.0]))[2] for x in (-3, 3) for y in (-3, 3) for z in (-6.0, -4.0, -2.0)]
    near, far = -max(depths) - 0.1, -min(depths) + 0.1
    sun = ShadowMap(view, ortho(cx - half, cx + half, cy - half, cy + half, near, far), size, 2 * half / size)
    images = []
    for directional in (None, sun):
        shadowed = dataclasses.replace(f, shadows=FrameShadows(settings, directional, (None, None)))
        images.append(g.render(res, shadowed, methods=("phong+shadows1", SHADOW_PROGRAM)).astype(int).sum(axis=2))
    lit, image = images
    inside = outside = 0
    margin, slack = 0.5 / size, 0.25 / size  # in map units; the slack keeps a quarter texel off the boundary
    for x in np.linspace(-2.0, 1.2, 90):  # right of 1.2 the box hides the wall
        for y in np.linspace(-2.0, 2.0, 90):
            u, v = ((sun.projection @ view @ np.array([x, y, -6.0, 1.0]))[:2] + 1.0) / 2.0
            beyond = max(-u, -v, u - 1.0, v - 1.0)  # how far outside the window, in map units
            px, py = (int(c) for c in g.project((x, y, -6.0), f))
            if beyond < margin - slack:
                inside += 1
                assert image[py, px] < 0.5 * lit[py, px], (x, y, u, v)
            elif beyond > margin + slack:
                outside += 1
                assert abs(image[py, px] - lit[py, px]) <= 3, (x, y, u, v)
    assert inside > 100 and outside > 1000, (inside, outside)
