"""The shadow maps' fitting arithmetic (frame/shadows.py) function by function, on small cases
whose answers are worked out by hand or by numpy: boxes and their corners, planes and the inside
test's slack, the visible region, the light views and projections, the sun's map and a point
light's faces. test_shadow_maps.py checks the maps as a whole on the game's scenes; these own
each step (and are the shadows mutation group's tests, with test_shadow_pass_culling.py)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from dodgeshade.frame import shadows as sh
from dodgeshade.frame.description import look_at, perspective

BOX = ((0.0, 0.0, 0.0), (2.0, 3.0, 5.0))


def close(a, b, tol=1e-12):
    return np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=0, atol=tol)


def point_set(points, digits=9):
    return sorted(tuple(round(float(c), digits) + 0.0 for c in p) for p in points)


# --- small helpers ------------------------------------------------------------------------------


def test_a_draw_is_in_the_maps_if_it_casts_and_the_wall_grid_does_not_stand_for_it():
    walls = SimpleNamespace(mesh="walls")
    settings = sh.ShadowSettings(True, 64, "none", 1, 0.0, 0.0, frozenset({"walls"}))
    plain, gridded = sh.FrameShadows(settings, None, ()), sh.FrameShadows(settings, None, (), walls=walls)
    wall, box = SimpleNamespace(casts_shadow=True, mesh="walls"), SimpleNamespace(casts_shadow=True, mesh="box")
    assert plain.in_maps(wall) and plain.in_maps(box)
    assert not gridded.in_maps(wall) and gridded.in_maps(box)
    assert not plain.in_maps(SimpleNamespace(casts_shadow=False, mesh="box"))
    assert not gridded.in_maps(SimpleNamespace(casts_shadow=False, mesh="box"))


def test_determinant3_is_the_upper_3x3s(rng):
    for _ in range(20):
        m = np.eye(4)
        m[:3, :3] = rng.uniform(-2, 2, (3, 3))
        m[:3, 3] = rng.uniform(-5, 5, 3)
        assert sh.determinant3(m) == pytest.approx(np.linalg.det(m[:3, :3]), abs=1e-12)
    assert sh.determinant3(np.diag([2.0, 3.0, 4.0, 1.0])) == 24.0


def test_front_faces_stay_ccw_unless_the_view_mirrors():
    def of(view):
        return sh.ShadowMap(np.asarray(view, float), np.eye(4), 4, 1.0)

    assert sh.front_is_ccw(of(np.eye(4)))
    assert not sh.front_is_ccw(of(np.diag([-1.0, 1.0, 1.0, 1.0])))
    assert not sh.front_is_ccw(of(np.diag([0.0, 1.0, 1.0, 1.0])))  # degenerate: not counted ccw


def test_vector_helpers():
    a, b = (1.0, 2.0, 3.0), (-4.0, 5.0, 7.0)
    assert sh._sub(a, b) == (5.0, -3.0, -4.0)
    assert sh._dot3(a, b) == 1.0 * -4.0 + 2.0 * 5.0 + 3.0 * 7.0
    assert close(sh._cross3(a, b), np.cross(a, b))


def test_a_boxs_corners_take_x_y_z_from_bits_0_1_2():
    assert sh.box_corners(BOX) == [
        (0.0, 0.0, 0.0),
        (2.0, 0.0, 0.0),
        (0.0, 3.0, 0.0),
        (2.0, 3.0, 0.0),
        (0.0, 0.0, 5.0),
        (2.0, 0.0, 5.0),
        (0.0, 3.0, 5.0),
        (2.0, 3.0, 5.0),
    ]
    corners = sh.box_corners(BOX)
    for i, j in sh.BOX_EDGES:  # every edge joins corners differing in one coordinate
        assert sum(a != b for a, b in zip(corners[i], corners[j])) == 1


def test_union_box_takes_each_axis_apart():
    a = ((0.0, 5.0, -1.0), (1.0, 6.0, 4.0))
    b = ((-2.0, 7.0, 0.0), (3.0, 8.0, 2.0))
    assert sh.union_box(None, b) == b
    assert sh.union_box(a, b) == ((-2.0, 5.0, -1.0), (3.0, 8.0, 4.0))
    assert sh.union_box(b, a) == ((-2.0, 5.0, -1.0), (3.0, 8.0, 4.0))


def test_transform_point_and_box_are_numpys(rng):
    m = np.eye(4)
    m[:3, :] = rng.uniform(-2, 2, (3, 4))
    p = (0.3, -1.2, 2.5)
    assert close(sh.transform_point(m, p), (m @ np.append(p, 1.0))[:3])
    box = sh.transform_box(m, BOX)
    world = np.array([(m @ np.append(c, 1.0))[:3] for c in sh.box_corners(BOX)])
    assert close(box[0], world.min(axis=0)) and close(box[1], world.max(axis=0))


def test_a_boxs_planes_face_inwards():
    assert sh._planes_of_box(BOX) == [
        ((1.0, 0.0, 0.0), -0.0),
        ((-1.0, 0.0, 0.0), 2.0),
        ((0.0, 1.0, 0.0), -0.0),
        ((0.0, -1.0, 0.0), 3.0),
        ((0.0, 0.0, 1.0), -0.0),
        ((0.0, 0.0, -1.0), 5.0),
    ]
    shifted = sh._planes_of_box(((1.0, 2.0, 3.0), (4.0, 5.0, 6.0)))
    assert [d for _, d in shifted] == [-1.0, 4.0, -2.0, 5.0, -3.0, 6.0]


def test_a_hulls_planes_face_inwards_and_hold_their_faces():
    corners = sh.box_corners(((1.0, 2.0, 3.0), (4.0, 6.0, 11.0)))
    planes = sh._planes_of_hull(corners)
    faces = ((0, 2, 4, 6), (1, 3, 5, 7), (0, 1, 4, 5), (2, 3, 6, 7), (0, 1, 2, 3), (4, 5, 6, 7))
    axes = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
    centre = (2.5, 4.0, 7.0)
    for (n, d), face, axis in zip(planes, faces, axes):
        assert all(sh._dot3(n, corners[k]) + d == 0.0 for k in face)
        length = math.sqrt(sh._dot3(n, n))
        assert close([c / length for c in n], axis)
        assert sh._dot3(n, centre) + d > 0.0


def test_a_small_hulls_planes_far_from_the_origin_face_inwards():
    """The centre that orients each plane must lie inside the hull wherever the hull is."""
    corners = sh.box_corners(((10.0, -20.0, 30.0), (10.5, -19.75, 30.25)))
    axes = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
    for (n, d), axis in zip(sh._planes_of_hull(corners), axes):
        length = math.sqrt(sh._dot3(n, n))
        assert close([c / length for c in n], axis)
        assert sh._dot3(n, (10.25, -19.875, 30.125)) + d > 0.0


def test_the_inside_test_allows_a_slack_relative_to_the_scale_and_the_normal():
    planes = [((1.0, 2.0, 3.0), 0.0)]  # |n|_1 = 6
    assert sh._inside((0.0, 0.0, 0.0), planes, 1.0)
    assert sh._inside((-5.9e-9, 0.0, 0.0), planes, 1.0)  # within 1e-9 * 1 * 6
    assert not sh._inside((-6.1e-9, 0.0, 0.0), planes, 1.0)
    assert sh._inside((-11.9e-9, 0.0, 0.0), planes, 2.0)
    assert not sh._inside((-12.1e-9, 0.0, 0.0), planes, 2.0)
    assert sh._inside((0.0, -2.9e-9, 0.0), planes, 1.0) and not sh._inside((0.0, 0.0, -2.1e-9), planes, 1.0)
    assert sh._inside((-1e-9, 0.0, 0.0), [((1.0, 0.0, 0.0), 0.0)], 1.0)  # exactly the slack: inside
    two = planes + [((-1.0, 0.0, 0.0), 1.0)]
    assert sh._inside((0.5, 0.0, 0.0), two, 1.0) and not sh._inside((1.5, 0.0, 0.0), two, 1.0)


# --- the camera's frustum and the visible region --------------------------------------------------

VIEW = look_at((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))
PROJECTION = perspective(math.radians(90.0), 1.0, 1.0, 10.0)  # at depth z the frustum is |x|, |y| <= z


def test_the_frustums_corners_are_the_clip_volumes(rng):
    assert close(sh.frustum_corners(VIEW, PROJECTION), [
        (-1, -1, -1), (1, -1, -1), (-1, 1, -1), (1, 1, -1),
        (-10, -10, -10), (10, -10, -10), (-10, 10, -10), (10, 10, -10),
    ], 1e-9)  # fmt: skip
    view = look_at((3.0, 2.0, 5.0), (-1.0, 0.5, -2.0), (0.0, 1.0, 0.0))
    projection = perspective(math.radians(50.0), 1.6, 0.5, 40.0)
    inverse = np.linalg.inv(projection @ view)
    expected = []
    for k in range(8):
        ndc = np.array([1.0 if k & 1 else -1.0, 1.0 if k & 2 else -1.0, 1.0 if k & 4 else -1.0, 1.0])
        world = inverse @ ndc
        expected.append(world[:3] / world[3])
    assert close(sh.frustum_corners(view, projection), expected, 1e-9)


def test_a_box_holding_the_frustum_leaves_the_frustum():
    region = sh.visible_region(VIEW, PROJECTION, ((-50.0, -50.0, -50.0), (50.0, 50.0, 50.0)))
    assert point_set(region) == point_set(sh.frustum_corners(VIEW, PROJECTION))


def test_a_box_inside_the_frustum_is_its_own_region():
    box = ((-1.0, -2.0, -6.0), (2.0, 1.0, -3.0))
    assert point_set(sh.visible_region(VIEW, PROJECTION, box)) == point_set(sh.box_corners(box))


def test_the_frustums_edges_cut_by_the_boxs_planes():
    """The box ends at z = -5: the frustum's near corners and where its side edges cross z = -5."""
    region = sh.visible_region(VIEW, PROJECTION, ((-100.0, -100.0, -5.0), (100.0, 100.0, 0.0)))
    near = [(x, y, -1.0) for x in (-1.0, 1.0) for y in (-1.0, 1.0)]
    cut = [(x, y, -5.0) for x in (-5.0, 5.0) for y in (-5.0, 5.0)]
    assert point_set(region) == point_set(near + cut)


