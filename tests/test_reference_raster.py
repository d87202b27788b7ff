"""The reference rasteriser on its own (dodgeshade/reference/raster.py), against oracles
written out here: window coordinates, perspective-correct barycentrics, clipping, 1/256
snapping, culling, the top-left rule point by point, and the depth test."""

import numpy as np
import pytest

from dodgeshade.reference import raster


def clip_of(points, w=1.0, z=0.0, width=16, height=16):
    """Clip-space vertices (x, y, z, w) whose window positions are `points` (pixels, y up)."""
    return np.array([[(x / width * 2 - 1) * w, (y / height * 2 - 1) * w, z * w, w] for x, y in points])


def test_window_coordinates_before_the_division_by_w():
    clip = np.array([[[0.5, -0.25, 0.3, 2.0], [-1.0, 1.0, 0.0, 1.0], [0.0, 0.0, 0.0, 4.0]]])
    h = raster.homogeneous_window(clip, 20, 10)
    assert np.allclose(h, [[[25.0, 8.75, 2.0], [0.0, 10.0, 1.0], [40.0, 20.0, 4.0]]])


def test_barycentrics_are_perspective_correct():
    # Vertices at w = 1, 2 and 4; the window point of the clip-space midpoint of v0 and v1
    # has barycentrics (1/2, 1/2, 0), not its screen-space ones.
    tri = np.stack([clip_of([(2, 2)], 1.0)[0], clip_of([(12, 3)], 2.0)[0], clip_of([(5, 13)], 4.0)[0]])
    minv = raster.interpolation_matrices(tri[None], 16, 16)
    mid = 0.5 * (tri[0] + tri[1])
    x, y = (mid[0] / mid[3] + 1) * 8, (mid[1] / mid[3] + 1) * 8
    assert np.allclose(raster.barycentrics(minv, np.array([x]), np.array([y])), [[0.5, 0.5, 0.0]])
    corners = np.array([[2.0, 2.0], [12.0, 3.0], [5.0, 13.0]])
    assert np.allclose(raster.barycentrics(np.repeat(minv, 3, 0), corners[:, 0], corners[:, 1]), np.eye(3))
    c = raster.plane_coordinates(minv, np.array([2.0]), np.array([2.0]))
    assert np.allclose(c, [[1.0, 0.0, 0.0]])  # c = M^-1 (x, y, 1) is 1/w at vertex 0 (w = 1)


def test_a_degenerate_triangle_gives_infinities_not_an_error():
    tri = clip_of([(1, 1), (3, 3), (5, 5)])[None]
    minv = raster.interpolation_matrices(tri, 16, 16)
    assert not np.isfinite(minv).all()


def test_snapping_is_to_the_nearest_256th_half_to_even():
    # Window x = (x_ndc + 1) * 8 for a 16-pixel width: chosen so that x * 256 ends in .5 exactly.
    xs = np.array([2.5 / 256, 3.5 / 256, 1.0 + 0.25 / 256, 7.0 / 3.0])
    clip = np.stack([xs / 8 - 1, np.zeros(4), np.zeros(4), np.ones(4)], axis=-1)
    snapped = raster._snap(clip, 16, 16)
    assert snapped[:, 0].tolist() == [2, 4, 256, round(7 / 3 * 256)] and snapped[:, 1].tolist() == [2048] * 4
    assert snapped.dtype == np.int64


def test_clipping_keeps_the_part_inside_the_plane_as_a_polygon():
    # x <= w cuts a triangle with one vertex beyond it into a quadrilateral.
    tri = np.array([[0.0, 0.0, 0.0, 1.0], [3.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]])
    poly = raster._clip_polygon(tri, [0])
    assert np.allclose(poly, [[0, 0, 0, 1], [1, 0, 0, 1], [1, 2 / 3, 0, 1], [0, 1, 0, 1]])
    assert raster._clip_polygon(tri + [5.0, 0, 0, 0], [0]) == []  # wholly beyond it
    near = np.array([[0.0, 0.0, -2.0, 1.0], [0.5, 0.0, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]])  # v0 before the near plane
    poly = raster._clip_polygon(near, [4])
    assert len(poly) == 4 and all(v[2] >= -v[3] - 1e-12 for v in poly)
    assert np.allclose(poly[0], [0.25, 0.0, -1.0, 1.0]) and np.allclose(poly[3], [0.0, 0.25, -1.0, 1.0])


