"""Small hand-made scenes for the accuracy work: meshes (through dodgeshade.frame.meshes, so their
tangents are the project's own), textures, and frames around them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dodgeshade.frame.description import DirectionalLight, Draw, Frame, Material, PointLight, look_at, perspective
from dodgeshade.frame.meshes import MeshData, make_submesh
from dodgeshade.frame.scene import SceneResources

DARK = (0.0, 0.0, 0.0)
OFF = PointLight((0.0, 0.0, 0.0), DARK, (1.0, 0.0, 0.0))


def material(ambient=0.2, diffuse=(0.7, 0.6, 0.5), specular=0.4, shininess=16.0) -> Material:
    def rgb(v):
        return tuple(float(x) for x in (v if isinstance(v, tuple) else (v, v, v)))

    return Material(rgb(ambient), rgb(diffuse), rgb(specular), float(shininess))


def mesh(name: str, positions, normals, uvs, indices) -> MeshData:
    return MeshData(name, (make_submesh(name, positions, normals, uvs, indices),))


def quad(name: str, centre, normal, size=2.0, uv_basis=None, uvs=None, normals=None, spin=0.0) -> MeshData:
    """A square of side `size` facing `normal` (counter-clockwise seen from that side), with
    u along its first edge and v along its second unless `uvs` (4 x 2) says otherwise."""
    n = np.asarray(normal, dtype=np.float64)
    n /= np.linalg.norm(n)
    helper = np.array([0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    c, s = math.cos(spin), math.sin(spin)
    e1, e2 = c * e1 + s * e2, -s * e1 + c * e2
    h = size / 2.0
    offsets = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    positions = [np.asarray(centre) + h * (a * e1 + b * e2) for a, b in offsets]
    uvs = uvs if uvs is not None else [((a + 1) / 2, (b + 1) / 2) for a, b in offsets]
    normals = normals if normals is not None else [n] * 4
    return mesh(name, positions, normals, uvs, [(0, 1, 2), (0, 2, 3)])


@dataclass(frozen=True)
class Grid:
    """A parametric surface tessellated on a (u, v) grid: vertex (i, j) at (i / U, j / V),
    two triangles per cell, (00, 10, 11) and (00, 11, 01), less those of zero area."""

    columns: int  # U
    rows: int  # V
    dropped: np.ndarray  # (U, V, 2) bool: the cell's triangle was of zero area (a pole)


def grid_mesh(name: str, surface, columns: int, rows: int) -> tuple[MeshData, Grid]:
    """`surface(u, v)` gives (positions, unit normals) of arrays of u and v in [0, 1]."""
    u, v = np.meshgrid(np.arange(columns + 1) / columns, np.arange(rows + 1) / rows, indexing="ij")
    positions, normals = surface(u.ravel(), v.ravel())
    index = np.arange((columns + 1) * (rows + 1)).reshape(columns + 1, rows + 1)
    v00, v10, v01, v11 = index[:-1, :-1], index[1:, :-1], index[:-1, 1:], index[1:, 1:]
    tris = np.stack([np.stack([v00, v10, v11], -1), np.stack([v00, v11, v01], -1)], axis=2)  # (U, V, 2, 3)
    p = positions[tris]
    cross = np.cross(p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :])
    dropped = np.linalg.norm(cross, axis=-1) < 1e-12
    if np.sum(cross * normals[tris[..., 0]]) < 0:  # wind counter-clockwise seen from outside
        tris = tris[..., [0, 2, 1]]
    keep = tris[~dropped]
    uvs = np.stack([u.ravel(), v.ravel()], axis=1)
    return mesh(name, positions, normals, uvs, keep), Grid(columns, rows, dropped)


def sphere_surface(u, v):
    """The unit sphere: u around the y axis, v from the south pole (0) to the north (1)."""
    theta, phi = math.pi * (1.0 - v), 2.0 * math.pi * u
    p = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)], axis=-1)
    return p, p.copy()


TORUS_R, TORUS_r = 1.0, 0.4


def torus_surface(u, v, big=TORUS_R, small=TORUS_r):
    """A torus about the y axis: u round the axis, v round the tube."""
    phi, psi = 2.0 * math.pi * u, 2.0 * math.pi * v
    n = np.stack([np.cos(psi) * np.cos(phi), np.sin(psi), -np.cos(psi) * np.sin(phi)], axis=-1)
    ring = np.stack([np.cos(phi), np.zeros_like(phi), -np.sin(phi)], axis=-1)
    return big * ring + small * n, n


def uv_sphere(name: str, segments: int, rings: int) -> MeshData:
    return grid_mesh(name, sphere_surface, segments, rings)[0]


def ridge_map(size=64, ridges=4, strength=0.25) -> np.ndarray:
    """A normal map of ridges across v (glTF convention; row 0 is v = 1)."""
    v = (size - 1 - np.arange(size) + 0.5) / size
    slope = strength * 2 * math.pi * ridges * np.cos(2 * math.pi * ridges * v)
    n = np.stack([np.zeros(size), -slope, np.ones(size)], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    rgb = np.round((n + 1) / 2 * 255).astype(np.uint8)
    return np.repeat(rgb[:, None, :], size, axis=1)


def bumps_map(size=64, seed=7) -> np.ndarray:
    """A normal map with bumps in both directions, from a smooth periodic height field."""
    rng = np.random.default_rng(seed)
    x = np.arange(size) / size
    h = np.zeros((size, size))
    for _ in range(6):
        kx, ky = rng.integers(1, 5, 2)
        h += rng.uniform(0.2, 1.0) * np.sin(2 * math.pi * (kx * x[None, :] + ky * x[:, None]) + rng.uniform(0, 6.3))
    gy, gx = np.gradient(h * 0.05 * size, axis=(0, 1))
    n = np.stack([-gx, gy, np.ones_like(h)], axis=-1)  # row 0 is the top: +v is up the image
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.round((n + 1) / 2 * 255).astype(np.uint8)


def constant_map(rgb, size=8) -> np.ndarray:
    return np.full((size, size, 3), rgb, dtype=np.uint8)


def checker_map(size=32, cells=4) -> np.ndarray:
    i = np.arange(size) * cells // size
    board = (i[:, None] + i[None, :]) % 2
    return np.where(board[..., None] == 1, np.array([220, 180, 90], np.uint8), np.array([60, 90, 160], np.uint8))


def resources(meshes: dict, textures: dict | None = None, texture_filter: str = "exact") -> SceneResources:
    return SceneResources(
        meshes=meshes, textures=textures or {}, materials={}, material_maps={}, texture_filter=texture_filter
    )


def draw(mesh_name: str, method: str, model=None, mat: Material | None = None, **kw) -> Draw:
    model = np.eye(4) if model is None else np.asarray(model, dtype=np.float64)
    return Draw(mesh_name, method, model[None], (mat or material(),), **kw)


def frame(
    draws,
    width=64,
    height=48,
    eye=(0.0, 0.0, 0.0),
    target=(0.0, 0.0, -1.0),
    up=(0.0, 1.0, 0.0),
    fov_deg=40.0,
    near=0.1,
    far=100.0,
    ambient=(0.2, 0.2, 0.2),
    directional=None,
    points=(OFF, OFF),
    lighting="classic",
) -> Frame:
    directional = directional or DirectionalLight((0.0, 0.0, 1.0), DARK)
    return Frame(
        index=0,
        tick=0,
        width=width,
        height=height,
        view=look_at(eye, target, up),
        projection=perspective(math.radians(fov_deg), width / height, near, far),
        ambient=tuple(ambient),
        directional=directional,
        points=tuple(points),
        wobble_phase=0.0,
        background=(0.05, 0.05, 0.08),
        draws=tuple(draws),
        lighting=lighting,
    )


def orthographic(left, right, bottom, top, near, far) -> np.ndarray:
    """glOrtho: eye-space z from -near to -far maps to [-1, 1]; w stays 1."""
    m = np.eye(4)
    m[0, 0], m[0, 3] = 2.0 / (right - left), -(right + left) / (right - left)
    m[1, 1], m[1, 3] = 2.0 / (top - bottom), -(top + bottom) / (top - bottom)
    m[2, 2], m[2, 3] = -2.0 / (far - near), -(far + near) / (far - near)
    return m


def unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, dtype=np.float64)
    return tuple(float(x) for x in v / np.linalg.norm(v))


def translate(x, y, z) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def window_ray(frame_: Frame, px: float, py: float) -> tuple[np.ndarray, np.ndarray]:
    """World-space origin and unit direction of the ray through window point (px, py) (y up)."""
    inverse = np.linalg.inv(frame_.projection @ frame_.view)
    ndc = np.array([2.0 * px / frame_.width - 1.0, 2.0 * py / frame_.height - 1.0])
    near = inverse @ np.array([*ndc, -1.0, 1.0])
    far = inverse @ np.array([*ndc, 1.0, 1.0])
    near, far = near[:3] / near[3], far[:3] / far[3]
    direction = far - near
    return near, direction / np.linalg.norm(direction)


# Shadow maps for hand-made frames, by the frame builder's own maths (frame/shadows.py), fitted
# to a box the caller names (the game's frames fit theirs to the arena in view).


def shadow_settings(map_size=256, filter="pcf", pcf_kernel=3, bias_constant=0.02, bias_slope=3.0, casters=None):
    from dodgeshade.frame.shadows import CASTER_KINDS, ShadowSettings

    return ShadowSettings(
        True, map_size, filter, pcf_kernel, bias_constant, bias_slope, frozenset(casters or CASTER_KINDS)
    )


def with_shadows(
    frame_: Frame, lo, hi, settings=None, casters=None, resources: SceneResources | None = None, fitted: bool = False
) -> Frame:
    """The frame with every lit draw casting (or those whose mesh is in `casters`) and maps for
    its lights that are not black: the sun's and each point light's cube, seeing the box [lo, hi]
    (with `fitted` and `resources`, fitted to the casting instances' boxes within it, as the frame
    builder fits them; else to the whole box).
    With `resources`, the frame builder's face and near rules (dodgeshade.frame.shadow_faces)
    decide each part's faces and each light's near distance, as in a game frame; without, every
    part is drawn with both faces and every light's maps start at POINT_NEAR."""
    from dataclasses import replace

    from dodgeshade.frame.shadow_faces import NEAR_CLOSE, lights_near
    from dodgeshade.frame.shadows import POINT_NEAR, FrameShadows, box_corners, point_maps, sun_map

    settings = settings or shadow_settings()
    draws = tuple(
        replace(d, casts_shadow=casters is None or d.mesh in casters) if d.method != "unlit" else d
        for d in frame_.draws
    )
    lights = [tuple(float(x) for x in p.position) for p in frame_.points]
    close = (False,) * len(lights)
    if resources is not None:
        draws = _face_rule(frame_, draws, resources)
        close = lights_near(draws, resources.meshes, lights)
    box = (tuple(float(x) for x in lo), tuple(float(x) for x in hi))
    region, size = box_corners(box), settings.map_size
    boxes = _caster_boxes(draws, resources) if fitted and resources is not None else [box]
    sun = frame_.directional
    directional = sun_map(tuple(sun.direction), region, boxes, size) if max(sun.color) > 0 else None
    points = tuple(
        point_maps(light, region, boxes, settings.face_size, NEAR_CLOSE if near else POINT_NEAR)
        if max(p.color) > 0
        else None
        for p, light, near in zip(frame_.points, lights, close)
    )
    return replace(frame_, draws=draws, shadows=FrameShadows(settings, directional, points))


