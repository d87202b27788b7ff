"""Shadows in the frame description: what a renderer needs to shadow one frame (docs/shadows.md).

Both renderers consume these very values: the GL renderer rasterises the maps, the float64
reference either traces exact shadow rays or imitates the maps (same size, filter and bias).
The matrices are float64, column vectors, OpenGL clip conventions, as in `description`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dodgeshade.config.keys import SHADOW_CASTER_KINDS as CASTER_KINDS
from dodgeshade.config.keys import SHADOW_FILTERS as FILTERS
from dodgeshade.config.settings import ShadowSettings  # the config builds it, so it lives there

__all__ = ["CASTER_KINDS", "FILTERS", "FrameShadows", "ShadowMap", "ShadowSettings"]


@dataclass(frozen=True, eq=False)
class ShadowMap:
    """One depth map: world -> light eye (`view`), light eye -> clip (`projection`)."""

    view: np.ndarray  # (4, 4)
    projection: np.ndarray  # (4, 4): orthographic for the sun, 90-degree perspective per cube face
    size: int
    texel_world: float  # sun: world size of one texel; cube face: per unit of distance along its axis


@dataclass(frozen=True, eq=False)
class FrameShadows:
    settings: ShadowSettings
    directional: ShadowMap | None  # None: the sun casts nothing this frame (black, or no caster in reach)
    points: tuple[tuple[ShadowMap | None, ...] | None, ...]  # per point light: six faces (+x -x +y -y +z -z)
    # the vertices of the part of the arena in view that the maps were fitted to (visible_region);
    # None where a frame was made by hand: the renderer computes it from the draws
    region: tuple[Point, ...] | None = None


def determinant3(m) -> float:
    """The determinant of a matrix's upper 3 x 3, in Python floats (its sign: does it mirror?)."""
    a = [[float(m[i][j]) for j in range(3)] for i in range(3)]
    return (
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    )


def front_is_ccw(m: ShadowMap) -> bool:
    """Do a caster's front faces (counter-clockwise seen from outside) stay counter-clockwise in
    the map's window? Yes unless its view mirrors (every map's projection is a standard one)."""
    return determinant3(m.view) > 0.0


# The frame builder's maths (docs/shadows.md, "Fitting the maps"): Python floats and + - * / sqrt
# only (tests/test_detmath_guard.py), so the maps are the same bits on every IEEE machine.

Point = tuple[float, float, float]
Box = tuple[Point, Point]  # (lowest corner, highest corner)

POINT_NEAR = 0.02  # a point light's cube faces start this far from it, world units
DEPTH_PAD = 0.01  # world units added beyond the casters at both ends of a map's depth range
INSIDE_EPS = 1e-9  # relative slack of the inside tests (the clipped region is kept conservative)

# The cube faces in order +x, -x, +y, -y, +z, -z: (the face's axis, OpenGL's up for it).
CUBE_FACES = (
    ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
    ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    ((0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),
    ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),
    ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0)),
)
BOX_EDGES = ((0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7))


def _sub(a, b) -> Point:
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