def test_coverage_culls_back_faces_and_empty_triangles_and_fans_clipped_ones():
    ccw = clip_of([(2, 2), (10, 2), (2, 10)])
    cw = ccw[[0, 2, 1]]
    flat = clip_of([(2, 2), (6, 6), (10, 10)])
    gone = clip_of([(20, 2), (30, 2), (20, 10)])  # wholly right of the viewport
    cut = clip_of([(8, 8), (40, 8), (8, 12)])  # crosses the right side: a quadrilateral, 2 triangles
    tris = raster.Triangles(np.stack([ccw, cw, flat, gone, cut]), np.array([True] * 5))
    ids, v = raster.coverage_triangles(tris, 16, 16)
    assert sorted(ids.tolist()) == [0, 4, 4]
    first = v[ids.tolist().index(0)]
    assert first.tolist() == [[512, 512], [2560, 512], [512, 2560]]
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    assert ((e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) > 0).all()  # every one turned counter-clockwise
    assert v[ids == 4][:, :, 0].max() == 16 * 256  # cut at the viewport's right side
    mirrored = raster.Triangles(np.stack([ccw, cw]), np.array([False, False]))  # front faces clockwise
    ids, v = raster.coverage_triangles(mirrored, 16, 16)
    assert ids.tolist() == [1] and v[0].tolist() == [[512, 512], [2560, 512], [512, 2560]]


@pytest.mark.parametrize(
    "a, b, point, inside",
    [
        ((0, 0), (8, 0), (4, 0), True),  # bottom edge (dx > 0, dy = 0): in
        ((8, 8), (0, 8), (4, 8), False),  # top edge: out
        ((0, 8), (0, 0), (0, 4), True),  # left edge (dy < 0): in
        ((8, 0), (8, 8), (8, 4), False),  # right edge: out
        ((0, 0), (8, 0), (4, 1), True),
        ((0, 0), (8, 0), (4, -1), False),  # strictly inside and outside
    ],
)
def test_edge_function_and_the_top_left_rule(a, b, point, inside):
    assert bool(raster._edge_inside(*a, *b, *point)) is inside


def covered_by_hand(v, px, py, offset):
    """One probe against one snapped CCW triangle, in exact integers (the oracle)."""
    sx, sy = px * 256 + round(offset[0] * 256), py * 256 + round(offset[1] * 256)
    for k in range(3):
        (ax, ay), (bx, by) = v[k], v[(k + 1) % 3]
        e = (bx - ax) * (sy - ay) - (by - ay) * (sx - ax)
        top_left = (by - ay) < 0 or ((by - ay) == 0 and (bx - ax) > 0)
        if not (e > 0 or (e == 0 and top_left)):
            return False
    return True


