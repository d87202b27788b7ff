"""Tessellated spheres and tori against their exact surfaces: the error axis of the method
comparison (docs/accuracy.md)."""

import numpy as np
import pytest

from dodgeshade.accuracy import analytic as A
from dodgeshade.accuracy.study import GL
from dodgeshade.reference.render import ReferenceRenderer


@pytest.fixture(scope="module")
def gl_rows():
    gl = GL("osmesa")
    levels = ((8, 4), (16, 8), (32, 16))
    rows = A.study(lambda frame, res: gl.image(frame, res, 1), ("sphere",), levels)
    rows += A.study(lambda frame, res: gl.image(frame, res, 1), ("torus",), ((12, 6), (24, 12), (48, 24)))
    return {(r.surface, r.columns, r.method): r for r in rows}


def test_exact_surfaces_are_hit_where_fine_tessellations_are():
    for surface, (columns, rows) in (("sphere", (64, 32)), ("torus", (64, 32))):
        frame = A.study_frame(surface, "-", "phong")
        _, exact = A.exact_image(surface, frame)
        name, mesh, _ = A.tessellation(surface, columns, rows)
        res = A.s.resources({name: mesh})
        covered = ReferenceRenderer(res).render(A.study_frame(surface, name, "phong")).visible[..., 0] >= 0
        assert exact.sum() > 2000
        assert (exact ^ covered).sum() < 0.02 * exact.sum(), surface
    assert not exact[60, 80]  # the torus's hole is seen through


def test_error_falls_with_the_triangle_count_and_flat_is_worst(gl_rows):
    for surface, levels in (("sphere", (8, 16, 32)), ("torus", (12, 24, 48))):
        for method in A.METHODS:
            means = [gl_rows[surface, c, method].error.mean_error for c in levels]
            assert means[0] > means[1] > means[2], (surface, method, means)
        for c in levels:
            assert gl_rows[surface, c, "flat"].error.mean_error > 1.5 * gl_rows[surface, c, "phong"].error.mean_error
        coverage = [gl_rows[surface, c, "phong"].coverage_only_one for c in levels]
        assert coverage[0] > coverage[1] > coverage[2]


def test_a_baked_normal_map_beats_interpolated_normals_on_a_coarse_torus(gl_rows):
    for columns in (12, 24):
        assert (
            gl_rows["torus", columns, "normalmap"].error.mean_error
            < 0.85 * gl_rows["torus", columns, "phong"].error.mean_error
        )


def test_the_baked_map_is_a_correction_of_the_interpolated_normals():
    name, mesh, grid = A.tessellation("torus", 24, 12)
    baked = A.bake_normal_map("torus", mesh, grid).astype(float) / 255 * 2 - 1
    tilt = np.degrees(np.arccos(np.clip(baked[..., 2] / np.linalg.norm(baked, axis=-1), -1, 1)))
    assert 0.5 < tilt.mean() < 8.0  # small corrections, up to half a facet's angle
    assert np.percentile(tilt, 99) < 15.0


def test_the_reference_gives_the_same_figures_as_gl(gl_rows):
    rows = A.study(lambda frame, res: ReferenceRenderer(res, 1).render(frame).color, ("torus",), ((12, 6),))
    for r in rows:
        theirs = gl_rows["torus", 12, r.method].error
        assert abs(r.error.mean_error - theirs.mean_error) < 0.01 and abs(r.error.max_error - theirs.max_error) <= 2