def _dot3(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross3(a, b) -> Point:
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


def box_corners(box: Box) -> list[Point]:
    """The eight corners, corner k taking x from bit 0 of k, y from bit 1, z from bit 2 (BOX_EDGES)."""
    lo, hi = box
    return [((lo, hi)[k & 1][0], (lo, hi)[(k >> 1) & 1][1], (lo, hi)[(k >> 2) & 1][2]) for k in range(8)]


def union_box(a: Box | None, b: Box) -> Box:
    if a is None:
        return b
    return (
        (min(a[0][0], b[0][0]), min(a[0][1], b[0][1]), min(a[0][2], b[0][2])),
        (max(a[1][0], b[1][0]), max(a[1][1], b[1][1]), max(a[1][2], b[1][2])),
    )


def transform_box(model, box: Box) -> Box:
    """The world box around a local box under the affine `model` (rows of a 4 x 4)."""
    points = [transform_point(model, p) for p in box_corners(box)]
    lo = (min(p[0] for p in points), min(p[1] for p in points), min(p[2] for p in points))
    hi = (max(p[0] for p in points), max(p[1] for p in points), max(p[2] for p in points))
    return lo, hi


def transform_point(m, p) -> Point:
    """m @ [p, 1] for an affine 4 x 4 (its last row 0 0 0 1), written out in Python floats."""
    r = [float(m[i][0]) * p[0] + float(m[i][1]) * p[1] + float(m[i][2]) * p[2] + float(m[i][3]) for i in range(3)]
    return r[0], r[1], r[2]


def _planes_of_box(box: Box) -> list[tuple[Point, float]]:
    """Inward planes (n, d): inside where n.x + d >= 0."""
    lo, hi = box
    out = []
    for k in range(3):
        n = [0.0, 0.0, 0.0]
        n[k] = 1.0
        out.append(((n[0], n[1], n[2]), -lo[k]))
        n[k] = -1.0
        out.append(((n[0], n[1], n[2]), hi[k]))
    return out


def frustum_corners(view, projection) -> list[Point]:
    """The world corners of a perspective camera's frustum (OpenGL's symmetric `perspective`),
    in box_corners' order: bit 0 right, bit 1 top, bit 2 far."""
    p00, p11, p22, p23 = (
        float(projection[0][0]),
        float(projection[1][1]),
        float(projection[2][2]),
        float(projection[2][3]),
    )
    near, far = p23 / (p22 - 1.0), p23 / (p22 + 1.0)
    s = (float(view[0][0]), float(view[0][1]), float(view[0][2]))
    u = (float(view[1][0]), float(view[1][1]), float(view[1][2]))
    back = (float(view[2][0]), float(view[2][1]), float(view[2][2]))
    t = (float(view[0][3]), float(view[1][3]), float(view[2][3]))
    # eye = -R^T t (the view's rotation is orthonormal)
    eye = tuple(-(s[i] * t[0] + u[i] * t[1] + back[i] * t[2]) for i in range(3))
    corners = []
    for k in range(8):
        z = far if k & 4 else near
        x = (z / p00) * (1.0 if k & 1 else -1.0)
        y = (z / p11) * (1.0 if k & 2 else -1.0)
        corners.append(tuple(eye[i] + x * s[i] + y * u[i] - z * back[i] for i in range(3)))
    return corners


def _planes_of_hull(corners: list[Point]) -> list[tuple[Point, float]]:
    """Inward planes of a hexahedron in box_corners' order (a frustum), from three corners of each face."""
    centre = tuple(
        (
            corners[0][i]
            + corners[1][i]
            + corners[2][i]
            + corners[3][i]
            + corners[4][i]
            + corners[5][i]
            + corners[6][i]
            + corners[7][i]
        )
        / 8.0
        for i in range(3)
    )
    faces = ((0, 2, 4), (1, 3, 5), (0, 1, 4), (2, 3, 6), (0, 1, 2), (4, 5, 6))  # -x +x -y +y near far
    out = []
    for a, b, c in faces:
        n = _cross3(_sub(corners[b], corners[a]), _sub(corners[c], corners[a]))
        d = -_dot3(n, corners[a])
        if _dot3(n, centre) + d < 0.0:
            n, d = (-n[0], -n[1], -n[2]), -d
        out.append((n, d))
    return out


def _inside(p: Point, planes, scale: float) -> bool:
    return all(_dot3(n, p) + d >= -INSIDE_EPS * scale * (abs(n[0]) + abs(n[1]) + abs(n[2])) for n, d in planes)


def visible_region(view, projection, box: Box) -> list[Point]:
    """The vertices of the camera's frustum clipped to `box` (the arena): every point a frame can
    show lies in their convex hull. Empty when the camera sees none of the box."""
    frustum = frustum_corners(view, projection)
    corners = box_corners(box)
    fplanes, bplanes = _planes_of_hull(frustum), _planes_of_box(box)
    scale = 1.0 + max(max(abs(c) for c in p) for p in frustum + corners)
    points = [p for p in frustum if _inside(p, bplanes, scale)]
    points += [p for p in corners if _inside(p, fplanes, scale)]
    for edges_of, planes, other in ((frustum, bplanes, fplanes), (corners, fplanes, bplanes)):
        for i, j in BOX_EDGES:
            a, b = edges_of[i], edges_of[j]
            for n, d in planes:
                sa, sb = _dot3(n, a) + d, _dot3(n, b) + d
                if (sa < 0.0) != (sb < 0.0):
                    t = sa / (sa - sb)
                    x = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]))
                    if _inside(x, planes, scale) and _inside(x, other, scale):
                        points.append(x)
    return points