def test_the_boxs_edges_cut_by_the_frustums_planes():
    """A slab |x| <= 2, -8 <= z <= -3, tall in y: its edges along y cross the frustum's top and bottom."""
    region = sh.visible_region(VIEW, PROJECTION, ((-2.0, -100.0, -8.0), (2.0, 100.0, -3.0)))
    expected = [(x, y, z) for z in (-3.0, -8.0) for x in (-2.0, 2.0) for y in (z, -z)]
    assert point_set(region) == point_set(expected)


def test_a_camera_that_sees_none_of_the_box_has_no_region():
    assert sh.visible_region(VIEW, PROJECTION, ((-1.0, -1.0, 1.0), (1.0, 1.0, 3.0))) == []  # behind it
    assert sh.visible_region(VIEW, PROJECTION, ((-1.0, -1.0, -30.0), (1.0, 1.0, -20.0))) == []  # past far


# --- light views and projections -------------------------------------------------------------------


def test_view_matrix_rows():
    m = sh.view_matrix((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0), (2.0, 3.0, 4.0))
    assert close(m, [[1, 0, 0, -2], [0, 0, -1, 4], [0, 1, 0, -3], [0, 0, 0, 1]])
    p = np.array([5.0, 7.0, 11.0, 1.0])
    assert close(m @ p, [3.0, -7.0, 4.0, 1.0])


