"""The curved reflectors and refractors of a frame (docs/reflections.md, "Chrome and glass"):
which instances reflect or let light through (a player or enemy whose material has
`reflectivity` or `transparency` above 0, drawn by a lit method that reflects), only those in
the camera's frustum, each with its bounding sphere, its material and the face size of the cube
map GL renders from its centre, chosen from its size on screen. Pure functions; their numbers
reach the frame description, so they use IEEE-exact maths only (tests/test_detmath_guard.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

CURVED_METHODS = ("normalmap", "phong")  # the lit methods that reflect; flat and unlit draw none of it
# The cube map's face size: the power of two at or above CUBE_SCALE times the bounding sphere's
# diameter on screen, in pixels, clamped to this range (docs/reflections.md, "GL"; the scale is the
# study's choice: coarser faces are nearer the exact rays' texture filtering, and cheaper).
CUBE_MIN, CUBE_MAX = 16, 256
CUBE_SCALE = 0.25
CUBE_NEAR = 0.01  # the cube faces' near plane, world units: nearer than this, another object is cut
# World -> face-camera rotations of the six faces, in GL's cube-map order (+x, -x, +y, -y, +z,
# -z): the rows are the face's right, up and backward axes (a face looks along its axis, with
# GL's cube-map conventions for up).
_FACE_AXES = (
    ((0, 0, -1), (0, -1, 0), (-1, 0, 0)),
    ((0, 0, 1), (0, -1, 0), (1, 0, 0)),
    ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    ((-1, 0, 0), (0, -1, 0), (0, 0, 1)),
)


@dataclass(frozen=True)
class CurvedSurface:
    draw: int  # index in Frame.draws
    instance: int  # index among that draw's instances
    centre: tuple[float, float, float]  # of its bounding sphere, world
    radius: float  # of its bounding sphere, world units
    reflectivity: float  # Fresnel F0
    transparency: float  # T
    ior: float  # n
    face: int  # cube-map face size, texels

    @property
    def vanishes(self) -> bool:
        """T = 1 and n = 1: the colour is exactly what lies behind along the view ray, the frame
        without the object (docs/reflections.md), so GL leaves it out of the frame's own pass."""
        return self.transparency == 1.0 and self.ior == 1.0


def is_curved(material, method: str) -> bool:
    """Does a draw of `method` with `material` reflect or let light through?"""
    return method in CURVED_METHODS and (material.reflectivity > 0.0 or material.transparency > 0.0)


def mesh_sphere(parts) -> tuple[tuple[float, float, float], float]:
    """A bounding sphere of a mesh's vertices (`parts`: each part's (V, 3) positions, object
    space): centred on their box's centre, reaching the farthest vertex."""
    lo = [min(float(p[:, k].min()) for p in parts) for k in range(3)]
    hi = [max(float(p[:, k].max()) for p in parts) for k in range(3)]
    centre = tuple((lo[k] + hi[k]) / 2.0 for k in range(3))
    far = 0.0
    for p in parts:
        d = [p[:, k] - centre[k] for k in range(3)]
        far = max(far, float((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).max()))
    return centre, math.sqrt(far)


def mesh_spheres(meshes: dict, names) -> dict:
    """Each named mesh's object-space bounding sphere (mesh_sphere), as curved_surfaces takes them."""
    return {name: mesh_sphere([part.positions for part in meshes[name].parts]) for name in names}


def _apply(m, p) -> tuple[float, float, float]:
    """The point p transformed by the 4 x 4 matrix m (written out)."""
    return tuple(float(m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3]) for r in range(3))


def sphere_in_frustum(centre_eye, radius: float, projection: np.ndarray) -> bool:
    """Does a sphere (eye space) reach into the frustum of `projection`? Against its six planes
    (rows of the clip matrix, Gribb and Hartmann), each normalised: conservative at the corners."""
    p = [[float(v) for v in row] for row in projection]
    x, y, z = (float(c) for c in centre_eye)
    for axis in range(3):
        for sign in (1.0, -1.0):
            a, b, c, d = (p[3][k] + sign * p[axis][k] for k in range(4))
            if a * x + b * y + c * z + d < -radius * math.sqrt(a * a + b * b + c * c):
                return False
    return True


