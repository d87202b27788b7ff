"""The walls' grid walk of the GL lookup (shaders/wall_grid.glsl), for the imitating reference:
what GL should compute, with the cases float32 may decide either way marked (docs/shadows.md,
"Walls").

GL walks each ray cell by cell and stops at the first wall cell it runs through for more than
WALL_EPS (unswayed), or at the first swayed wall triangle it crosses (party mode, the cells
within the sway's reach of the ray). Every cell the ray runs through is visited, so the answer is
whether *some* wall cell takes such a run, or some candidate triangle is crossed: here each ray is
tested against every wall cell near it at once (numpy), in float64, by the same rules and
constants. A ray is *uncertain* where a run is within RUN_MARGIN of WALL_EPS, or a crossing
within EDGE_MARGIN of a triangle's (slackened) edge or of the ray's ends: float32's rounding
(about 1e-6 of the coordinates) may tip those.
"""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.wall_grid import HEIGHT, WALL

# The shader's constants (shaders/wall_grid.glsl), tested equal by tests/test_wall_grid.py.
WALL_EPS = 1e-4
EDGE_SLACK = 1e-6
RUN_MARGIN = 2e-5  # world units: float32 run lengths through a cell (a few ulps of 20-unit coordinates, over cosines)
EDGE_MARGIN = 1e-5  # barycentric, and relative in t
CHUNK = 1 << 20  # (ray, cell) pairs per vectorised step

# The faces the mesh draws (frame/meshes.py: wall_mesh), as (side bit, v0, v1, v2, v3) with each
# corner (dx, y, dz) of the cell; triangles (v0, v1, v2) and (v0, v2, v3). Bit 0: the top, always.
FACES = (
    (0, (0, 1, 1), (1, 1, 1), (1, 1, 0), (0, 1, 0)),
    (2, (1, 0, 1), (1, 0, 0), (1, 1, 0), (1, 1, 1)),
    (4, (0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)),
    (8, (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)),
    (16, (1, 0, 0), (0, 0, 0), (0, 1, 0), (1, 1, 0)),
)


def _sway(points: np.ndarray, amplitude: float, phase: float) -> np.ndarray:
    """shaders/sway.glsl in float64 (as reference.render.wobbled)."""
    if amplitude == 0.0:
        return points
    tau = 2.0 * np.pi
    a = tau * (phase + 0.37 * points[..., 2] + 0.21 * points[..., 0])
    b = tau * (phase + 0.29 * points[..., 0] - 0.17 * points[..., 2])
    return points + amplitude * points[..., 1:2] * np.stack([np.sin(a), np.zeros_like(a), np.cos(b)], axis=-1)


