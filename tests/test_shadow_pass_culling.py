"""Which caster instances a shadow map takes (render/shadow_pass.py): every instance that can
shadow a point in view, whatever the party sway does to it, and from a point light every one
between the light and what is in view. Checked without GL, on the boxes the pass culls by: a
box that is too small drops a shadow, one too large only costs time."""

import numpy as np

from dodgeshade.frame.shadows import ShadowMap
from dodgeshade.reference.render import wobbled
from dodgeshade.render.shadow_pass import caster_corners, clip_matrix, in_frustum, reaches_view


def yawed(x: float, z: float, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s, x], [0.0, 1.0, 0.0, 0.0], [-s, 0.0, c, z], [0.0, 0.0, 0.0, 1.0]])


def test_a_swaying_casters_box_holds_every_vertex_the_shader_sways():
    rng = np.random.default_rng(7)
    positions = rng.uniform((-0.4, 0.0, -0.3), (0.4, 1.8, 0.3), (400, 3))  # a tall caster, as the player
    bounds = (tuple(positions.min(axis=0)), tuple(positions.max(axis=0)))
    models = np.stack([yawed(2.0, -1.0, 0.0), yawed(-3.0, 4.0, 0.7), yawed(5.5, 2.5, 2.2)])
    amplitude = 0.4  # the config's largest party wobble_amplitude
    corners = caster_corners(bounds, amplitude, models)
    lo, hi = corners[..., :3].min(axis=1), corners[..., :3].max(axis=1)
    outside_rest = 0
    for phase in np.linspace(0.0, 1.0, 24, endpoint=False):
        local = np.c_[wobbled(positions, amplitude, phase), np.ones(len(positions))]
        for k, model in enumerate(models):
            world = (local @ model.T)[:, :3]
            assert (world >= lo[k] - 1e-9).all() and (world <= hi[k] + 1e-9).all(), (phase, k)
        rest = (np.c_[positions, np.ones(len(positions))] @ models[0].T)[:, :3]
        swayed = (local @ models[0].T)[:, :3]
        outside_rest += int(((swayed < rest.min(axis=0) - 1e-6) | (swayed > rest.max(axis=0) + 1e-6)).any())
    assert outside_rest > 0, "the sway never left the box at rest: the test could not fail"
    assert np.allclose(caster_corners(bounds, 0.0, models), np.einsum("nij,kj->nki", models, _box(*bounds)))


def _face(light) -> ShadowMap:
    """A stand-in map for a point light's face (reaches_view reads no matrix of a point light's)."""
    return ShadowMap(view=np.eye(4), projection=np.eye(4), size=64, texel_world=0.1)


