"""The reference's ray queries (dodgeshade.reference.rays): the grids only pick candidates, so
every answer must be the brute force's (every ray against every triangle with `hits`), on the
rays that make it hard: from caster vertices and edge midpoints (ties on every side), from a
light on a surface, inside a caster, through the party wobble."""

import numpy as np
import pytest

from dodgeshade.accuracy.hardcases import leak_cases, shadow_cases
from dodgeshade.reference import rays
from dodgeshade.reference.render import wobbled
from dodgeshade.reference.shadows import EPS, casters

CASES = {c.name: c for c in shadow_cases() + leak_cases()}
HARD = (
    "shadows: point light inside a wall cell",
    "shadows: point light touching a wall",
    "shadows: point light at a fragment",
    "shadows: enemy under a point light",
    "shadows: across the party wobble",
    "shadows: sun horizontal",
    "shadows: point light on the player",
    "shadows: point light inside the enemy",
    "shadows: point light on the star",
)


def brute_force(scene: rays.RayScene, o, d, t_lo, t_hi, skip) -> np.ndarray:
    c = scene.triangles
    hit = np.zeros(len(o), bool)
    for s in range(0, len(o), 64):
        r = np.repeat(np.arange(s, min(s + 64, len(o))), len(c))
        t = np.tile(np.arange(len(c)), min(64, len(o) - s))
        ok = rays.hits(c, o[r], d[r], t, t_lo[r], t_hi[r], skip[r])
        hit[r[ok]] = True
    return hit


def origins(tris: np.ndarray, rng) -> np.ndarray:
    """Caster vertices, edge midpoints, points inside triangles and points around them."""
    corners = tris.reshape(-1, 3)
    mids = 0.5 * (tris + tris[:, [1, 2, 0]]).reshape(-1, 3)
    w = rng.dirichlet((1.0, 1.0, 1.0), len(tris))
    inside = np.einsum("tk,tkj->tj", w, tris)
    lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)
    around = rng.uniform(lo - 0.5, hi + 0.5, (400, 3))
    points = np.concatenate([corners, mids, inside, around])
    return points[rng.choice(len(points), min(len(points), 700), replace=False)]


@pytest.mark.parametrize("name", HARD)
def test_the_grids_give_the_brute_forces_answer(name):
    frame, resources = CASES[name].build("exact")
    c = casters(frame, resources, wobbled)
    scene = rays.RayScene(c.tris)
    rng = np.random.default_rng(7)
    o = origins(c.tris, rng)
    skip = rng.integers(-1, len(c.tris), len(o))
    t_lo = EPS * np.maximum(1.0, np.linalg.norm(o, axis=1))
    checked = 0
    sun = np.asarray(frame.directional.direction, dtype=np.float64)
    queries = [(np.broadcast_to(sun, o.shape).copy(), np.full(len(o), np.inf), {"along": sun})]
    for light in frame.points:
        if max(light.color) > 0.0:
            towards = np.asarray(light.position, dtype=np.float64)
            v = towards - o
            dist = np.linalg.norm(v, axis=1)
            queries.append((v / np.maximum(dist, 1e-300)[:, None], dist, {"towards": towards}))
    for d, dist, where in queries:
        t_hi = dist - t_lo
        fast = scene.occluded(o, d, t_lo, t_hi, skip, **where)
        slow = brute_force(scene, o, d, t_lo, t_hi, skip)
        assert np.array_equal(fast, slow), (name, where, np.nonzero(fast != slow)[0][:5])
        assert 0 < slow.sum() < len(o), "the case must have rays that hit and rays that miss"
        checked += 1
    assert checked >= 2


def test_a_ray_along_a_triangles_plane_does_not_hit_it():
    tri = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    c = rays.Triangles(tri)
    o = np.array([[-1.0, 0.25, 0.0], [-1.0, 0.25, 1e-12], [0.25, 0.25, 1.0]])
    d = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, -1e-12], [0.0, 0.0, -1.0]])
    d /= np.linalg.norm(d, axis=1)[:, None]
    got = rays.hits(c, o, d, np.zeros(3, np.int64), np.full(3, 1e-9), np.full(3, 10.0), np.full(3, -1))
    assert got.tolist() == [False, False, True]  # in the plane, 1e-12 off it: no; across it: yes


def test_the_pad_covers_rays_through_a_triangles_edges():
    """Rays through points on a lone triangle's edges and corners, towards a light and along the
    sun: rounding decides each hit. With the pad the grids give the brute force's answers; with
    the boxes shrunk by a hair they lose some of those hits."""
    tri = np.array([[[0.1, 0.5, 0.2], [1.3, 0.6, -0.1], [0.4, 0.7, 1.1]]])
    light = np.array([0.5, 2.0, 0.3])
    rng = np.random.default_rng(5)
    w = rng.uniform(0.0, 1.0, 600)
    k = rng.integers(0, 3, 600)
    edge = tri[0, k] + w[:, None] * (tri[0, (k + 1) % 3] - tri[0, k])  # on the edges, corners among them
    edge[:30] = tri[0, np.arange(30) % 3]
    o = light + rng.uniform(1.5, 4.0, 600)[:, None] * (edge - light)
    v = light - o
    dist = np.linalg.norm(v, axis=1)
    d, t_lo, skip = v / dist[:, None], np.full(len(o), 1e-9), np.full(len(o), -1)
    sun = np.array([0.2, 1.0, -0.1]) / np.linalg.norm([0.2, 1.0, -0.1])
    o_sun = edge - 2.0 * sun
    d_sun = np.broadcast_to(sun, o_sun.shape).copy()

    scene = rays.RayScene(tri)
    towards = brute_force(scene, o, d, t_lo, dist - t_lo, skip)
    along = brute_force(scene, o_sun, d_sun, t_lo, np.full(len(o), np.inf), skip)
    assert np.array_equal(scene.occluded(o, d, t_lo, dist - t_lo, skip, towards=light), towards)
    assert np.array_equal(scene.occluded(o_sun, d_sun, t_lo, np.full(len(o), np.inf), skip, along=sun), along)
    assert 0 < towards.sum() < len(o) and 0 < along.sum() < len(o)  # rounding goes both ways

    def outside(reach):
        """How many hits project outside the triangle's binned box (the candidates then rely on
        the cell being wide enough: a finer grid would lose them)."""
        c = rays.Triangles(tri)
        sun_bins = rays.SunGrid(c, sun, reach).bins
        q = rays.SunGrid(c, sun, reach).coordinates(o_sun[along])
        lo, hi = sun_bins.box(0)
        missed = int((~((q >= lo) & (q <= hi)).all(axis=1)).sum())
        grid = rays.PointGrid(c, light, reach)
        v = o[towards] - light
        a = np.abs(v)
        axis = a.argmax(axis=1)
        for f, (ax, sign) in enumerate(rays.FACES):
            rows = (axis == ax) & (np.sign(v[np.arange(len(v)), ax]) == sign)
            if rows.any():
                lo, hi = grid.face(f).box(0)
                q = rays.face_coordinates(v[rows], ax, sign)
                missed += int((~((q >= lo) & (q <= hi)).all(axis=1)).sum())
        return missed

    reach = scene.triangles.reach(np.concatenate([o, o_sun]))
    assert outside(reach) == 0
    saved = rays.max_miss
    try:
        rays.max_miss = lambda reach: -1e-12  # the boxes shrunk by a hair
        assert outside(reach) > 0
    finally:
        rays.max_miss = saved