def _slab(o, d, lo, hi, t0, t1):
    """The part (t0, t1) of rays o + t d in the slab lo <= x <= hi of one axis (arrays)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (lo - o) / d, (hi - o) / d
    flat = d == 0.0
    inside = (o > lo) & (o < hi)
    t0 = np.where(flat, t0, np.maximum(t0, np.minimum(a, b)))
    t1 = np.where(flat, np.where(inside, t1, -1.0), np.minimum(t1, np.maximum(a, b)))
    return t0, t1


def wall_lit(grid, phase: float, p: np.ndarray, n: np.ndarray, d: np.ndarray, t_end: np.ndarray):
    """(lit, uncertain) per ray from world points p (N, 3) with unit normals n along unit
    directions d up to distances t_end (inf for the sun): 1 or 0, as the GL walk decides."""
    lit = np.ones(len(p))
    unsure = np.zeros(len(p), bool)
    if grid is None or len(p) == 0:
        return lit, unsure
    o = p + WALL_EPS * n
    reach = grid.reach
    t0, t1 = np.zeros(len(p)), np.where(np.isfinite(t_end), t_end, 1e30)
    t0, t1 = _slab(o[:, 1], d[:, 1], 0.0, HEIGHT, t0, t1)
    t0, t1 = _slab(o[:, 0], d[:, 0], -reach, grid.columns + reach, t0, t1)
    t0, t1 = _slab(o[:, 2], d[:, 2], -reach, grid.rows + reach, t0, t1)
    rays = np.flatnonzero(t1 - t0 > WALL_EPS)
    walls = np.argwhere(grid.cells & WALL)  # (W, 2): row, column
    if len(rays) == 0 or len(walls) == 0:
        return lit, unsure
    # each ray's box in x and z, against each wall cell's (widened by the sway's reach)
    a, b = o[rays] + t0[rays, None] * d[rays], o[rays] + t1[rays, None] * d[rays]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    per = max(1, CHUNK // len(walls))
    for s in range(0, len(rays), per):
        r = np.arange(s, min(s + per, len(rays)))
        near = (
            (lo[r, None, 0] <= walls[None, :, 1] + 1.0 + reach)
            & (hi[r, None, 0] >= walls[None, :, 1] - reach)
            & (lo[r, None, 2] <= walls[None, :, 0] + 1.0 + reach)
            & (hi[r, None, 2] >= walls[None, :, 0] - reach)
        )
        ray, cell = np.nonzero(near)
        ray = rays[r[ray]]
        if grid.wobble == 0.0:
            hit, tie = _runs(o[ray], d[ray], t0[ray], t1[ray], walls[cell])
        else:
            hit, tie = _crossings(o[ray], d[ray], t_end[ray], walls[cell], grid, phase)
        hits = np.zeros(len(p), bool)
        hits[ray[hit]] = True
        ties = np.zeros(len(p), bool)
        ties[ray[tie]] = True
        lit[hits] = 0.0
        unsure |= ties & ~hits
    return lit, unsure


def _runs(o, d, t0, t1, cells):
    """Per (ray, wall cell) pair: does the ray run through the cell's box, in (t0, t1), for more
    than WALL_EPS (and is that within RUN_MARGIN of the rule)?"""
    for axis, lo in ((0, cells[:, 1]), (2, cells[:, 0])):
        t0, t1 = _slab(o[:, axis], d[:, axis], lo.astype(float), lo + 1.0, t0, t1)
    run = t1 - t0
    hit = run > WALL_EPS
    return hit, np.abs(run - WALL_EPS) < RUN_MARGIN


def _crossings(o, d, t_end, cells, grid, phase):
    """Per (ray, wall cell) pair: does the ray cross one of the cell's drawn faces, swayed, for t
    in (0, t_end - WALL_EPS) (and is one of those decisions within EDGE_MARGIN of a tie)?"""
    bits = grid.cells[cells[:, 0], cells[:, 1]]
    base = np.stack([cells[:, 1], np.zeros(len(cells)), cells[:, 0]], axis=1).astype(float)
    t_hi = np.where(np.isfinite(t_end), t_end, 1e30) - WALL_EPS
    hit = np.zeros(len(o), bool)
    tie = np.zeros(len(o), bool)
    for bit, *corners in FACES:
        drawn = np.ones(len(o), bool) if bit == 0 else (bits & bit) != 0
        v = [_sway(base + np.array(c, float), grid.wobble, phase) for c in corners]
        for a, b, c in ((v[0], v[1], v[2]), (v[0], v[2], v[3])):
            h, t = _triangle(o, d, t_hi, a, b, c)
            hit |= drawn & h
            tie |= drawn & t
    return hit, tie


def _triangle(o, d, t_hi, a, b, c):
    """Moller-Trumbore per pair, both faces, as shaders/wall_grid.glsl: crosses."""
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = det != 0.0
    f = 1.0 / np.where(ok, det, 1.0)
    s = o - a
    u = f * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = f * np.einsum("ij,ij->i", d, q)
    t = f * np.einsum("ij,ij->i", e2, q)
    inside = (u >= -EDGE_SLACK) & (v >= -EDGE_SLACK) & (u + v <= 1.0 + EDGE_SLACK)
    ahead = (t > 0.0) & (t < t_hi)
    hit = ok & inside & ahead
    margin = EDGE_MARGIN
    near_edge = (np.abs(u + EDGE_SLACK) < margin) | (np.abs(v + EDGE_SLACK) < margin)
    near_edge |= np.abs(u + v - 1.0 - EDGE_SLACK) < margin
    near_end = (np.abs(t) < margin * np.maximum(1.0, np.abs(t))) | (np.abs(t - t_hi) < margin * np.maximum(1.0, t))
    widened = (u >= -EDGE_SLACK - margin) & (v >= -EDGE_SLACK - margin) & (u + v <= 1.0 + EDGE_SLACK + margin)
    tie = ok & ((near_edge & ahead & widened) | (near_end & inside))
    return hit, tie