def test_a_light_view_looks_along_forward_with_up_as_up():
    forward = tuple(np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5]))
    eye = (1.0, 4.0, -2.0)
    m = sh.light_view(eye, forward, (0.0, 1.0, 0.0))
    rot = m[:3, :3]
    assert close(rot @ rot.T, np.eye(3)) and np.linalg.det(rot) == pytest.approx(1.0)
    assert close(rot[2], -np.array(forward))
    side = np.cross(forward, (0.0, 1.0, 0.0))
    assert close(rot[0], side / np.linalg.norm(side))
    assert rot[1][1] > 0.0  # the image's up leans to the world's up
    assert close(m @ np.append(eye, 1.0), [0, 0, 0, 1])


def test_a_sun_straight_overhead_takes_minus_z_as_up_and_a_nearly_straight_one_its_own():
    m = sh.light_view((0.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 1.0, 0.0))
    assert close(m[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    # |forward x up| = 5e-7 (below 1e-6): the fallback; 5e-6: the light's own side
    tilt = lambda e: tuple(np.array([e, -1.0, 0.0]) / math.hypot(e, 1.0))  # noqa: E731
    fallback = sh.light_view((0.0, 0.0, 0.0), tilt(5e-7), (0.0, 1.0, 0.0))
    assert close(fallback[0, :3], [1.0, 5e-7, 0.0], 1e-9)
    own = sh.light_view((0.0, 0.0, 0.0), tilt(5e-6), (0.0, 1.0, 0.0))
    assert close(own[0, :3], [0.0, 0.0, 1.0], 1e-9)


def test_ortho_and_frustum_are_opengls():
    left, right, bottom, top, near, far = -1.0, 3.0, -2.0, 5.0, 0.5, 9.0
    assert close(sh.ortho(left, right, bottom, top, near, far), [
        [2 / 4, 0, 0, -2 / 4], [0, 2 / 7, 0, -3 / 7], [0, 0, -2 / 8.5, -9.5 / 8.5], [0, 0, 0, 1],
    ])  # fmt: skip
    assert close(sh.frustum(left, right, bottom, top, near, far), [
        [2 / 4, 0, 2 / 4, 0], [0, 2 / 7, 3 / 7, 0], [0, 0, 9.5 / -8.5, 2 * 9 * 0.5 / -8.5], [0, 0, -1, 0],
    ])  # fmt: skip


def test_the_texel_ladder_lands_on_exact_powers():
    assert [sh.texel_ladder(x) for x in (0.25, 2.0, 0.2, 3e-3, 1000.0)] == [0.25, 2.0, 0.25, 2.0**-8, 1024.0]


def test_rectangles_meet_and_join():
    a, b = (0.0, 0.0, 2.0, 2.0), (1.0, -1.0, 3.0, 1.0)
    assert sh._rect_union(None, a) == a
    assert sh._rect_union(a, b) == (0.0, -1.0, 3.0, 2.0)
    assert sh._rect_union((0.0, -5.0, 1.0, 1.0), (2.0, 0.0, 3.0, 3.0)) == (0.0, -5.0, 3.0, 3.0)
    assert sh._rect_meet(a, b) == (1.0, 0.0, 2.0, 1.0)
    assert sh._rect_meet(a, (2.0, 2.0, 4.0, 4.0)) == (2.0, 2.0, 2.0, 2.0)  # touching meets
    assert sh._rect_meet(a, (2.5, 0.0, 4.0, 1.0)) is None
    assert sh._rect_meet(a, (0.0, 2.5, 1.0, 4.0)) is None
    assert sh.footprint(a, [(5.0, 5.0, 6.0, 6.0), b, (-1.0, 1.5, 0.5, 3.0)]) == (0.0, 0.0, 2.0, 2.0)
    assert sh.footprint(a, [(5.0, 5.0, 6.0, 6.0)]) is None
    assert sh.footprint(a, []) is None


# --- the sun's map -----------------------------------------------------------------------------------

# A sun straight overhead: its view takes world x to x, world z to -y, world y to z (up, to the sun).
FLOOR = [(x, 0.0, z) for x in (0.0, 4.0) for z in (0.0, 2.0)]
CASTER = ((1.1, 0.0, 0.6), (2.0, 1.0, 1.3))  # light x 1.1 .. 2.0, y -1.3 .. -0.6


def test_the_sun_map_is_fitted_to_the_casters_part_of_the_region_on_whole_texels():
    m = sh.sun_map((0.0, 1.0, 0.0), FLOOR, [CASTER], 5)
    assert close(m.view[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    # extent 0.9 over 4 texel steps: 0.225, up the ladder to 0.25; the corner snapped down
    assert m.size == 5 and m.texel_world == 0.25
    assert close(m.projection, sh.ortho(1.0, 2.25, -1.5, -0.25, -1.0 - sh.DEPTH_PAD, sh.DEPTH_PAD))


def test_the_sun_maps_texel_takes_the_larger_side():
    tall = ((1.1, 0.0, 0.2), (1.3, 1.0, 1.7))  # light x 1.1 .. 1.3, y -1.7 .. -0.2: 1.5 tall
    m = sh.sun_map((0.0, 1.0, 0.0), FLOOR, [tall], 5)
    assert m.texel_world == 0.5  # 1.5 / 4 = 0.375, up the ladder
    assert close(m.projection, sh.ortho(1.0, 3.5, -2.0, 0.5, -1.0 - sh.DEPTH_PAD, sh.DEPTH_PAD))
    low = ((1.1, 0.0, 0.2), (1.3, 1.0, 0.4))  # y -0.4 .. -0.2: y1 + y0 = -0.6, the width 0.2 decides
    assert sh.sun_map((0.0, 1.0, 0.0), FLOOR, [low], 1).texel_world == pytest.approx(0.2)


def test_a_one_texel_sun_map_is_the_footprint_itself():
    m = sh.sun_map((0.0, 1.0, 0.0), FLOOR, [CASTER], 1)
    assert m.texel_world == pytest.approx(0.9)
    assert close(m.projection, sh.ortho(1.1, 1.1 + m.texel_world, -1.3, -1.3 + m.texel_world, -1.01, 0.01))


def test_the_sun_maps_depth_takes_the_region_and_every_caster():
    low = [(x, -3.0, z) for x, _, z in FLOOR]  # the region lower than the casters
    high = ((0.0, 6.0, 0.0), (0.5, 7.0, 0.5))  # outside the footprint, yet in the depth range
    m = sh.sun_map((0.0, 1.0, 0.0), low, [CASTER, high], 5)
    near, far = -7.0 - sh.DEPTH_PAD, 3.0 + sh.DEPTH_PAD
    assert m.projection[2, 2] == pytest.approx(-2.0 / (far - near))
    assert m.projection[2, 3] == pytest.approx(-(far + near) / (far - near))


def test_a_flat_caster_has_a_least_extent():
    point = ((1.5, 0.5, 1.0), (1.5, 0.5, 1.0))
    assert sh.sun_map((0.0, 1.0, 0.0), FLOOR, [point], 1).texel_world == 1e-6


def test_no_sun_map_without_a_region_a_caster_or_a_caster_over_the_region():
    assert sh.sun_map((0.0, 1.0, 0.0), [], [CASTER], 8) is None
    assert sh.sun_map((0.0, 1.0, 0.0), FLOOR, [], 8) is None
    aside = ((6.0, 0.0, 0.0), (7.0, 1.0, 1.0))  # beside the floor seen from above
    assert sh.sun_map((0.0, 1.0, 0.0), FLOOR, [aside], 8) is None


def test_a_slanted_sun_looks_along_minus_its_direction():
    direction = tuple(np.array([0.3, 0.8, 0.5]) / np.linalg.norm([0.3, 0.8, 0.5]))
    m = sh.sun_map(direction, FLOOR, [CASTER], 16)
    assert close(m.view[2, :3], direction)
    assert close(m.view[:3, 3], 0.0)


# --- a point light's faces ---------------------------------------------------------------------------

LIGHT = (0.0, 0.0, 0.0)


def cloud(centre, half=0.5):
    return [
        tuple(c + s * half for c, s in zip(centre, signs))
        for signs in np.ndindex(2, 2, 2)
        for signs in [np.array(signs) * 2 - 1]
    ]


def test_a_face_holds_points_in_front_of_its_near_plane_before_its_far_one():
    px = cloud((3.0, 0.0, 0.0))
    assert sh._face_holds((1.0, 0.0, 0.0), LIGHT, px, far=10.0)
    assert not sh._face_holds((-1.0, 0.0, 0.0), LIGHT, px, far=10.0)  # behind the -x face
    assert not sh._face_holds((1.0, 0.0, 0.0), LIGHT, px, far=2.0)  # beyond far
    assert sh._face_holds((1.0, 0.0, 0.0), LIGHT, px, far=2.6)  # the near side is within far
    assert not sh._face_holds((1.0, 0.0, 0.0), LIGHT, cloud((0.0, 0.0, 0.0), 0.01), far=10.0)  # inside near
    assert sh._face_holds((1.0, 0.0, 0.0), LIGHT, cloud((0.0, 0.0, 0.0), 0.01), far=10.0, near=0.005)
    assert sh._face_holds((0.0, -1.0, 0.0), LIGHT, cloud((0.0, -3.0, 0.0)), far=10.0)
    assert sh._face_holds((0.0, 0.0, 1.0), LIGHT, cloud((0.0, 0.0, 3.0)), far=10.0)
    assert not sh._face_holds((0.0, 0.0, 1.0), LIGHT, cloud((0.0, 3.0, 0.0)), far=10.0)


@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0)])
def test_a_face_does_not_hold_points_beyond_one_of_its_side_planes(axis):
    k = next(i for i in range(3) if axis[i])
    for j in range(3):
        if j == k:
            continue
        for side in (1.0, -1.0):
            centre = [0.0, 0.0, 0.0]
            centre[k] = 2.0 * axis[k]
            centre[j] = side * 4.0  # 63 degrees off the axis: outside the 45-degree side plane
            assert not sh._face_holds(axis, LIGHT, cloud(centre, 0.5), far=10.0), (j, side)
            centre[j] = side * 1.0  # inside the face
            assert sh._face_holds(axis, LIGHT, cloud(centre, 0.5), far=10.0), (j, side)
            straddle = [tuple(centre)] + [tuple(c + (side * 3.0 if i == j else 0.0) for i, c in enumerate(centre))]
            assert sh._face_holds(axis, LIGHT, straddle, far=10.0)


def face_rows(axis, up):
    view = sh.light_view(LIGHT, axis, up)
    return [tuple(float(v) for v in view[i][:3]) for i in range(3)]


def test_a_faces_rectangle_projects_at_unit_distance_and_clips_to_ninety_degrees():
    rows = face_rows(*sh.CUBE_FACES[5])  # -z, up -y: eye x = -world x... worked out by the rows
    pts = [(0.5, 0.25, -2.0), (1.0, -0.5, -4.0)]
    eye = [(sh._dot3(rows[0], p), sh._dot3(rows[1], p), -sh._dot3(rows[2], p)) for p in pts]
    xs, ys = [e[0] / e[2] for e in eye], [e[1] / e[2] for e in eye]
    assert sh._face_rect(LIGHT, rows, pts, 0.1) == (min(xs), min(ys), max(xs), max(ys))
    wide = [(-9.0, 0.0, -2.0), (3.0, 0.1, -2.0)]  # 77 degrees to one side, 56 to the other
    rect = sh._face_rect(LIGHT, rows, wide, 0.1)
    assert rect[0] == -1.0 and rect[2] == 1.0
    tall = [(0.0, -9.0, -2.0), (0.0, 3.0, -2.0)]
    rect = sh._face_rect(LIGHT, rows, tall, 0.1)
    assert rect[1] == -1.0 and rect[3] == 1.0


def test_a_faces_rectangle_cuts_what_crosses_its_near_plane():
    rows = face_rows(*sh.CUBE_FACES[4])  # +z
    ahead, behind = (0.5, 0.0, 2.0), (0.5, 0.0, -2.0)
    rect = sh._face_rect(LIGHT, rows, [ahead, behind], 0.5)
    # the segment crosses z = 0.5 at x = 0.5: at unit distance 1.0 (clipped to the face)
    eye_x = sh._dot3(rows[0], ahead)
    assert rect[0] == pytest.approx(min(eye_x / 2.0, eye_x / 0.5)) and rect[2] == pytest.approx(
        max(eye_x / 2.0, eye_x / 0.5)
    )
    assert sh._face_rect(LIGHT, rows, [behind, (0.0, 0.0, 0.4)], 0.5) is None  # nothing ahead
    assert sh._face_rect(LIGHT, rows, [(0.0, 0.0, 0.5), behind], 0.5) == (0.0, 0.0, 0.0, 0.0)  # on the plane
    aside = [(5.0, 0.0, 2.0), (6.0, 0.0, 2.0)]  # wholly beyond the face's side
    assert sh._face_rect(LIGHT, rows, aside, 0.1) is None
    above = [(0.0, 5.0, 2.0), (0.0, 6.0, 2.0)]
    assert sh._face_rect(LIGHT, rows, above, 0.1) is None


def test_a_faces_window_is_a_power_of_two_fraction_snapped_or_the_whole_face():
    window, texel = sh.face_window((0.1, -0.3, 0.3, -0.2), 8)
    # extent 0.2 over 7 steps: 0.0286, up the ladder to 1/32; corner floored to whole texels
    assert texel == 1.0 / 32.0
    assert window == (3 / 32, -10 / 32, 3 / 32 + 8 / 32, -10 / 32 + 8 / 32)
    assert sh.face_window((-0.9, -0.9, 0.9, 0.9), 8) == ((-1.0, -1.0, 1.0, 1.0), 0.25)  # no finer
    assert sh.face_window((0.0, 0.0, 0.01, 0.01), 1) == ((-1.0, -1.0, 1.0, 1.0), 2.0)
    assert sh.face_window((0.0, 0.0, 0.0, 0.0), 4)[1] == 2.0**-31  # a point: the least extent, 1e-9 / 3


def test_a_windows_texel_just_below_the_whole_faces_is_taken():
    # extent 1.5 / 7 = 0.214: the ladder gives 0.25 = 2 / 8, the whole face's: no finer
    assert sh.face_window((-0.75, -0.75, 0.75, 0.75), 8) == ((-1.0, -1.0, 1.0, 1.0), 0.25)
    assert sh.face_window((0.0, 0.0, 1.0, 1.0), 8) == ((-1.0, -1.0, 1.0, 1.0), 0.25)  # not (0, 0, 2, 2)
    # 0.8 / 7 = 0.114: 0.125 < 0.25
    window, texel = sh.face_window((-0.4, 0.0, 0.4, 0.1), 8)
    assert texel == 0.125 and window == (-0.5, 0.0, 0.5, 1.0)


def test_a_windows_texel_takes_the_larger_side():
    # 0.1 wide, 0.5 tall, over 7 steps: 0.071, up the ladder to 1/8 (the width alone: 1/64)
    assert sh.face_window((0.3, 0.2, 0.4, 0.7), 8) == ((0.25, 0.125, 1.25, 1.125), 0.125)
    # y1 + y0 (1.2) would give 1/4: the whole face
    assert sh.face_window((0.3, 0.55, 0.4, 0.65), 8)[1] == 1.0 / 64.0


def test_a_two_texel_face_is_fitted_too():
    assert sh.face_window((0.1, 0.1, 0.2, 0.2), 2) == ((0.0, 0.0, 0.25, 0.25), 0.125)


def test_point_maps_far_plane_and_faces():
    region = [(x, -1.0, z) for x in (-2.0, 2.0) for z in (-2.0, 2.0)]  # a floor below the light
    caster = ((0.5, -1.0, 0.5), (1.0, -0.5, 3.5))
    faces = sh.point_maps(LIGHT, region, [caster], 16)
    assert len(faces) == 6
    assert faces[2] is None  # +y sees nothing in view
    assert faces[3] is not None  # -y: the caster over the floor
    reach = 3.5 + sh.DEPTH_PAD  # the farthest corner along an axis: the caster's z
    for f in faces:
        if f is not None:
            a, b = f.projection[2, 2], f.projection[2, 3]
            near, far = b / (a - 1.0), b / (a + 1.0)
            assert near == pytest.approx(sh.POINT_NEAR) and far == pytest.approx(reach)
            assert f.size == 16
    closer = sh.point_maps(LIGHT, region, [caster], 16, near=1.0 / 1024)
    a, b = closer[3].projection[2, 2], closer[3].projection[2, 3]
    assert b / (a - 1.0) == pytest.approx(1.0 / 1024)
    assert sh.point_maps(LIGHT, [], [caster], 16) is None
    assert sh.point_maps(LIGHT, region, [], 16) is None


def test_a_point_maps_far_plane_is_at_least_twice_its_near():
    tiny = [(x, y, z) for x in (0.001, 0.002) for y in (-0.002, -0.001) for z in (-0.001, 0.001)]
    faces = sh.point_maps(LIGHT, tiny, [((0.001, -0.002, -0.001), (0.002, -0.001, 0.001))], 4, near=0.0001)
    f = next(f for f in faces if f is not None)
    a, b = f.projection[2, 2], f.projection[2, 3]
    assert b / (a + 1.0) == pytest.approx(0.002 + sh.DEPTH_PAD)
    faces = sh.point_maps(LIGHT, tiny, [((0.001, -0.002, -0.001), (0.002, -0.001, 0.001))], 4, near=0.01)
    assert faces is None  # everything inside the near cube: no face holds it


def test_each_face_looks_along_its_axis_and_is_fitted_to_the_casters_part():
    region = [(x, y, z) for x in (-3.0, 3.0) for y in (-3.0, 3.0) for z in (-3.0, 3.0)]  # all around
    caster = ((1.5, -0.25, -0.25), (2.0, 0.25, 0.25))  # on +x only
    faces = sh.point_maps(LIGHT, region, [caster], 64)
    assert [f is not None for f in faces] == [True, False, False, False, False, False]
    f = faces[0]
    assert close(f.view[2, :3], [-1.0, 0.0, 0.0])
    window_width = 2.0 / f.projection[0, 0]
    assert window_width == pytest.approx(64 * f.texel_world) and f.texel_world < 2.0 / 64
    # the caster's near face spans 0.25 / 1.5 each way at unit distance: inside the window
    left = (f.projection[0, 2] - 1.0) / f.projection[0, 0]
    assert left <= -0.25 / 1.5 and left + window_width >= 0.25 / 1.5


def test_no_face_when_the_casters_part_is_out_of_what_the_face_sees():
    region = [(x, -1.0, z) for x in (2.0, 3.0) for z in (-0.5, 0.5)]  # a patch on +x, below
    caster = ((-3.0, -1.0, -0.5), (-2.0, 0.0, 0.5))  # on -x: can hide nothing in view
    assert sh.point_maps(LIGHT, region, [caster], 16) is None


def test_a_face_holds_points_exactly_on_its_near_far_and_side_planes():
    axis = (1.0, 0.0, 0.0)
    assert sh._face_holds(axis, LIGHT, [(sh.POINT_NEAR, 0.0, 0.0)], far=10.0)
    assert sh._face_holds(axis, LIGHT, [(10.0, 0.0, 0.0)], far=10.0)
    assert sh._face_holds(axis, LIGHT, [(2.0, 2.0, 0.0), (3.0, 3.0, 0.5)], far=10.0)  # on the +y side plane
    assert sh._face_holds(axis, LIGHT, [(2.0, 0.0, -2.0), (3.0, 0.5, -3.0)], far=10.0)  # on the -z side plane


def test_a_face_holds_points_between_half_and_all_of_its_side_angle():
    axis = (0.0, 0.0, 1.0)
    assert sh._face_holds(axis, LIGHT, cloud((1.5, 0.0, 2.0), 0.1), far=10.0)  # x / z from 0.67 to 0.84
    assert sh._face_holds(axis, LIGHT, cloud((-1.5, 0.0, 2.0), 0.1), far=10.0)
    assert sh._face_holds(axis, LIGHT, cloud((0.0, -1.5, 2.0), 0.1), far=10.0)


def test_a_faces_rectangle_cuts_a_segment_at_its_near_plane_where_it_crosses():
    rows = face_rows(*sh.CUBE_FACES[4])  # +z: eye (x, -y, z)
    assert close(rows, [(1, 0, 0), (0, -1, 0), (0, 0, -1)])
    ahead, behind = (0.5, 0.3, 2.0), (-1.0, -0.6, -2.0)
    # t = (2 - 0.5) / 4: the cut at (-0.0625, 0.0375) in the face's eye, at z = 0.5
    assert close(sh._face_rect(LIGHT, rows, [ahead, behind], 0.5), (-0.125, -0.15, 0.25, 0.075))


A_POINT, B_POINT = (4.0, 0.0, 2.0), (-2.0, 0.0, -1.0)  # beyond the +z face's side, and behind it


def test_a_face_its_planes_cannot_rule_out_may_still_see_nothing():
    rows = face_rows(*sh.CUBE_FACES[4])
    assert sh._face_holds((0.0, 0.0, 1.0), LIGHT, [A_POINT, B_POINT], far=10.0)
    assert sh._face_rect(LIGHT, rows, [A_POINT, B_POINT], sh.POINT_NEAR) is None


def test_a_face_that_sees_none_of_the_region_has_no_map_and_the_faces_after_it_are_fitted():
    region = [A_POINT, B_POINT, (0.0, 0.0, -3.0), (0.3, 0.3, -3.0)]
    casters = [((-0.5, -0.5, 1.0), (0.5, 0.5, 2.0)), ((-0.5, -0.5, -2.5), (0.5, 0.5, -2.0))]
    faces = sh.point_maps(LIGHT, region, casters, 8)
    assert len(faces) == 6 and faces[4] is None and faces[5] is not None


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_point_lights_far_plane_is_past_the_farthest_corner_along_any_axis(axis):
    far_point = [0.0, 0.0, 0.0]
    far_point[axis] = -7.0  # the farthest thing, along this axis
    region = [tuple(far_point)] + [(x, y, z) for x in (1.0, 1.5) for y in (-0.2, 0.2) for z in (-0.2, 0.2)]
    caster = ((0.5, -0.1, -0.1), (0.6, 0.1, 0.1))
    faces = sh.point_maps(LIGHT, region, [caster], 8)
    f = faces[0]  # +x: the caster over the region's near part
    a, b = f.projection[2, 2], f.projection[2, 3]
    assert b / (a + 1.0) == pytest.approx(7.0 + sh.DEPTH_PAD)


def test_a_point_lights_far_plane_is_at_least_twice_its_near_distance():
    region = [(x, y, z) for x in (0.021, 0.025) for y in (-0.001, 0.001) for z in (-0.001, 0.001)]
    caster = ((0.0205, -0.0005, -0.0005), (0.0206, 0.0005, 0.0005))
    f = sh.point_maps(LIGHT, region, [caster], 8)[0]
    a, b = f.projection[2, 2], f.projection[2, 3]
    assert b / (a + 1.0) == pytest.approx(2.0 * sh.POINT_NEAR)  # the reach, 0.025 + DEPTH_PAD, is less


def test_a_sun_nearly_straight_overhead_takes_the_fallback_at_exactly_the_threshold():
    x = 1e-6
    assert math.sqrt(x * x) == x  # |forward x up| is exactly the threshold
    m = sh.light_view((0.0, 0.0, 0.0), (x, -1.0, 0.0), (0.0, 1.0, 0.0))
    assert close(m[0, :3], [1.0, x, 0.0], 1e-9)  # the fallback's side, not (0, 0, 1)


def test_a_region_touching_the_frustums_near_plane_lists_each_corner_once():
    box = ((-0.5, -0.5, -3.0), (0.5, 0.5, -1.0))  # its front face in the near plane
    region = sh.visible_region(VIEW, PROJECTION, box)
    assert point_set(region) == point_set(sh.box_corners(box))
