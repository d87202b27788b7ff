"""Cameras that never degenerate: the look-at at and near its up vector, the follow camera
over the vertical and with its eye at its target, the first-person camera with no facing."""

import math
from dataclasses import replace

import numpy as np
import pytest
from config_search import check_pixels
from conftest import CONFIGS, make_config

from dodgeshade.accuracy.study import GL
from dodgeshade.config import load_config
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.description import look_at
from dodgeshade.frame.scene import instance_capacities, load_resources
from dodgeshade.reference.render import ReferenceRenderer
from dodgeshade.sim.camera import FIRST, FOLLOW, CameraParams, camera_pose, follow_up_hint
from dodgeshade.sim.game import Game

MAP = """
#######
#.....#
#..P..#
#.....#
#######
"""
NEAR_VERTICAL = [(0.0, 0.0), (1e-12, 0.0), (-1e-12, 0.0), (0.0, 1e-12), (0.0, -1e-12), (1e-12, -1e-12)]


def old_look_at(eye, target, up):
    """The look-at before the guards for vertical views (in Python floats, as the simulation's
    maths is: docs/determinism.md)."""

    def unit(v):
        n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        return v[0] / n, v[1] / n, v[2] / n

    def cross(a, b):
        return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    eye, target, up = (tuple(float(c) for c in v) for v in (eye, target, up))
    f = unit((target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]))
    s = unit(cross(f, up))
    u = cross(s, f)
    b = (-f[0], -f[1], -f[2])
    return np.array([[*s, -dot(s, eye)], [*u, -dot(u, eye)], [*b, -dot(b, eye)], [0.0, 0.0, 0.0, 1.0]])


def assert_rotation(view, tolerance=1e-12):
    r = view[:3, :3]
    assert np.isfinite(view).all()
    assert np.abs(r @ r.T - np.eye(3)).max() < tolerance
    assert abs(np.linalg.det(r) - 1.0) < tolerance


def test_look_at_is_unchanged_where_the_up_vector_defines_the_roll():
    rng = np.random.default_rng(7)
    for _ in range(200):
        eye, target = rng.normal(size=3) * 5, rng.normal(size=3) * 5
        assert np.array_equal(look_at(eye, target, (0, 1, 0)), old_look_at(eye, target, (0, 1, 0)))


@pytest.mark.parametrize("dx, dz", NEAR_VERTICAL)
@pytest.mark.parametrize("down", [True, False])
def test_look_at_along_its_up_vector_is_still_a_rotation(dx, dz, down):
    eye = np.array([2.5, 3.0, 4.5])
    target = eye + np.array([dx, -2.0 if down else 2.0, dz])
    view = look_at(eye, target, (0.0, 1.0, 0.0))
    assert_rotation(view)
    f = (target - eye) / np.linalg.norm(target - eye)
    assert np.allclose(view[2, :3], -f, atol=1e-15)
    assert np.allclose(view[:3, :3] @ eye + view[:3, 3], 0.0, atol=1e-14)  # the eye maps to the origin
    # With no roll to take from `up`, the image's up is the top camera's: -z.
    assert np.allclose(view[1, :3], (0.0, 0.0, -1.0), atol=1e-11)


def test_look_at_with_the_eye_at_its_target_is_refused_not_nan():
    with pytest.raises(ValueError, match="at its target"):
        look_at((1.0, 2.0, 3.0), (1.0, 2.0, 3.0), (0.0, 1.0, 0.0))


def pose(config, dx=0.0, dz=0.0, **state):
    game = Game(config)
    s = replace(
        game.state, cam_x=game.state.px + dx, cam_z=game.state.pz + config["camera"]["follow_distance"] + dz, **state
    )
    p = camera_pose(CameraParams.from_config(config), s, 4 / 3)
    return p, look_at(p.eye, p.target, p.up)


def camera_config(**camera):
    return make_config(MAP, "[camera]\n" + "".join(f"{k} = {v!r}\n" for k, v in camera.items()))


def test_the_default_follow_camera_keeps_the_worlds_up():
    """Its view never comes near the vertical, so the horizon stays level as it always did."""
    for name in ("default.toml", "tiny.toml", "crowded.toml"):
        assert follow_up_hint(load_config(CONFIGS / name)) == (0.0, 1.0, 0.0)


@pytest.mark.parametrize("height", [3.5, 0.0])
def test_a_follow_camera_at_distance_0_looks_straight_along_the_vertical(height):
    config = camera_config(follow_distance=0.0, follow_height=height)
    views = [pose(config, dx, dz)[1] for dx, dz in NEAR_VERTICAL]
    for view in views:
        assert_rotation(view)
        # Looking down, map row 1 is at the top of the image, as in the top camera; looking
        # up from below, the image is that view's mirror: +z up.
        assert np.allclose(view[1, :3], (0.0, 0.0, -1.0 if height > 0.35 else 1.0), atol=1e-11)
    assert max(np.abs(v - views[0]).max() for v in views) < 1e-10  # 1e-12 away is 1e-12 away


def image_ups_over_the_player(config, lags):
    return [pose(config, 0.01, dz)[1][1, :3] for dz in lags]


def test_a_follow_camera_passing_over_the_player_does_not_flip():
    # The smoothing lets the eye lag up to about 1.4 units, more than the distance of 0.2.
    config = camera_config(follow_distance=0.2, follow_height=3.5)
    ups = image_ups_over_the_player(config, np.linspace(1.0, -1.2, 2201))  # over the top and beyond
    steps = [float(a @ b) for a, b in zip(ups, ups[1:])]
    assert min(steps) > 0.9999, min(steps)
    assert ups[0] @ ups[-1] > 0.5


def test_the_follow_camera_with_its_eye_at_its_target_looks_along_the_facing():
    config = camera_config(follow_distance=0.0, follow_height=0.35)
    for dx, dz in NEAR_VERTICAL:
        for facing in ((0.0, -1.0), (1.0, 0.0), (-0.6, 0.8)):
            p, view = pose(config, dx, dz, facing_x=facing[0], facing_z=facing[1])
            assert_rotation(view)
            assert np.allclose(view[2, :3], (-facing[0], 0.0, -facing[1]), atol=1e-9)


def test_the_first_person_camera_with_no_facing_looks_ahead():
    config = camera_config()
    p, view = pose(config, camera_mode=FIRST, facing_x=0.0, facing_z=0.0)
    assert_rotation(view)
    assert view[2, 2] > 0.9  # looking towards -z, the facing at the start


@pytest.mark.parametrize("height", [3.5, 0.0, 0.35])
def test_gl_and_the_reference_agree_at_and_near_the_vertical(height):
    """The issue's configs (and the eye at its target): frames finite, both renderers agree."""
    camera = {"follow_distance": 0.0, "follow_height": height}
    config = load_config(CONFIGS / "default.toml", overrides={"camera": camera})
    resources = load_resources(config)
    builder = FrameBuilder(config, resources, 64, 48)
    gl = GL().renderer(resources, 64, 48, 1, "classic", instance_capacities(config, resources))
    reference = ReferenceRenderer(resources, 1)
    state = Game(config).state
    assert state.camera_mode == FOLLOW
    try:
        for dx, dz in NEAR_VERTICAL[:4]:
            frame = builder.describe(replace(state, cam_x=state.px + dx, cam_z=state.pz + dz), 0)
            frame.validate()
            check_pixels(gl, reference, frame, "exact", f"offset ({dx}, {dz})")
    finally:
        gl.delete()