def _box(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.array([[(lo, hi)[k & 1][0], (lo, hi)[k >> 1 & 1][1], (lo, hi)[k >> 2 & 1][2], 1.0] for k in range(8)])


REGION = _box((0.0, 0.0, 0.0), (4.0, 0.5, 3.0))[:, :3]  # what the camera sees: the floor before it


def test_a_point_light_keeps_every_caster_between_it_and_what_is_in_view():
    light = np.array([2.0, 6.0, 1.5])
    boxes = np.stack(
        [
            _box((1.5, 3.0, 1.0), (2.5, 3.5, 2.0)),  # halfway up to the light, above the region: keeps
            _box((3.5, 5.0, 2.8), (3.9, 5.5, 3.2)),  # near the light, beside the region's box
            _box((9.0, 0.0, 9.0), (10.0, 1.0, 10.0)),  # far aside: no segment to the light meets it
            _box((1.5, 7.0, 1.0), (2.5, 8.0, 2.0)),  # beyond the light
        ]
    )
    assert reaches_view(_face(light), REGION, light, boxes).tolist() == [True, True, False, False]


def test_every_box_on_a_segment_from_a_point_in_view_to_the_light_is_kept():
    rng = np.random.default_rng(3)
    for _ in range(20):
        light = rng.uniform((-6.0, 1.0, -6.0), (10.0, 8.0, 9.0))
        seen = rng.uniform(REGION.min(axis=0), REGION.max(axis=0), (200, 3))
        on_the_way = seen + rng.uniform(0.0, 1.0, (200, 1)) * (light - seen)
        boxes = np.stack([_box(q - 0.01, q + 0.01) for q in on_the_way])
        assert reaches_view(_face(light), REGION, light, boxes).all(), light


def test_a_maps_clip_matrix_is_its_projection_after_its_view(rng):
    view, projection = np.eye(4), np.eye(4)
    view[:3] = rng.uniform(-1, 1, (3, 4))
    projection[:3] = rng.uniform(-1, 1, (3, 4))
    m = ShadowMap(view=view, projection=projection, size=8, texel_world=0.5)
    assert np.allclose(clip_matrix(m), projection @ view, rtol=0, atol=1e-15)


# in_frustum with the identity as the clip matrix: the clip volume is the cube |x|, |y|, |z| <= 1.
SIDES = [(axis, sign) for axis in range(3) for sign in (1.0, -1.0)]


def _shifted(axis: int, offset: float, half: float = 0.5) -> np.ndarray:
    centre = np.zeros(3)
    centre[axis] = offset
    return _box(centre - half, centre + half)


def test_a_box_wholly_beyond_one_plane_of_the_clip_volume_is_dropped():
    for axis, sign in SIDES:
        beyond, straddling, inside = _shifted(axis, sign * 2.0), _shifted(axis, sign * 1.2), _shifted(axis, 0.0)
        boxes = np.stack([beyond, straddling, inside])
        assert in_frustum(np.eye(4), boxes).tolist() == [False, True, True], (axis, sign)


def test_a_box_beyond_the_clip_volume_in_w_is_compared_with_its_w():
    clip = np.diag([1.0, 1.0, 1.0, 3.0])  # the volume is |x|, |y|, |z| <= 3
    for axis, sign in SIDES:
        boxes = np.stack([_shifted(axis, sign * 2.0), _shifted(axis, sign * 4.0)])
        assert in_frustum(clip, boxes).tolist() == [True, False], (axis, sign)


def test_a_box_across_the_volume_and_one_diagonal_to_it_are_kept():
    across = _box((-5.0, -0.2, -0.2), (5.0, 0.2, 0.2))  # corners beyond both x planes, none wholly
    corner = _box((0.9, 0.9, 0.9), (1.5, 1.5, 1.5))  # only its lowest corner inside
    assert in_frustum(np.eye(4), np.stack([across, corner])).tolist() == [True, True]


def test_in_frustum_takes_every_map_at_once():
    clips = np.stack([np.eye(4), np.diag([1.0, 1.0, 1.0, 3.0])])
    boxes = np.stack([_shifted(0, 2.0), _shifted(1, -4.0), _shifted(2, 0.0)])
    assert in_frustum(clips, boxes).tolist() == [[False, False, True], [True, False, True]]


def _sun(towards) -> ShadowMap:
    view = np.eye(4)
    view[2, :3] = towards  # the sun's view looks down -z: row 2 points to the sun
    return ShadowMap(view=view, projection=np.eye(4), size=64, texel_world=0.1)


def test_the_sun_keeps_a_box_no_farther_from_it_than_the_regions_farthest_point():
    sun = _sun((0.0, 1.0, 0.0))  # overhead: larger y is nearer the sun
    boxes = np.stack([
        _box((1.0, 0.2, 1.0), (2.0, 1.0, 2.0)),  # above the region's lowest point
        _box((1.0, -3.0, 1.0), (2.0, -1.0, 2.0)),  # wholly below the region
        _box((1.0, -1.0, 1.0), (2.0, -1e-7, 2.0)),  # below by less than the slack
        _box((1.0, -1.0, 1.0), (2.0, -1e-5, 2.0)),  # below by more
    ])  # fmt: skip
    assert reaches_view(sun, REGION, None, boxes).tolist() == [True, False, True, False]
    slanted = _sun((0.0, 0.6, 0.8))
    deep = np.stack([boxes[0], _box((1.0, -30.0, 1.0), (2.0, -20.0, 2.0))])
    assert reaches_view(slanted, REGION, None, deep).tolist() == [True, False]


def _beyond(edge, axis: int, sign: float, gap: float) -> np.ndarray:
    """A unit-thick box whose nearest face is `gap` beyond `edge` along the axis's side."""
    near = edge.copy()
    near[axis] += sign * gap
    far = near.copy()
    far[axis] += sign * 1.0
    return _box(np.minimum(near, far), np.maximum(near, far))


def test_a_point_lights_box_has_a_slack_on_every_side():
    light = np.array([2.0, 6.0, 1.5])
    lo, hi = np.minimum(REGION.min(axis=0), light), np.maximum(REGION.max(axis=0), light)
    for axis in range(3):
        for sign, edge in ((1.0, hi), (-1.0, lo)):
            boxes = np.stack([_beyond(edge, axis, sign, 1e-7), _beyond(edge, axis, sign, 1e-5)])
            kept = reaches_view(_face(light), REGION, light, boxes)
            assert kept.tolist() == [True, False], (axis, sign)


def test_a_flat_box_lying_on_a_plane_of_the_clip_volume_is_kept():
    for axis, sign in SIDES:
        lo, hi = np.full(3, -0.5), np.full(3, 0.5)
        lo[axis] = hi[axis] = sign * 1.0  # all its corners on the plane
        assert in_frustum(np.eye(4), _box(lo, hi)[None]).tolist() == [True], (axis, sign)


def test_in_frustum_applies_the_clip_matrix_not_its_transpose():
    shift = np.eye(4)
    shift[0, 3] = 3.0  # clip x = x + 3 w: the volume is -4 <= x <= -2
    assert in_frustum(shift, np.stack([_shifted(0, -3.0), _shifted(0, 0.0)])).tolist() == [True, False]
    clips = np.stack([shift, np.eye(4)])
    assert in_frustum(clips, np.stack([_shifted(0, -3.0), _shifted(0, 0.0)])).tolist() == [[True, False], [False, True]]


def test_the_sun_keeps_a_box_exactly_at_the_slack():
    sun = _sun((0.0, 1.0, 0.0))
    box = _box((1.0, -1.0, 1.0), (2.0, -1e-6, 2.0))  # its top exactly 1e-6 below the region's lowest point
    assert reaches_view(sun, REGION, None, box[None]).tolist() == [True]


def test_a_point_lights_box_is_per_axis_and_kept_exactly_at_its_slack():
    region = _box((2.0, 3.0, 4.0), (3.0, 3.5, 5.0))[:, :3]  # away from 0 on every axis
    light = np.array([2.5, 6.0, 4.5])
    lo = np.minimum(region.min(axis=0), light) - 1e-6
    hi = np.maximum(region.max(axis=0), light) + 1e-6
    below_x = _box((1.0, 3.0, 4.0), (1.5, 3.5, 5.0))  # above the region's least coordinate (2), left of it in x
    below_y = _box((2.2, 2.2, 4.2), (2.8, 2.8, 4.8))  # below the region in y (3), above its least coordinate
    assert reaches_view(_face(light), region, light, np.stack([below_x, below_y])).tolist() == [False, False]
    touching_lo = _box(lo - 1.0, (lo[0], hi[1], hi[2]))  # its highest x exactly at lo
    touching_hi = _box((hi[0], lo[1], lo[2]), hi + 1.0)  # its lowest x exactly at hi
    assert reaches_view(_face(light), region, light, np.stack([touching_lo, touching_hi])).tolist() == [True, True]
