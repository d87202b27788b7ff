"""The maps' fitting (frame/shadows.py): the sun's map covers what the camera sees of the arena,
snapped to whole texels, and its depth range every caster; a point light's six faces agree with
the face arithmetic the GL lookup writes out, and a face that sees nothing in view is left out."""

import numpy as np
import pytest
from conftest import CONFIGS

from dodgeshade.config import load_config
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.description import look_at, perspective
from dodgeshade.frame.scene import load_resources
from dodgeshade.frame.shadows import (
    CUBE_FACES,
    box_corners,
    point_maps,
    sun_map,
    texel_ladder,
    visible_region,
)
from dodgeshade.sim.game import Game

BOX = ((0.0, 0.0, 0.0), (20.0, 1.0, 14.0))


def clip_of(m, p):
    c = m.projection @ m.view @ np.append(p, 1.0)
    return c[:3] / c[3]


def test_the_visible_region_is_the_frustum_clipped_to_the_box():
    view = look_at((10.0, 5.0, 16.0), (10.0, 0.0, 10.0), (0.0, 1.0, 0.0))
    projection = perspective(np.radians(60.0), 4 / 3, 0.05, 200.0)
    region = np.array(visible_region(view, projection, BOX))
    assert len(region) >= 4
    lo, hi = np.array(BOX[0]), np.array(BOX[1])
    assert (region >= lo - 1e-9).all() and (region <= hi + 1e-9).all()
    ndc = [projection @ view @ np.append(p, 1.0) for p in region]
    assert all(abs(c[0]) <= c[3] * (1 + 1e-9) and abs(c[1]) <= c[3] * (1 + 1e-9) for c in ndc)
    # a camera looking away from the box sees none of it
    away = look_at((10.0, 5.0, 40.0), (10.0, 5.0, 50.0), (0.0, 1.0, 0.0))
    assert visible_region(away, projection, BOX) == []


@pytest.mark.parametrize("size", [1, 2, 64, 1024])
def test_the_sun_map_covers_the_region_on_whole_texels_and_every_caster_in_depth(size):
    view = look_at((10.0, 5.0, 16.0), (10.0, 0.0, 10.0), (0.0, 1.0, 0.0))
    projection = perspective(np.radians(60.0), 4 / 3, 0.05, 200.0)
    region = visible_region(view, projection, BOX)
    direction = tuple(np.array([0.3, 0.8, 0.5]) / np.linalg.norm([0.3, 0.8, 0.5]))
    m = sun_map(direction, region, [BOX], size)
    for p in region:
        x, y, z = clip_of(m, p)
        assert -1 <= x <= 1 and -1 <= y <= 1 and -1 <= z <= 1
    for p in box_corners(BOX):
        assert -1 <= clip_of(m, p)[2] <= 1  # every caster inside the depth range
    width = 2.0 / m.projection[0, 0]
    assert width == pytest.approx(size * m.texel_world)
    if size > 1:
        left = (-1.0 - m.projection[0, 3]) / m.projection[0, 0]
        assert left / m.texel_world == pytest.approx(round(left / m.texel_world), abs=1e-9)
        assert texel_ladder(m.texel_world) == m.texel_world  # a power of two


def test_the_texel_ladder_is_the_least_power_of_two_at_least_the_need():
    assert [texel_ladder(x) for x in (0.3, 0.5, 0.51, 1.0, 3.0)] == [0.5, 0.5, 1.0, 1.0, 4.0]


def shader_face(d):
    """The GL lookup's face arithmetic (shaders/shadows.glsl: point_fraction), in Python."""
    b = np.abs(d)
    if b[0] >= b[1] and b[0] >= b[2]:
        return (0 if d[0] >= 0 else 1), np.array([-d[2] if d[0] >= 0 else d[2], -d[1]]), b[0]
    if b[1] >= b[2]:
        return (2 if d[1] >= 0 else 3), np.array([d[0], d[2] if d[1] >= 0 else -d[2]]), b[1]
    return (4 if d[2] >= 0 else 5), np.array([d[0] if d[2] >= 0 else -d[0], -d[1]]), b[2]


def test_the_cube_faces_agree_with_the_lookups_face_arithmetic(rng):
    light = (10.3, 0.9, 7.2)
    box = ((0.0, 0.0, 0.0), (20.0, 2.5, 14.0))
    region = box_corners(box)
    faces = point_maps(light, region, [box], 256)
    assert all(f is not None for f in faces)
    for _ in range(200):
        p = np.array(light) + rng.uniform(-3, 3, 3)
        face, xy, m = shader_face(p - np.array(light))
        f = faces[face]
        ndc = clip_of(f, p)
        assert ndc[:2] == pytest.approx(xy / m, abs=1e-12)
        a, b = f.projection[2, 2], f.projection[2, 3]
        assert ndc[2] == pytest.approx(b / m - a, abs=1e-12)
        assert -1 <= ndc[0] <= 1 and -1 <= ndc[1] <= 1  # the major axis's face holds it
    assert [axis for axis, _ in CUBE_FACES][::2] == [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]


def test_a_face_that_sees_nothing_in_view_is_left_out():
    light = (5.0, 3.0, 5.0)  # above the whole box: nothing in view lies above it
    box = ((0.0, 0.0, 0.0), (10.0, 1.0, 10.0))
    faces = point_maps(light, box_corners(box), [box], 64)
    assert faces[2] is None  # +y
    assert faces[3] is not None  # -y looks down on everything
    # nothing casts: no faces at all
    assert point_maps(light, box_corners(box), [], 64) is None


def test_the_builder_fills_the_frame_only_with_shadows_enabled():
    for enabled in (False, True):
        config = load_config(
            CONFIGS / "default.toml", overrides={"shadows": {"enabled": enabled, "map_size": 128, "point_map_size": 32}}
        )
        builder = FrameBuilder(config, load_resources(config), 160, 120)
        game = Game(config)
        for _ in range(20):
            game.step(0)
        frame = builder.describe(game.state, 0)
        if not enabled:
            assert frame.shadows is None
            continue
        s = frame.shadows
        assert s.settings == config.shadows and s.directional.size == 128
        faces = [f for light in s.points for f in (light or ()) if f is not None]
        # point_map_size texels a side, each face's window fitted: a power-of-two fraction of the whole face's texel
        assert faces and all(f.size == 32 and texel_ladder(f.texel_world) == f.texel_world <= 2.0 / 32 for f in faces)
        assert len(s.points) == 2 and all(len(faces) == 6 for faces in s.points)
        casting = {d.mesh for d in frame.draws if d.casts_shadow}
        assert "walls" in casting and "floor" not in casting  # no light below the floor
        assert s.walls is not None and not any(s.in_maps(d) for d in frame.draws if d.mesh == "walls")  # the grid
        assert not any(d.casts_shadow for d in frame.draws if d.method == "unlit")  # items, stars
