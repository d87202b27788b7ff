"""The chrome and glass in GL (docs/reflections.md, "Chrome and glass"): per curved surface of a
frame, a cube map rendered from its bounding sphere's centre (six faces, float colour and depth,
every draw but the surface itself), which its own program (shaders/curved.glsl) samples for what
its reflected and refracted rays meet. Made only in runs with a curved surface configured."""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.curved import CUBE_NEAR, CurvedSurface, far_plane

COLOR_UNIT, DEPTH_UNIT = 7, 8  # texture units (0 - 4: material maps, shadow maps, wall cells; 5, 6: the mirror)
CURVED_STEPS = 6  # refinements of a looked-up ray's length from the cube's depth (parallax)
MAX_INSIDE = 3  # the most segments a refracted ray runs inside a glass (issue 29's model)


class CubeTarget:
    """One cube map: an RGBA32F colour cube (bilinear, seamless) and a 32-bit float depth cube
    (read texel by texel), `size` texels a side, with a framebuffer that draws one face at a time."""

    def __init__(self, size: int):
        from OpenGL import GL

        self.size = size
        self.color, self.depth = (int(t) for t in GL.glGenTextures(2))
        for texture, internal, fmt, filt in (
            (self.color, GL.GL_RGBA32F, GL.GL_RGBA, GL.GL_LINEAR),
            (self.depth, GL.GL_DEPTH_COMPONENT32F, GL.GL_DEPTH_COMPONENT, GL.GL_NEAREST),
        ):
            GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, texture)
            for face in range(6):
                target = GL.GL_TEXTURE_CUBE_MAP_POSITIVE_X + face
                GL.glTexImage2D(target, 0, internal, size, size, 0, fmt, GL.GL_FLOAT, None)
            for name, value in (
                (GL.GL_TEXTURE_MIN_FILTER, filt),
                (GL.GL_TEXTURE_MAG_FILTER, filt),
                (GL.GL_TEXTURE_WRAP_S, GL.GL_CLAMP_TO_EDGE),
                (GL.GL_TEXTURE_WRAP_T, GL.GL_CLAMP_TO_EDGE),
                (GL.GL_TEXTURE_WRAP_R, GL.GL_CLAMP_TO_EDGE),
                (GL.GL_TEXTURE_MAX_LEVEL, 0),
            ):
                GL.glTexParameteri(GL.GL_TEXTURE_CUBE_MAP, name, value)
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

    def bind(self) -> None:
        """The cube's textures bound for a curved draw."""
        from OpenGL import GL

        for unit, texture in ((COLOR_UNIT, self.color), (DEPTH_UNIT, self.depth)):
            GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
            GL.glBindTexture(GL.GL_TEXTURE_CUBE_MAP, texture)
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def delete(self) -> None:
        from OpenGL import GL

        GL.glDeleteFramebuffers(1, [self.fbo])
        GL.glDeleteTextures(2, [self.color, self.depth])


class CubeMaps:
    """The run's cube maps, made on first use and kept: one per (place in a frame's curved list,
    face size), so a frame's surfaces never share one."""

    def __init__(self):
        from OpenGL import GL

        GL.glEnable(GL.GL_TEXTURE_CUBE_MAP_SEAMLESS)  # bilinear reads across a face's edge
        self.targets: dict[tuple[int, int], CubeTarget] = {}

    def target(self, slot: int, size: int) -> CubeTarget:
        key = slot, size
        if key not in self.targets:
            self.targets[key] = CubeTarget(size)
        return self.targets[key]

    def delete(self) -> None:
        for target in self.targets.values():
            target.delete()
        self.targets.clear()


def curved_uniforms(frame, surface: CurvedSurface) -> dict:
    """A curved draw's uniforms (shaders/curved.glsl): its cube map, its sphere in eye space, the
    faces' planes and its material."""
    view = frame.view
    centre = view[:3, :3] @ np.asarray(surface.centre) + view[:3, 3]
    return {
        "u_cube_color": COLOR_UNIT,
        "u_cube_depth": DEPTH_UNIT,
        "u_cube_centre": centre,
        "u_cube_radius": float(surface.radius),
        "u_cube_planes": np.array([CUBE_NEAR, far_plane(frame.projection)]),
        "u_cube_world": view[:3, :3].T.copy(),
        "u_curved_f0": float(surface.reflectivity),
        "u_curved_transparency": float(surface.transparency),
        "u_curved_ior": float(surface.ior),
    }