def test_rasterised_probes_are_exactly_the_covered_ones(rng):
    width, height = 24, 20
    points = rng.uniform(-3, [width + 3, height + 3], (60, 3, 2))
    points[:10] = np.round(points[:10] * 2) / 2  # some through pixel centres and edges exactly
    points[10:12] = [[[1, 1], [40, 1], [1, 30]], [[0.5, 0.5], [0.5, 19.5], [23.5, 0.5]]]  # large ones
    tris = raster.Triangles(np.stack([clip_of(p, width=width, height=height) for p in points]), np.ones(60, bool))
    ids, v = raster.coverage_triangles(tris, width, height)
    t, px, py, p = raster.rasterise(ids, v, width, height)
    got = set(zip(t.tolist(), px.tolist(), py.tolist(), p.tolist()))
    expected = set()
    for tid, tri in zip(ids.tolist(), v.tolist()):
        xs, ys = [q[0] // 256 for q in tri], [q[1] // 256 for q in tri]
        for y in range(max(0, min(ys)), min(height, max(ys) + 1)):
            for x in range(max(0, min(xs)), min(width, max(xs) + 1)):
                for k, offset in enumerate(raster.PROBES):
                    if covered_by_hand(tri, x, y, offset):
                        expected.add((tid, x, y, k))
    assert len(got) == len(t)  # no probe twice
    assert got == expected and len(expected) > 1000
    assert raster.rasterise(ids[:0], v[:0], width, height)[0].size == 0


def test_the_nearest_wins_and_a_24_bit_tie_goes_to_the_first_drawn():
    square = [(2, 2), (10, 2), (10, 10)], [(2, 2), (10, 10), (2, 10)]
    far = [clip_of(t, z=0.5) for t in square]
    near = [clip_of(t, z=-0.5) for t in square]
    tie = [clip_of(t, z=0.5 + 2.0**-27) for t in square]  # nearer by less than a 24-bit step... but later
    clip = np.stack(far + near + tie)
    tris = raster.Triangles(clip, np.ones(6, bool))
    minv = raster.interpolation_matrices(clip, 16, 16)
    seen = raster.visible(tris, minv, 16, 16)
    inside = seen[5, 5]
    assert set(inside.tolist()) <= {2, 3} and (seen[12, 12] == -1).all()
    without_near = raster.Triangles(np.stack(far + tie), np.ones(4, bool))
    seen = raster.visible(without_near, raster.interpolation_matrices(without_near.clip, 16, 16), 16, 16)
    assert set(seen[5, 5].tolist()) <= {0, 1}  # the tie goes to the first drawn
    depth = raster.window_depth(tris, minv, np.array([0, 2]), np.array([5.5, 5.5]), np.array([3.5, 3.5]))
    assert np.allclose(depth, [0.75, 0.25])
    assert raster.DEPTH_MAX == 2**24 - 1


def test_the_cleared_depth_is_never_drawn_and_its_neighbourhood_is_uncertain():
    """GL_LESS against the buffer cleared to 1.0 (2^24 - 1): a surface at that depth is not
    drawn; one within FAR_BAND steps of it is drawn, but marked, since GL's float32 depth
    rounds either way there (the search's far-cut case); a nearer surface in front clears the mark."""
    square = [(2, 2), (10, 2), (10, 10)], [(2, 2), (10, 10), (2, 10)]

    def at(steps_below, *nearer):
        depth = (raster.DEPTH_MAX - steps_below) / raster.DEPTH_MAX
        clip = np.stack(
            [clip_of(t, z=2.0 * depth - 1.0) for t in square] + [clip_of(t, z=z) for z in nearer for t in square]
        )
        tris = raster.Triangles(clip, np.ones(len(clip), bool))
        seen, at_far = raster.visibility(tris, raster.interpolation_matrices(clip, 16, 16), 16, 16)
        assert np.array_equal(seen, raster.visible(tris, raster.interpolation_matrices(clip, 16, 16), 16, 16))
        return set(seen[5, 5].tolist()), bool(at_far[5, 5].all()), bool(at_far[5, 5].any())

    assert at(0) == ({-1}, True, True)
    assert at(1)[0] <= {0, 1} and at(1)[1:] == (True, True)
    assert at(raster.FAR_BAND - 1)[1] and not at(raster.FAR_BAND)[2] and not at(50)[2]
    assert at(0, 0.5)[0] <= {2, 3} and not at(0, 0.5)[2]
    assert not at(20)[2] and (at(20)[0] <= {0, 1})


def test_window_depth_is_clamped_to_the_unit_range():
    tri = np.stack([clip_of([(2, 2), (10, 2), (2, 10)], z=z) for z in (2.0,)])
    minv = raster.interpolation_matrices(tri, 16, 16)
    tris = raster.Triangles(tri, np.ones(1, bool))
    assert raster.window_depth(tris, minv, np.array([0]), np.array([3.0]), np.array([3.0]))[0] == 1.0


def test_probe_positions_are_gl_standard_4x_and_the_centre():
    assert raster.PROBES == ((0.5, 0.5), (0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875))
    assert raster.SUBPIXEL == 256


def test_barycentrics_sum_to_one_at_any_point():
    tri = np.stack([clip_of([(2, 2)], 1.0)[0], clip_of([(12, 3)], 2.0)[0], clip_of([(5, 13)], 4.0)[0]])
    minv = np.repeat(raster.interpolation_matrices(tri[None], 16, 16), 2, axis=0)
    b = raster.barycentrics(minv, np.array([6.0, 20.0]), np.array([5.0, -3.0]))  # inside, and far outside
    assert b.shape == (2, 3) and np.allclose(b.sum(axis=1), 1.0)
    c = raster.plane_coordinates(minv, np.array([6.0, 20.0]), np.array([5.0, -3.0]))
    assert np.allclose(b, c / c.sum(axis=1)[:, None]) and not np.allclose(b[0], b[1])


def test_a_vertex_on_a_clip_plane_stays_and_a_triangle_inside_stays_whole():
    on = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0], [0.0, -0.5, 0.0, 1.0]])  # v0 on x = w
    assert np.array_equal(np.array(raster._clip_polygon(on, [0])), on)
    inside = on * [0.5, 1, 1, 1]
    assert np.array_equal(np.array(raster._clip_polygon(inside, [0, 1, 2, 3, 4, 5])), inside)
    # Two vertices on the plane and one beyond: what is left lies on the plane (no area; culled later).
    edge = np.array([[1.0, 0.5, 0.0, 1.0], [1.0, -0.5, 0.0, 1.0], [2.0, 0.0, 0.0, 1.0]])
    left = np.array(raster._clip_polygon(edge, [0]))
    assert len(left) == 4 and np.array_equal(left[:, 0], left[:, 3])
    assert sorted(left[:, 1].tolist()) == [-0.5, -0.5, 0.5, 0.5]
    # Entering and leaving through a plane: each crossing gives one new vertex on it.
    through = np.array([[2.0, 0.0, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0], [0.0, -0.5, 0.0, 1.0]])
    poly = np.array(raster._clip_polygon(through, [0]))
    assert len(poly) == 4 and np.allclose(poly[:, 0], [1.0, 0.0, 0.0, 1.0])
    assert np.allclose(poly[0], [1.0, 0.25, 0.0, 1.0]) and np.allclose(poly[3], [1.0, -0.25, 0.0, 1.0])


