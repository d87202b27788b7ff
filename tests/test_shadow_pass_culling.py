"""Which caster instances a shadow map takes (render/shadow_pass.py): every instance that can
shadow a point in view, whatever the party sway does to it, and from a point light every one
between the light and what is in view. Checked without GL, on the boxes the pass culls by: a
box that is too small drops a shadow, one too large only costs time."""

import numpy as np

from dodgeshade.frame.shadows import ShadowMap
from dodgeshade.reference.render import wobbled
from dodgeshade.render.shadow_pass import caster_corners, reaches_view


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
