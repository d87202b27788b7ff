"""The floor's planar mirror in GL (docs/reflections.md): a texture at MIRROR_SCALE times the
frame's size, float colour and depth, into which the frame is drawn from the camera mirrored in y = 0 (without the
floor, what lies below the floor clipped away) before the frame itself; the floor's program
(shaders/mirror.glsl) samples it. Made only in runs whose floor reflects."""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.description import Frame
from dodgeshade.frame.mirror import MIRROR_SCALE, MIRROR_STEPS, eye_plane  # noqa: F401 (the renderer's defaults)
from dodgeshade.render.textures import bind_units, clamp_one_level

COLOR_UNIT, DEPTH_UNIT = 5, 6  # texture units (0 - 4: material maps, shadow maps, wall cells)


def mirror_size(width: int, height: int, scale: float) -> tuple[int, int]:
    """The mirror texture's size for a frame's: `scale` times it, at least a texel."""
    return max(1, round(width * scale)), max(1, round(height * scale))


class MirrorTarget:
    """The mirror's framebuffer: an RGBA32F colour texture (bilinear, clamped to the edge) and a
    32-bit float depth texture (read texel by texel), single-sampled."""

    def __init__(self, width: int, height: int):
        from OpenGL import GL

        self.width, self.height = width, height
        self.color, self.depth = (int(t) for t in GL.glGenTextures(2))
        for texture, internal, fmt, kind, filt in (
            (self.color, GL.GL_RGBA32F, GL.GL_RGBA, GL.GL_FLOAT, GL.GL_LINEAR),
            (self.depth, GL.GL_DEPTH_COMPONENT32F, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT, GL.GL_NEAREST),
        ):
            GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
            GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, internal, width, height, 0, fmt, kind, None)
            clamp_one_level(GL.GL_TEXTURE_2D, filt)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        self.fbo = int(GL.glGenFramebuffers(1))
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo)
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_TEXTURE_2D, self.color, 0)
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_TEXTURE_2D, self.depth, 0)
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(f"the mirror's framebuffer is incomplete (status 0x{int(status):x})")

    def begin(self, frame: Frame) -> None:
        """Bind and clear the mirror, clipping on: what follows draws `frame.reflected()`."""
        from OpenGL import GL

        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo)
        GL.glViewport(0, 0, self.width, self.height)
        GL.glClearColor(*frame.background, 1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glEnable(GL.GL_CLIP_DISTANCE0)

    def end(self) -> None:
        """Clipping off, the mirror's textures bound for the floor."""
        from OpenGL import GL

        GL.glDisable(GL.GL_CLIP_DISTANCE0)
        bind_units(((COLOR_UNIT, self.color), (DEPTH_UNIT, self.depth)))

    def delete(self) -> None:
        from OpenGL import GL

        GL.glDeleteFramebuffers(1, [self.fbo])
        GL.glDeleteTextures(2, [self.color, self.depth])


def pass_uniforms(reflected: Frame) -> dict:
    """The mirror pass's own uniform: the floor's plane in the mirrored eye space."""
    return {"u_clip_plane": eye_plane(reflected.view)}


def floor_uniforms(frame: Frame) -> dict:
    """The reflecting floor's uniforms (shaders/mirror.glsl)."""
    return {
        "u_mirror_color": COLOR_UNIT,
        "u_mirror_depth": DEPTH_UNIT,
        "u_mirror_plane": eye_plane(frame.view),
        "u_mirror_projection": frame.projection,
        "u_mirror_unproject": np.linalg.inv(frame.projection),
        "u_mirror_f0": float(frame.mirror.reflectivity),
        "u_mirror_window": np.array([frame.width, frame.height], dtype=np.float64),
    }