def test_visible_is_the_nearest_covering_triangle_at_every_probe(rng):
    width, height = 20, 16
    n = 24
    points = rng.uniform(-2, [width + 2, height + 2], (n, 3, 2))
    depth = rng.uniform(-0.9, 0.9, (n, 3))  # tilted planes that cross each other
    clip = np.stack(
        [
            np.concatenate([clip_of(p, width=width, height=height)[:, :2], depth[i][:, None], np.ones((3, 1))], axis=1)
            for i, p in enumerate(points)
        ]
    )
    tris = raster.Triangles(clip, np.ones(n, bool))
    minv = raster.interpolation_matrices(clip, width, height)
    seen = raster.visible(tris, minv, width, height)
    assert seen.shape == (height, width, 5) and seen.dtype == np.int64
    ids, v = raster.coverage_triangles(tris, width, height)
    t, px, py, p = raster.rasterise(ids, v, width, height)
    offsets = np.array(raster.PROBES)
    z = raster.window_depth(tris, minv, t, px + offsets[p, 0], py + offsets[p, 1])
    zq = np.round(z * raster.DEPTH_MAX).astype(np.int64)
    expected = np.full((height, width, 5), -1)
    best = {}
    for k in range(len(t)):
        key = (int(py[k]), int(px[k]), int(p[k]))
        if key not in best or (zq[k], t[k]) < best[key]:
            best[key] = (zq[k], t[k])
    for (y, x, probe), (_, tid) in best.items():
        expected[y, x, probe] = tid
    assert np.array_equal(seen, expected) and len(best) > 500
    assert len(set(expected[..., 0].ravel().tolist())) > 8  # many triangles win somewhere
    centre = raster.visible(tris, minv, width, height, probes=((0.5, 0.5),))
    assert centre.shape == (height, width, 1) and np.array_equal(centre[..., 0], expected[..., 0])