def view_matrix(side: Point, up: Point, back: Point, eye: Point) -> np.ndarray:
    """World -> the eye at `eye` whose x, y and z axes are the unit `side`, `up` and `back`: the
    rows of the camera's view (description.look_at) and of every light's (here, so that
    frame.description, which imports this module, can share them)."""
    return np.array(
        [
            [side[0], side[1], side[2], -_dot3(side, eye)],
            [up[0], up[1], up[2], -_dot3(up, eye)],
            [back[0], back[1], back[2], -_dot3(back, eye)],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def light_view(eye: Point, forward: Point, up: Point) -> np.ndarray:
    """World -> a light's eye, looking along the unit `forward` with `up` as its image's up (or,
    for a sun straight overhead, -z)."""
    s = _cross3(forward, up)
    length = math.sqrt(_dot3(s, s))
    if not length > 1e-6:
        s = _cross3(forward, (0.0, 0.0, -1.0))
        length = math.sqrt(_dot3(s, s))
    s = (s[0] / length, s[1] / length, s[2] / length)
    return view_matrix(s, _cross3(s, forward), (-forward[0], -forward[1], -forward[2]), eye)


def ortho(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """OpenGL's glOrtho: eye -> clip, the eye looking down -z."""
    p = np.zeros((4, 4))
    p[0, 0] = 2.0 / (right - left)
    p[1, 1] = 2.0 / (top - bottom)
    p[2, 2] = -2.0 / (far - near)
    p[0, 3] = -(right + left) / (right - left)
    p[1, 3] = -(top + bottom) / (top - bottom)
    p[2, 3] = -(far + near) / (far - near)
    p[3, 3] = 1.0
    return p


def cube_projection(near: float, far: float) -> np.ndarray:
    """A 90-degree square perspective, written out (tan(45 degrees) = 1 exactly)."""
    p = np.zeros((4, 4))
    p[0, 0] = 1.0
    p[1, 1] = 1.0
    p[2, 2] = (far + near) / (near - far)
    p[2, 3] = 2.0 * far * near / (near - far)
    p[3, 2] = -1.0
    return p


def texel_ladder(needed: float) -> float:
    """The least power of two at least `needed` (> 0): the sun's texel size moves in octaves, so
    that it stays put, and its snapped map with it, while the view changes a little."""
    t = 1.0
    while t < needed:
        t = t * 2.0
    while t * 0.5 >= needed:
        t = t * 0.5
    return t


def sun_map(direction: Point, region: list[Point], casters: Box, size: int) -> ShadowMap | None:
    """The sun's orthographic map: its view looks along -direction; its square covers the light-space
    x, y bounds of `region` (the part of the arena in view), snapped to whole texels; its depth
    range covers every caster (`casters`: their box) and the region, DEPTH_PAD beyond."""
    if not region:
        return None
    view = light_view((0.0, 0.0, 0.0), (-direction[0], -direction[1], -direction[2]), (0.0, 1.0, 0.0))
    rows = [(float(view[i][0]), float(view[i][1]), float(view[i][2])) for i in range(3)]
    xs = [_dot3(rows[0], p) for p in region]
    ys = [_dot3(rows[1], p) for p in region]
    zs = [_dot3(rows[2], p) for p in region + box_corners(casters)]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    extent = max(x1 - x0, y1 - y0, 1e-6)
    if size == 1:
        texel, left, bottom = extent, x0, y0
    else:
        texel = texel_ladder(extent / (size - 1))
        left, bottom = math.floor(x0 / texel) * texel, math.floor(y0 / texel) * texel
    near, far = -max(zs) - DEPTH_PAD, -min(zs) + DEPTH_PAD
    projection = ortho(left, left + size * texel, bottom, bottom + size * texel, near, far)
    return ShadowMap(view=view, projection=projection, size=size, texel_world=texel)


def _face_holds(axis: Point, light: Point, points: list[Point], far: float, near: float = POINT_NEAR) -> bool:
    """Whether a cube face's frustum can hold a point of the hull of `points`: false only when all
    of them lie beyond one of its planes (a separating plane, so conservative)."""
    k = 0 if axis[0] != 0.0 else (1 if axis[1] != 0.0 else 2)
    sign = axis[k]
    ds = [_sub(p, light) for p in points]
    along = [sign * d[k] for d in ds]
    if all(a < near for a in along) or all(a > far for a in along):
        return False
    for j in range(3):
        if j == k:
            continue
        for side in (1.0, -1.0):
            if all(a - side * d[j] < 0.0 for a, d in zip(along, ds)):
                return False
    return True


def point_maps(
    light: Point, region: list[Point], casters: list[Box], size: int, near: float = POINT_NEAR
) -> tuple[ShadowMap | None, ...] | None:
    """The six cube faces of a point light: 90-degree perspectives from the light, near at
    `near` (POINT_NEAR; frame.shadow_faces.NEAR_CLOSE for a light close to a caster), far past
    the farthest caster corner and region vertex along the face's axis (its depth), DEPTH_PAD
    beyond. A face is None when its frustum cannot see the region (nothing in
    view looks it up) or holds no caster's box (its map would be empty: everything it covers is
    lit); all six None gives None."""
    if not region or not casters:
        return None
    reach = 0.0
    for p in [c for box in casters for c in box_corners(box)] + region:
        d = _sub(p, light)
        reach = max(reach, abs(d[0]), abs(d[1]), abs(d[2]))
    far = max(reach + DEPTH_PAD, 2.0 * near)
    projection = cube_projection(near, far)
    faces = []
    for axis, up in CUBE_FACES:
        seen = _face_holds(axis, light, region, far, near)
        if not seen or not any(_face_holds(axis, light, box_corners(box), far, near) for box in casters):
            faces.append(None)
            continue
        faces.append(
            ShadowMap(view=light_view(light, axis, up), projection=projection, size=size, texel_world=2.0 / size)
        )
    return tuple(faces) if any(f is not None for f in faces) else None
