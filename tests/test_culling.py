"""Chunks of the map's meshes and the CPU frustum test (dodgeshade.frame.chunks, culling):
conservative (no box with a point in view is dropped), exact where it must be, and a drawing
order that both renderers can follow."""

import numpy as np
import pytest
from conftest import make_config

from dodgeshade.frame.chunks import Chunks, cell_groups, chunk_order, triangle_permutation, triangle_ranges
from dodgeshade.frame.culling import aabb_in_frustum, aabbs_in_frustum, clip_matrix, eye_position, frustum_planes
from dodgeshade.frame.description import look_at, perspective
from dodgeshade.frame.meshes import floor_mesh, wall_mesh

MAP = """
##########
#P...#...#
#.##.#.#.#
#....E...#
##########
"""
VIEW = look_at((2.0, 1.5, 6.0), (5.0, 0.0, 2.0), (0.0, 1.0, 0.0))
PROJECTION = perspective(0.9, 4 / 3, 0.1, 50.0)


def inside(clip, points):
    """Points strictly within the view volume of a world -> clip matrix."""
    c = np.c_[points, np.ones(len(points))] @ clip.T
    w = c[:, 3:4]
    return np.all((c[:, :3] > -w) & (c[:, :3] < w), axis=1) & (w[:, 0] > 0)


def test_frustum_planes_agree_with_the_clip_test():
    clip = clip_matrix(PROJECTION, VIEW)
    planes = frustum_planes(clip)
    points = np.random.default_rng(1).uniform(-10, 10, size=(5000, 3))
    by_planes = np.all(np.c_[points, np.ones(len(points))] @ planes.T >= 0, axis=1)
    assert (by_planes == inside(clip, points)).mean() > 0.999  # equal but for points on a plane
    assert inside(clip, points).sum() > 100


def test_clip_matrix_is_projection_times_view():
    assert np.allclose(clip_matrix(PROJECTION, VIEW), PROJECTION @ VIEW, rtol=0, atol=1e-12)


def test_eye_position_inverts_look_at():
    assert np.allclose(eye_position(VIEW), (2.0, 1.5, 6.0), atol=1e-12)


def test_a_box_with_any_point_in_view_is_kept():
    rng = np.random.default_rng(2)
    clip = clip_matrix(PROJECTION, VIEW)
    planes = frustum_planes(clip)
    lo = rng.uniform(-12, 12, size=(3000, 3))
    hi = lo + rng.uniform(0.01, 3, size=(3000, 3))
    kept = aabbs_in_frustum(planes, lo, hi)
    samples = lo[:, None] + (hi - lo)[:, None] * rng.uniform(0, 1, size=(3000, 64, 3))
    seen = inside(clip, samples.reshape(-1, 3)).reshape(3000, 64).any(axis=1)
    assert seen.sum() > 100 and (~kept).sum() > 100  # both kinds occur
    assert not np.any(seen & ~kept)


def test_boxes_behind_the_camera_or_far_to_the_side_are_dropped():
    planes = frustum_planes(clip_matrix(PROJECTION, VIEW))
    assert aabb_in_frustum(planes, (4.5, 0, 1.5), (5.5, 1, 2.5))  # the target
    assert not aabb_in_frustum(planes, (1.0, 0, 9.0), (3.0, 1, 11.0))  # behind the eye
    assert not aabb_in_frustum(planes, (40.0, 0, -40.0), (41.0, 1, -39.0))


def test_cells_group_by_block_in_reading_order():
    groups = cell_groups([(0, 0), (0, 5), (1, 1), (5, 0), (0, 4)], 4)
    assert groups == [[(0, 0), (1, 1)], [(0, 5), (0, 4)], [(5, 0)]]


@pytest.mark.parametrize("size", [1, 2, 4, 1 << 30])
def test_chunks_partition_the_static_meshes_and_bound_their_vertices(size):
    arena = make_config(MAP).arena
    for mesh in (wall_mesh(arena, size), floor_mesh(arena, 0.5, size)):
        part, chunks = mesh.parts[0], mesh.chunks
        assert chunks.triangles == part.triangle_count and chunks.first[0] == 0
        assert np.array_equal(chunks.first[1:], (chunks.first + chunks.count)[:-1])
        for f, n, lo, hi in zip(chunks.first, chunks.count, chunks.lo, chunks.hi):
            corners = part.positions[part.indices[f : f + n].reshape(-1)]
            assert np.all(corners >= lo) and np.all(corners <= hi)