def test_window_depth_clamps_below_zero_too():
    tri = clip_of([(2, 2), (10, 2), (2, 10)], z=-2.0)[None]
    minv = raster.interpolation_matrices(tri, 16, 16)
    tris = raster.Triangles(tri, np.ones(1, bool))
    assert raster.window_depth(tris, minv, np.array([0]), np.array([3.0]), np.array([3.0]))[0] == 0.0


def covered_centres(v):
    """Pixel-centre probes covered by snapped CCW triangles v (subpixel units)."""
    v = np.array(v, dtype=np.int64)
    t, px, py, p = raster.rasterise(np.arange(len(v)), v, 16, 16, probes=((0.5, 0.5),))
    return sorted(zip(t.tolist(), px.tolist(), py.tolist()))


def test_the_top_left_rule_at_the_smallest_steps():
    # A bottom edge one subpixel long through pixel (0, 0)'s centre (128, 128), which is also on the
    # triangle's left edge: in. A sample one unit inside an edge that is not top-left: in.
    assert (0, 0, 0) in covered_centres([[[128, 128], [129, 128], [128, 1000]]])
    assert (0, 0, 0) in covered_centres([[[127, 127], [129, 128], [0, 1000]]])
    # The same centre on a top edge: out.
    assert (0, 0, 0) not in covered_centres([[[129, 128], [128, 128], [129, -1000]]])


def test_snapping_divides_by_w():
    tri = np.stack([clip_of([(2, 2), (10, 2), (2, 10)], w=2.0)])
    ids, v = raster.coverage_triangles(raster.Triangles(tri, np.ones(1, bool)), 16, 16)
    assert v.tolist() == [[[512, 512], [2560, 512], [512, 2560]]]


def test_the_smallest_front_face_is_kept_and_zero_area_is_dropped_either_way():
    # Clip coordinates whose window positions are exact subpixels: area 1 (in 1/256^2 units, doubled).
    def sub(points):
        return clip_of([(x / 256, y / 256) for x, y in points])

    tiny = sub([(1000, 1000), (1001, 1000), (1000, 1001)])
    flat = sub([(1000, 1000), (1100, 1000), (1200, 1000)])
    for front_ccw, kept in ((True, [0]), (False, [])):
        ids, _ = raster.coverage_triangles(raster.Triangles(np.stack([tiny, flat]), np.array([front_ccw] * 2)), 16, 16)
        assert ids.tolist() == kept


def test_a_triangle_with_a_vertex_behind_the_eye_is_clipped_not_dropped():
    # v0 has w < 0 with |x|, |y|, |z| < |w|: outside all six planes at once; the others are in view.
    # (Seen through the eye's back, its winding flips: its front faces are clockwise here.)
    tri = np.array([[[0.0, 0.0, 0.0, -1.0], [0.5, 0.5, 0.0, 1.0], [-0.5, 0.5, 0.0, 1.0]]])
    ids, v = raster.coverage_triangles(raster.Triangles(tri, np.zeros(1, bool)), 16, 16)
    assert ids.tolist() == [0, 0] and v[:, :, 1].min() == 3072 and v[:, :, 1].max() == 4096


def test_nothing_on_screen_gives_empty_integer_fragments_and_no_winners():
    back = clip_of([(2, 2), (2, 10), (10, 2)])[None]  # clockwise: culled
    tris = raster.Triangles(back, np.ones(1, bool))
    ids, v = raster.coverage_triangles(tris, 16, 16)
    fragments = raster.rasterise(ids, v, 16, 16)
    assert len(fragments) == 4 and all(f.dtype == np.int64 and f.size == 0 for f in fragments)
    seen = raster.visible(tris, raster.interpolation_matrices(back, 16, 16), 16, 16)
    assert seen.dtype == np.int64 and (seen == -1).all()
