"""The chrome and glass in GL (docs/reflections.md, "Chrome and glass"): per curved surface of a
frame, a cube map rendered from its bounding sphere's centre (six faces, float colour and depth,
every draw but the surface itself), which its own program (shaders/curved.glsl) samples for what
its reflected and refracted rays meet; and, for a glass's mesh, its own triangles in a float
texture, which the program's refracted rays are traced against inside. Made only in runs with a
curved surface configured."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dodgeshade.frame.curved import CUBE_NEAR, CurvedSurface, far_plane
from dodgeshade.render.textures import bind_units, clamp_one_level

# texture units (0 - 4: material maps, shadow maps, wall cells; 5, 6: the mirror)
COLOR_UNIT, DEPTH_UNIT, TRIANGLES_UNIT, BOXES_UNIT = 7, 8, 9, 10
# A looked-up ray is marched through the cube's depth (parallax): CURVED_MARCH steps growing from
# CURVED_T0 (world units) by 2^(1/2) each, to 25 units (the arena's size), then CURVED_STEPS halvings.
CURVED_MARCH, CURVED_T0, CURVED_STEPS = 18, 0.05, 6
CURVED_REACH = CURVED_T0 * 511.0  # the march's last step, world units (2^9 - 1 steps of CURVED_T0)
# The colour cube mip-mapped after its faces are drawn ("": not), read at the level of the
# looked-up direction's footprint on screen (textureGrad), as the frame reads its own textures:
# "grad" its larger derivative across the pixel quad (GL's rule), "shorter" its shorter one;
# "reflected": as "shorter" for the reflected rays, the refracted ones at the base level.
MIP_MODES = ("", "grad", "shorter", "reflected")
CURVED_MIP = "reflected"  # the study's choice (docs/reflections.md)
MAX_INSIDE = 3  # the most segments a refracted ray runs inside a glass (issue 29's model)
CLUSTER = 16  # consecutive own triangles under one box, which a ray inside tests first
GROUP = 8  # consecutive clusters under one box, tested before theirs
INSIDE_EPS = 1e-4  # object units: an inside ray's self-intersection margin (the meshes' details are 0.01 and up)


# The cube faces draw back faces too: what a ray from inside another object meets is that object's
# inside, as the exact rays meet it (a reflector half inside a wall cell; docs/reflections.md).
CUBE_BACK_FACES = True
MIP_DEFINES = {
    "": ("CURVED_MIP_REFRACTED true",),
    "grad": ("CURVED_MIP", "CURVED_MIP_REFRACTED true"),
    "shorter": ("CURVED_MIP", "CURVED_MIP_SHORTER", "CURVED_MIP_REFRACTED true"),
    "reflected": ("CURVED_MIP", "CURVED_MIP_SHORTER", "CURVED_MIP_REFRACTED false"),
}


@dataclass(frozen=True)
class CurvedLookup:
    """How GL makes and looks up a cube map: the march's steps (its growth chosen so that it
    reaches CURVED_REACH in any number of them), the halvings of the step found, whether the
    colour cube is mip-mapped, and whether its faces draw back faces. The study of
    docs/reflections.md varies them; the defaults are its choice."""

    march: int = CURVED_MARCH
    steps: int = CURVED_STEPS
    mip: str = CURVED_MIP  # one of MIP_MODES
    back_faces: bool = CUBE_BACK_FACES

    def defines(self) -> tuple[str, ...]:
        growth = math.log2(CURVED_REACH / CURVED_T0 + 1.0) / self.march  # 0.5 for 18 steps
        return (
            f"CURVED_STEPS {int(self.steps)}",
            f"CURVED_MARCH {int(self.march)}",
            f"CURVED_GROWTH {growth!r}",
            f"CURVED_T0 {CURVED_T0!r}",
        ) + MIP_DEFINES[self.mip]


class CubeTarget:
    """One cube map: an RGBA32F colour cube (bilinear, seamless; with `mip`, trilinear over a mip
    chain made after its faces are drawn) and a 32-bit float depth cube (read texel by texel),
    `size` texels a side, with a framebuffer that draws one face at a time."""

    def __init__(self, size: int, mip: bool = False):
        from OpenGL import GL

        self.size, self.mip = size, mip
        self.color, self.depth = (int(t) for t in GL.glGenTextures(2))
        for texture, internal, fmt, filt in (
            (self.color, GL.GL_RGBA32F, GL.GL_RGBA, GL.GL_LINEAR),
            (self.depth, GL.GL_DEPTH_COMPONENT32F, GL.GL_DEPTH_COMPONENT, GL.GL_NEAREST),
        ):
            GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, texture)
            for face in range(6):
                target = GL.GL_TEXTURE_CUBE_MAP_POSITIVE_X + face
                GL.glTexImage2D(target, 0, internal, size, size, 0, fmt, GL.GL_FLOAT, None)
            clamp_one_level(GL.GL_TEXTURE_CUBE_MAP, filt)
        if mip:
            GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, self.color)
            GL.glTexParameteri(GL.GL_TEXTURE_CUBE_MAP, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR_MIPMAP_LINEAR)
            GL.glTexParameteri(GL.GL_TEXTURE_CUBE_MAP, GL.GL_TEXTURE_MAX_LEVEL, int(math.log2(size)))
            GL.glGenerateMipmap(GL.GL_TEXTURE_CUBE_MAP)  # the levels' storage
        GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, 0)
        self.fbo = int(GL.glGenFramebuffers(1))

    def begin(self, face: int, background) -> None:
        """Bind face `face` (GL's order: +x, -x, +y, -y, +z, -z) and clear it to the background."""
        from OpenGL import GL

        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo)
        target = GL.GL_TEXTURE_CUBE_MAP_POSITIVE_X + face
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, target, self.color, 0)
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, target, self.depth, 0)
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(f"a cube map's framebuffer is incomplete (status 0x{int(status):x})")
        GL.glViewport(0, 0, self.size, self.size)
        GL.glClearColor(*background, 1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)

    def finish(self) -> None:
        """After its six faces are drawn: the colour cube's mip chain made from them (with `mip`)."""
        if self.mip:
            from OpenGL import GL

            GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, self.color)
            GL.glGenerateMipmap(GL.GL_TEXTURE_CUBE_MAP)
            GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, 0)

    def bind(self) -> None:
        """The cube's textures bound for a curved draw."""
        bind_units(((COLOR_UNIT, self.color), (DEPTH_UNIT, self.depth)), cube=True)

    def delete(self) -> None:
        from OpenGL import GL

        GL.glDeleteFramebuffers(1, [self.fbo])
        GL.glDeleteTextures(2, [self.color, self.depth])


