"""frame/shadow_faces.py's rules as functions of their inputs, on stand-in meshes (a part's
closure and cover boxes given by hand): which lights come near which parts, and which parts the
maps may take front faces only of. test_shadow_faces.py checks the builder's use of them on the
game's meshes (slower: it loads and describes the scenes)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from dodgeshade.frame import shadow_faces as sf
from dodgeshade.frame.meshes import CLOSED, OPEN, OPEN_ON_FLOOR

UNIT = ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
EYE = np.eye(4)


def mesh(covers, closures=None, sway=0.0):
    """A stand-in MeshData: per part its cover boxes (widened by `sway` x the wobble in x and z)."""

    def widened(wobble):
        r = sway * abs(wobble)
        return tuple(
            tuple(((lo[0] - r, lo[1], lo[2] - r), (hi[0] + r, hi[1], hi[2] + r)) for lo, hi in part) for part in covers
        )

    def whole(wobble):
        every = [b for part in widened(wobble) for b in part]
        if not every:
            return None
        return tuple(min(b[0][k] for b in every) for k in range(3)), tuple(
            max(b[1][k] for b in every) for k in range(3)
        )

    return SimpleNamespace(
        cover_boxes=widened, cover_box=whole, closures=lambda: tuple(closures or [CLOSED] * len(covers))
    )


def moved(x=0.0, y=0.0, z=0.0, sx=1.0) -> np.ndarray:
    m = np.diag([sx, 1.0, 1.0, 1.0])
    m[:3, 3] = (x, y, z)
    return m


def test_identity_is_told_apart_from_any_other_matrix():
    assert sf._is_identity(EYE) and sf._is_identity(EYE.tolist())
    for i in range(4):
        for j in range(4):
            other = EYE.copy()
            other[i, j] += 0.5
            assert not sf._is_identity(other), (i, j)


def test_a_box_is_near_a_light_whose_widened_cube_meets_it_on_every_axis():
    reach = sf.CLEARANCE
    for k in range(3):
        for side, edge in ((1.0, 1.0), (-1.0, 0.0)):
            light = [0.5, 0.5, 0.5]
            light[k] = edge + side * (reach * 0.99)
            assert sf.box_near_light(UNIT, tuple(light)), (k, side)
            light[k] = edge + side * (reach * 1.01)
            assert not sf.box_near_light(UNIT, tuple(light)), (k, side)
            light[k] = edge + side * reach  # touching counts
            assert sf.box_near_light(UNIT, tuple(light), reach), (k, side)
    assert sf.box_near_light(UNIT, (1.5, 0.5, 0.5), 0.5) and not sf.box_near_light(UNIT, (1.5, 0.5, 0.5), 0.4)
    assert sf.CLEARANCE == 2.0 * sf.POINT_NEAR


def test_near_lights_names_the_parts_each_light_comes_near():
    m = mesh([[UNIT], [((5.0, 0.0, 0.0), (6.0, 1.0, 1.0)), ((8.0, 0.0, 0.0), (9.0, 1.0, 1.0))]])
    lights = [(0.5, 1.01, 0.5), (9.0, 0.5, 1.02), (20.0, 0.0, 0.0), (3.0, 0.5, 0.5)]
    assert sf.near_lights(m, [EYE], 0.0, lights) == (frozenset({0}), frozenset({1}))
    assert sf.near_lights(m, [EYE], 0.0, []) == (frozenset(), frozenset())
    assert sf.near_lights(m, [moved(x=2.5)], 0.0, lights) == (frozenset({3}), frozenset())
    # two models: each part takes the lights of either
    assert sf.near_lights(m, [EYE, moved(x=2.5)], 0.0, lights) == (frozenset({0, 3}), frozenset({1}))
    # a first model near no light does not end the search
    assert sf.near_lights(m, [moved(x=50.0), EYE], 0.0, lights) == (frozenset({0}), frozenset({1}))
    # a light near the whole mesh's box but near none of its parts' boxes
    assert sf.near_lights(m, [EYE], 0.0, [(7.0, 0.5, 0.5)]) == (frozenset(), frozenset())


def test_near_lights_moves_boxes_by_a_model_that_is_not_the_identity():
    m = mesh([[UNIT]])
    assert sf.near_lights(m, [moved(sx=3.0)], 0.0, [(2.5, 0.5, 0.5)]) == (frozenset({0}),)
    assert sf.near_lights(m, [EYE], 0.0, [(2.5, 0.5, 0.5)]) == (frozenset(),)


def test_near_lights_takes_the_sway_into_account():
    m = mesh([[UNIT]], sway=1.0)
    light = (1.2, 0.5, 0.5)
    assert sf.near_lights(m, [EYE], 0.0, [light]) == (frozenset(),)
    assert sf.near_lights(m, [EYE], 0.3, [light]) == (frozenset({0}),)


def test_a_mesh_of_no_triangle_is_near_nothing():
    empty = mesh([[]])
    assert sf.near_lights(empty, [EYE], 0.0, [(0.0, 0.0, 0.0)]) == (frozenset(),)


def test_lights_near_asks_only_the_casting_draws():
    meshes = {"a": mesh([[UNIT]]), "b": mesh([[((5.0, 0.0, 0.0), (6.0, 1.0, 1.0))]])}
    lights = [(0.5, 1.0, 0.5), (5.5, 1.0, 0.5), (9.0, 9.0, 9.0)]

    def draw(name, casts=True):
        return SimpleNamespace(mesh=name, models=[EYE], wobble=0.0, casts_shadow=casts)

    assert sf.lights_near([draw("a"), draw("b")], meshes, lights) == (True, True, False)
    assert sf.lights_near([draw("a"), draw("b", casts=False)], meshes, lights) == (True, False, False)
    assert sf.lights_near([], meshes, lights) == (False, False, False)


def test_front_faces_only_for_closed_parts_far_from_lights_under_models_that_keep_handedness():
    m = mesh([[UNIT], [UNIT], [UNIT]], [CLOSED, OPEN_ON_FLOOR, OPEN])
    far = [(20.0, 20.0, 20.0)]
    assert sf.front_only_parts(m, [EYE], 0.0, far, False) == (True, True, False)
    assert sf.front_only_parts(m, [EYE], 0.0, far, True) == (True, False, False)  # a light below the floor
    assert sf.front_only_parts(m, [EYE], 0.0, [(0.5, 1.0, 0.5)], False) == (False, False, False)  # near
    assert sf.front_only_parts(m, [moved(sx=-1.0)], 0.0, far, False) == (False, False, False)  # mirrored
    assert sf.front_only_parts(m, [EYE, moved(sx=-1.0)], 0.0, far, False) == (False, False, False)
    assert sf.front_only_parts(m, [moved(x=3.0, z=2.0)], 0.0, far, False) == (True, True, False)
    assert sf.front_only_parts(m, [moved(sx=0.0)], 0.0, far, False) == (False, False, False)  # flattened


def test_open_on_the_floor_needs_every_model_to_keep_the_floor_plane():
    m = mesh([[UNIT]], [OPEN_ON_FLOOR])
    far = [(20.0, 20.0, 20.0)]
    raised = moved(y=0.5)
    tilted = EYE.copy()
    tilted[1, 2] = 0.1
    assert sf.front_only_parts(m, [raised], 0.0, far, False) == (False,)
    assert sf.front_only_parts(m, [tilted], 0.0, far, False) == (False,)
    assert sf.front_only_parts(m, [EYE, raised], 0.0, far, False) == (False,)
    assert sf.front_only_parts(m, [moved(x=4.0, z=-1.0)], 0.0, far, False) == (True,)


def test_front_only_parts_takes_the_callers_near_lights():
    m = mesh([[UNIT], [UNIT]])
    far = [(20.0, 20.0, 20.0)]
    assert sf.front_only_parts(m, [EYE], 0.0, far, False, near=(frozenset({0}), frozenset())) == (False, True)
    assert sf.front_only_parts(m, [EYE], 0.0, [(0.5, 1.0, 0.5)], False, near=(frozenset(), frozenset())) == (True, True)