def top_cells(mesh):
    """The wall cells in the order their top faces come in the mesh."""
    part = mesh.parts[0]
    tops = part.indices[::2][part.normals[part.indices[::2, 0], 1] > 0.5]
    corner = part.positions[tops].min(axis=1)
    return [(int(z), int(x)) for x, _, z in corner]


def test_one_chunk_is_todays_mesh_in_map_order():
    arena = make_config(MAP).arena
    whole = wall_mesh(arena, 1 << 30)
    assert len(whole.chunks) == 1
    assert top_cells(whole) == [tuple(cell) for cell in arena.wall_cells]
    chunked = wall_mesh(arena, 2)
    assert top_cells(chunked) != top_cells(whole)
    assert sorted(top_cells(chunked)) == sorted(top_cells(whole))
    assert chunked.parts[0].triangle_count == whole.parts[0].triangle_count


def test_the_sway_widens_wall_boxes_by_the_amplitude():
    arena = make_config(MAP).arena
    walls, floor = wall_mesh(arena, 2).chunks, floor_mesh(arena, 0.5, 2).chunks
    lo, hi = walls.bounds(-0.25)
    assert np.allclose(lo, walls.lo - [0.25, 0, 0.25]) and np.allclose(hi, walls.hi + [0.25, 0, 0.25])
    assert floor.bounds(0.25)[0] is floor.lo  # the floor (y = 0) does not sway


def test_the_order_draws_each_chunk_once_in_index_order():
    arena = make_config(MAP).arena
    chunks = wall_mesh(arena, 1).chunks
    drawn, culled = chunk_order(chunks, VIEW, PROJECTION, np.eye(4)[None])
    assert sorted(np.concatenate([drawn, culled])) == list(range(len(chunks)))
    assert len(drawn) and len(culled)
    assert list(drawn) == sorted(drawn) and list(culled) == sorted(culled)


def test_nearest_first_sorts_the_drawn_chunks_by_distance():
    arena = make_config(MAP).arena
    chunks = wall_mesh(arena, 1).chunks
    in_order, _ = chunk_order(chunks, VIEW, PROJECTION, np.eye(4)[None])
    drawn, _ = chunk_order(chunks, VIEW, PROJECTION, np.eye(4)[None], nearest_first=True)
    assert sorted(drawn) == list(in_order) and list(drawn) != list(in_order)
    eye = np.array([2.0, 1.5, 6.0])
    gap = np.maximum(np.maximum(chunks.lo[drawn] - eye, eye - chunks.hi[drawn]), 0)
    assert np.all(np.diff((gap**2).sum(axis=1)) >= 0)


def test_a_moved_instance_moves_its_boxes():
    chunks = Chunks(np.array([0]), np.array([2]), np.array([[0.0, 0, 0]]), np.array([[1.0, 1, 1]]))
    here = np.eye(4)[None]
    away = np.eye(4)[None].copy()
    away[0, :3, 3] = (0, 0, 100.0)  # behind the eye
    view = look_at((0.5, 0.5, 5.0), (0.5, 0.5, 0.0), (0, 1, 0))
    assert len(chunk_order(chunks, view, PROJECTION, here)[0]) == 1
    assert len(chunk_order(chunks, view, PROJECTION, away)[0]) == 0


def test_ranges_merge_neighbours_and_permutations_follow_the_order():
    chunks = Chunks(np.array([0, 2, 5]), np.array([2, 3, 1]), np.zeros((3, 3)), np.ones((3, 3)))
    assert triangle_ranges(chunks, [0, 1, 2]) == [(0, 6)]
    assert triangle_ranges(chunks, [2, 0, 1]) == [(5, 1), (0, 5)]
    assert list(triangle_permutation(chunks, [2, 0, 1])) == [5, 0, 1, 2, 3, 4]