class CubeMaps:
    """The run's cube maps, made on first use and kept: one per (place in a frame's curved list,
    face size), so a frame's surfaces never share one; and each glass mesh's own triangles."""

    def __init__(self, meshes: dict, mip: bool = bool(CURVED_MIP)):
        from OpenGL import GL

        self.mip = mip
        GL.glEnable(GL.GL_TEXTURE_CUBE_MAP_SEAMLESS)  # bilinear reads across a face's edge
        self.targets: dict[tuple[int, int], CubeTarget] = {}
        self.meshes = meshes  # name -> MeshData
        self.own: dict[str, OwnTriangles] = {}

    def triangles(self, mesh: str) -> OwnTriangles:
        if mesh not in self.own:
            self.own[mesh] = OwnTriangles(self.meshes[mesh].parts)
        return self.own[mesh]

    def target(self, slot: int, size: int) -> CubeTarget:
        key = slot, size
        if key not in self.targets:
            self.targets[key] = CubeTarget(size, self.mip)
        return self.targets[key]

    def delete(self) -> None:
        for target in (*self.targets.values(), *self.own.values()):
            target.delete()
        self.targets.clear()
        self.own.clear()


def own_triangles(parts) -> tuple[np.ndarray, np.ndarray]:
    """A mesh's triangles as the inside path reads them (object space, float32), in the Morton
    order of their centroids: (T, 6, 4) rows of v0, e1, e2 and the corners' unit normals; and the
    boxes (lo, hi), padded by INSIDE_EPS: (C + G, 2, 4), first those of each CLUSTER consecutive
    triangles (C of them), then those of each GROUP consecutive clusters (G)."""
    corners = np.concatenate([p.positions[p.indices] for p in parts])
    normals = np.concatenate([p.normals[p.indices] for p in parts])
    order = morton_order(corners.mean(axis=1))  # neighbours together: small boxes
    corners, normals = corners[order], normals[order]
    rows = np.zeros((len(corners), 6, 4), dtype=np.float32)
    rows[:, 0, :3] = corners[:, 0]
    rows[:, 1, :3] = corners[:, 1] - corners[:, 0]
    rows[:, 2, :3] = corners[:, 2] - corners[:, 0]
    rows[:, 3:6, :3] = normals
    clusters = -(-len(corners) // CLUSTER)
    groups = -(-clusters // GROUP)
    boxes = np.zeros((clusters + groups, 2, 4), dtype=np.float32)
    for row, (start, size) in enumerate(
        [(c * CLUSTER, CLUSTER) for c in range(clusters)]
        + [(g * GROUP * CLUSTER, GROUP * CLUSTER) for g in range(groups)]
    ):
        points = corners[start : start + size].reshape(-1, 3)
        boxes[row, 0, :3] = points.min(axis=0) - INSIDE_EPS
        boxes[row, 1, :3] = points.max(axis=0) + INSIDE_EPS
    return rows, boxes


def morton_order(points: np.ndarray, bits: int = 10) -> np.ndarray:
    """The order of `points` (N, 3) along the Z-order curve of their box, quantised to `bits` a
    coordinate (stable: ties keep their order)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    q = ((points - lo) / np.maximum(hi - lo, 1e-12) * ((1 << bits) - 1)).astype(np.int64)
    code = np.zeros(len(points), dtype=np.int64)
    for bit in range(bits):
        for axis in range(3):
            code |= ((q[:, axis] >> bit) & 1) << (3 * bit + axis)
    return np.argsort(code, kind="stable")


class OwnTriangles:
    """A glass mesh's own triangles and cluster boxes, as two RGBA32F textures read texel by texel."""

    def __init__(self, parts):
        from OpenGL import GL

        rows, boxes = own_triangles(parts)
        self.count = len(rows)
        self.textures = [int(t) for t in GL.glGenTextures(2)]
        for texture, data in zip(self.textures, (rows, boxes)):
            GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
            height, width = data.shape[:2]
            GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA32F, width, height, 0, GL.GL_RGBA, GL.GL_FLOAT, data)
            clamp_one_level(GL.GL_TEXTURE_2D, GL.GL_NEAREST)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)

    def bind(self) -> None:
        bind_units(zip((TRIANGLES_UNIT, BOXES_UNIT), self.textures))

    def delete(self) -> None:
        from OpenGL import GL

        GL.glDeleteTextures(2, self.textures)


def curved_uniforms(frame, surface: CurvedSurface) -> dict:
    """A curved draw's uniforms (shaders/curved.glsl): its cube map, its sphere in eye space, the
    faces' planes and its material."""
    view = frame.view
    centre = view[:3, :3] @ np.asarray(surface.centre) + view[:3, 3]
    model_view = view @ frame.draws[surface.draw].models[surface.instance]
    return {
        "u_inside_triangles": TRIANGLES_UNIT,
        "u_inside_boxes": BOXES_UNIT,
        "u_inside_object": np.linalg.inv(model_view),
        "u_inside_eye": model_view,
        "u_cube_color": COLOR_UNIT,
        "u_cube_depth": DEPTH_UNIT,
        "u_cube_centre": centre,
        "u_cube_planes": np.array([CUBE_NEAR, far_plane(frame.projection)]),
        "u_cube_world": view[:3, :3].T.copy(),
        "u_curved_f0": float(surface.reflectivity),
        "u_curved_transparency": float(surface.transparency),
        "u_curved_ior": float(surface.ior),
    }