def _caster_boxes(draws, resources: SceneResources) -> list:
    """Each casting instance's box, as the frame builder takes them for its maps."""
    from dodgeshade.frame.description import swayed_box
    from dodgeshade.frame.shadows import transform_box

    boxes = []
    for d in draws:
        if d.casts_shadow:
            lo, hi = swayed_box(*resources.meshes[d.mesh].bounds(), d.wobble)
            boxes += [transform_box(model, (lo, hi)) for model in d.models]
    return boxes


def _face_rule(frame_: Frame, draws, resources: SceneResources) -> tuple:
    """The draws with each casting one's `shadow_front_only` decided by the frame builder's rule."""
    from dataclasses import replace

    from dodgeshade.frame.shadow_faces import front_only_parts

    points = [tuple(float(x) for x in p.position) for p in frame_.points if max(p.color) > 0.0]
    below = any(p[1] < 0.0 for p in points) or frame_.directional.direction[1] < 0.0
    return tuple(
        replace(d, shadow_front_only=front_only_parts(resources.meshes[d.mesh], d.models, d.wobble, points, below))
        if d.casts_shadow
        else d
        for d in draws
    )


def box(name: str, lo, hi) -> MeshData:
    """An axis-aligned box, four vertices per face with its outward normal, counter-clockwise
    seen from outside."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    positions, normals, uvs, indices = [], [], [], []
    for axis in range(3):
        for side in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = side
            u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3
            corners = []
            for a, b in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = np.where(n > 0, hi, lo).astype(np.float64)
                p[u_axis] = (lo, hi)[a][u_axis]
                p[v_axis] = (lo, hi)[b][v_axis]
                corners.append(p)
            first = len(positions)
            positions += corners
            normals += [n] * 4
            uvs += [(0, 0), (1, 0), (1, 1), (0, 1)]
            e = np.cross(corners[1] - corners[0], corners[2] - corners[0])
            quad = [(0, 1, 2), (0, 2, 3)] if np.dot(e, n) > 0 else [(0, 2, 1), (0, 3, 2)]
            indices += [tuple(first + i for i in t) for t in quad]
    return mesh(name, positions, normals, uvs, indices)
