"""Conservative view-frustum culling on the CPU, in float64: which axis-aligned boxes can
put a sample on screen. Pure functions of numbers, no GL, shared by the GL renderer (what it
draws), the reference renderer (the order it draws in) and shadow-caster culling.

Every sum here is written out element by element (no matmul, dot or BLAS), so that the
answer, and the drawing order built on it, is the same bits on every IEEE-754 machine.
"""

from __future__ import annotations

import numpy as np

# A box is kept when no plane has it farther outside than this, in clip-space units scaled
# by the plane normal's length: GL computes positions in float32, about 1e-7 relative, so a
# box grazing a plane within rounding is drawn, never dropped.
MARGIN = 1e-4


def clip_matrix(projection: np.ndarray, view: np.ndarray) -> np.ndarray:
    """projection @ view, world -> clip, summed in a fixed order (Python floats)."""
    p = [[float(x) for x in row] for row in projection]
    v = [[float(x) for x in row] for row in view]
    return np.array(
        [
            [p[i][0] * v[0][j] + p[i][1] * v[1][j] + p[i][2] * v[2][j] + p[i][3] * v[3][j] for j in range(4)]
            for i in range(4)
        ]
    )


def frustum_planes(clip: np.ndarray) -> np.ndarray:
    """The six planes (a, b, c, d) of the view volume of a world -> clip matrix, in the order
    left, right, bottom, top, near, far; a world point p is inside all of them when
    a p.x + b p.y + c p.z + d >= 0 for each (Gribb and Hartmann's rows: w +- x, w +- y, w +- z)."""
    m = np.asarray(clip, dtype=np.float64)
    w = m[3]
    return np.stack([w + m[0], w - m[0], w + m[1], w - m[1], w + m[2], w - m[2]])


def aabbs_in_frustum(planes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """For N boxes [lo, hi] (N, 3), whether each may meet the view volume (bool (N,)).
    Conservative: a box is dropped only when all of it lies outside one plane by more than
    MARGIN; a box outside the volume but beside no single plane's half-space (near an edge
    of the frustum) is kept, which costs a draw, never a pixel."""
    lo = np.atleast_2d(np.asarray(lo, dtype=np.float64))
    hi = np.atleast_2d(np.asarray(hi, dtype=np.float64))
    p = np.asarray(planes, dtype=np.float64)[:, None, :]  # (6, 1, 4)
    # each box's corner farthest along each plane's normal (its "positive vertex"): (6, N, 3)
    corner = np.where(p[..., :3] >= 0.0, hi[None], lo[None])
    reach = p[..., 0] * corner[..., 0] + p[..., 1] * corner[..., 1] + p[..., 2] * corner[..., 2] + p[..., 3]
    scale = np.sqrt(p[..., 0] * p[..., 0] + p[..., 1] * p[..., 1] + p[..., 2] * p[..., 2]) + np.abs(p[..., 3])
    return np.all(reach >= -MARGIN * scale, axis=0)


def aabb_in_frustum(planes: np.ndarray, lo, hi) -> bool:
    """One box: whether [lo, hi] may meet the view volume of `planes` (frustum_planes)."""
    return bool(aabbs_in_frustum(planes, np.asarray(lo)[None], np.asarray(hi)[None])[0])


def eye_distances(eye, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Squared distance from the point `eye` to each box (0 inside), for front-to-back order."""
    e = np.asarray(eye, dtype=np.float64)
    gap = np.maximum(np.maximum(lo - e, e - hi), 0.0)
    return gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1] + gap[:, 2] * gap[:, 2]


def eye_position(view: np.ndarray) -> tuple[float, float, float]:
    """The camera's world position from a rigid world -> eye matrix: -R^T t, written out."""
    r = [[float(x) for x in row[:3]] for row in view[:3]]
    t = [float(view[i][3]) for i in range(3)]
    return tuple(-(r[0][j] * t[0] + r[1][j] * t[1] + r[2][j] * t[2]) for j in range(3))
