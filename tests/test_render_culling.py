"""Culling and chunk order change no pixel: the GL renderer drawing the map's meshes chunk by
chunk, only those in view (in index order, and nearest first), gives the very bytes of today's
naive path (the whole meshes, cells in map order), on both bundled arenas, in all three
cameras, and with the party-mode sway; and it submits fewer triangles where the camera sees
part of the map."""

import dataclasses

import numpy as np
import pytest

from dodgeshade.bench.culling import NAIVE_CHUNK, _renderer, scene_frames

SIZE = (320, 240)


def renderer(config, resources, culling, nearest_first=False):
    return _renderer(config, resources, "osmesa", culling, SIZE, nearest_first)


def swaying(frame, amplitude=0.3):
    draws = tuple(dataclasses.replace(d, wobble=amplitude) if d.mesh == "walls" else d for d in frame.draws)
    return dataclasses.replace(frame, draws=draws, wobble_phase=0.4)


def check_culled_against_naive(scene, camera, count, nearest_first=False):
    config, naive_res, naive_frames = scene_frames(scene, camera, count, size=SIZE, chunk_cells=NAIVE_CHUNK)
    _, res, frames = scene_frames(scene, camera, count, size=SIZE)
    naive, culled = renderer(config, naive_res, False), renderer(config, res, True, nearest_first)
    try:
        submitted = []
        for a, b in zip(naive_frames + [swaying(naive_frames[0])], frames + [swaying(frames[0])]):
            expected, _, naive_stats = naive.render(a)
            expected = expected.copy()
            got, _, stats = culled.render(b)
            assert np.array_equal(got, expected)
            submitted.append((stats.triangles, naive_stats.triangles))
    finally:
        naive.delete()
        culled.delete()
    if camera == "top":  # the whole arena is in view
        assert all(c == n for c, n in submitted)
    else:
        assert all(c < n for c, n in submitted)


def test_culled_frames_are_the_naive_frames_in_the_follow_camera():
    check_culled_against_naive("default", "follow", 1)


def test_culling_the_colour_pass_leaves_the_shadow_maps_whole():
    """The shadow maps draw every caster from the same index buffers the colour pass culls."""
    check_culled_against_naive("shadows", "first", 4)


@pytest.mark.parametrize("scene", ["default", "crowded"])
@pytest.mark.parametrize("camera", ["follow", "top", "first"])
@pytest.mark.parametrize("nearest_first", [False, True])
def test_culled_frames_are_the_naive_frames_byte_for_byte(scene, camera, nearest_first):
    check_culled_against_naive(scene, camera, 3, nearest_first)
