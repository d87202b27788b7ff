"""Small scenes for renderer tests: hand-made meshes, materials, lights and frames."""

import math

import numpy as np

from dodgeshade.frame.description import DirectionalLight, Draw, Frame, Material, PointLight, perspective
from dodgeshade.frame.meshes import MeshData, make_submesh
from dodgeshade.frame.scene import SceneResources

DARK = (0.0, 0.0, 0.0)
NO_POINTS = (PointLight((0.0, 0.0, 0.0), DARK, (1.0, 0.0, 0.0)), PointLight((0.0, 0.0, 0.0), DARK, (1.0, 0.0, 0.0)))


def quad(size=2.0, uv_repeat=1.0) -> MeshData:
    """A square in the xy plane facing +z, centred on the origin; u along +x, v along +y."""
    h = size / 2
    positions = [(-h, -h, 0.0), (h, -h, 0.0), (h, h, 0.0), (-h, h, 0.0)]
    uvs = [((x + h) / size * uv_repeat, (y + h) / size * uv_repeat) for x, y, _ in positions]
    return MeshData("quad", (make_submesh("quad", positions, [(0, 0, 1)] * 4, uvs, [(0, 1, 2), (0, 2, 3)]),))


def sphere(segments=12, rings=8) -> MeshData:
    """A UV sphere of radius 1 with smooth normals."""
    positions, uvs = [], []
    for r in range(rings + 1):
        theta = math.pi * r / rings
        for s in range(segments + 1):
            phi = 2 * math.pi * s / segments
            positions.append((math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi)))
            uvs.append((s / segments, 1 - r / rings))
    indices = []
    for r in range(rings):
        for s in range(segments):
            a, b = r * (segments + 1) + s, (r + 1) * (segments + 1) + s
            if r > 0:
                indices.append((a, b, a + 1))
            if r < rings - 1:
                indices.append((a + 1, b, b + 1))
    positions = np.array(positions)
    return MeshData("sphere", (make_submesh("sphere", positions, positions, uvs, indices),))


def resources(meshes: dict, textures: dict | None = None) -> SceneResources:
    return SceneResources(meshes=meshes, textures=textures or {}, materials={}, material_maps={})


def material(ambient=(0.1, 0.1, 0.1), diffuse=(0.6, 0.6, 0.6), specular=(0.0, 0.0, 0.0), shininess=16.0) -> Material:
    return Material(tuple(ambient), tuple(diffuse), tuple(specular), float(shininess))


def translate(x, y, z, scale=(1.0, 1.0, 1.0), rotate_x=0.0):
    c, s = math.cos(rotate_x), math.sin(rotate_x)
    rot = np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])
    m = np.diag([*scale, 1.0]) @ np.eye(4)
    m = rot @ m
    m[:3, 3] = (x, y, z)
    return m


def frame(draws, width=96, height=96, ambient=(0.2, 0.2, 0.2), directional=None, points=NO_POINTS, fov=40.0):
    """A frame seen from the origin looking down -z (view = identity)."""
    directional = directional or DirectionalLight((0.0, 0.0, 1.0), DARK)
    return Frame(
        index=0,
        tick=0,
        width=width,
        height=height,
        view=np.eye(4),
        projection=perspective(math.radians(fov), width / height, 0.1, 100.0),
        ambient=ambient,
        directional=directional,
        points=points,
        wobble_phase=0.0,
        background=(0.0, 0.0, 0.0),
        draws=tuple(draws),
    )


def draw(mesh, method, model, mat=None, **kw) -> Draw:
    return Draw(mesh, method, np.asarray(model)[None], (mat or material(),), **kw)


def renderer(res, width=96, height=96, samples=1, methods=("phong", "normalmap", "flat", "unlit")):
    from dodgeshade.render.gl_renderer import GLRenderer

    return GLRenderer(
        res,
        width,
        height,
        samples=samples,
        platform="osmesa",
        methods=set(methods),
        capacities={name: 4 for name in res.meshes},
    )


def render(res, frame_, **kw) -> np.ndarray:
    """Render one frame with a fresh renderer; returns the (H, W, 3) uint8 image."""
    r = renderer(res, frame_.width, frame_.height, **kw)
    try:
        color, _, _ = r.render(frame_)
        return color.copy()
    finally:
        r.delete()


def project(point, frame_) -> tuple[float, float]:
    """Window coordinates (x right, y down, pixel centres at +0.5) of an eye-space point."""
    clip = frame_.projection @ np.append(point, 1.0)
    ndc = clip[:3] / clip[3]
    return (ndc[0] + 1) / 2 * frame_.width, (1 - ndc[1]) / 2 * frame_.height