def face_size(centre_eye: np.ndarray, radius: float, projection: np.ndarray, height: int) -> int:
    """The cube map's face size for a sphere seen at `centre_eye`: the power of two at or above
    CUBE_SCALE times its diameter on screen in pixels (projection's y scale times the frame's height
    over the depth), clamped to [CUBE_MIN, CUBE_MAX]; CUBE_MAX where the camera is within the
    sphere's depth."""
    depth = -float(centre_eye[2])
    if depth <= radius:
        return CUBE_MAX
    diameter = CUBE_SCALE * radius * float(projection[1, 1]) * height / depth
    size = CUBE_MIN
    while size < diameter and size < CUBE_MAX:
        size *= 2
    return size


def curved_surfaces(draws, view: np.ndarray, projection: np.ndarray, height: int, spheres: dict) -> tuple:
    """The frame's curved surfaces in the camera's frustum, in draw then instance order; `spheres`
    maps an actor mesh's name to its object-space bounding sphere (mesh_sphere)."""
    out = []
    for k, draw in enumerate(draws):
        if draw.mesh not in spheres:
            continue
        local, radius = spheres[draw.mesh]
        for i, (model, material) in enumerate(zip(draw.models, draw.materials)):
            if not is_curved(material, draw.method):
                continue
            centre = _apply(model, local)
            # the models are rotations times a scale: a column's length is the scale
            scale = max(math.sqrt(sum_squares(model[0][c], model[1][c], model[2][c])) for c in range(3))
            world_radius = radius * scale
            eye = _apply(view, centre)
            if not sphere_in_frustum(eye, world_radius, projection):
                continue
            size = face_size(eye, world_radius, projection, height)
            f0, t, n = material.reflectivity, material.transparency, material.ior
            out.append(CurvedSurface(k, i, centre, world_radius, f0, t, n, size))
    return tuple(out)


def sum_squares(a, b, c) -> float:
    return float(a * a + b * b + c * c)


def face_views(centre) -> np.ndarray:
    """(6, 4, 4) world -> each cube face's camera at `centre`, in GL's face order (the rotations'
    entries are 0 and 1 and -1, so the translation is exact)."""
    views = np.zeros((6, 4, 4))
    for f, rows in enumerate(_FACE_AXES):
        for r, row in enumerate(rows):
            views[f, r, :3] = row
            views[f, r, 3] = -float(row[0] * centre[0] + row[1] * centre[1] + row[2] * centre[2])
        views[f, 3, 3] = 1.0
    return views


def face_projection(far: float, near: float = CUBE_NEAR) -> np.ndarray:
    """A cube face's projection: 90 degrees each way, square (written out: tan 45 degrees is 1)."""
    p = np.zeros((4, 4))
    p[0, 0] = p[1, 1] = 1.0
    p[2, 2] = (far + near) / (near - far)
    p[2, 3] = 2.0 * far * near / (near - far)
    p[3, 2] = -1.0
    return p


def far_plane(projection: np.ndarray) -> float:
    """The far plane of a perspective projection made by description.perspective."""
    return float(projection[2, 3] / (projection[2, 2] + 1.0))


def without_instance(draws, surface: CurvedSurface) -> tuple:
    """The frame's draws without the surface's own instance (an object does not see itself)."""
    out = []
    for k, draw in enumerate(draws):
        if k != surface.draw:
            out.append(draw)
            continue
        keep = [i for i in range(draw.instances) if i != surface.instance]
        if keep:
            out.append(instances_of(draw, keep))
    return tuple(out)


def instances_of(draw, chosen: list[int]):
    """The draw with only its instances `chosen` (indices)."""
    return replace(draw, models=draw.models[chosen], materials=tuple(draw.materials[i] for i in chosen))


def face_frame(frame, surface: CurvedSurface, face: int, view: np.ndarray):
    """What face `face` of the surface's cube map shows: the frame from the surface's centre along
    the face's axis (`view`, one of face_views), without the surface itself, each surface in it
    drawn with its own colour (no mirror, no curved surface: one bounce)."""
    projection = face_projection(far_plane(frame.projection))
    draws = without_instance(frame.draws, surface)
    return replace(frame, view=view, projection=projection, draws=draws, mirror=None, curved=())
