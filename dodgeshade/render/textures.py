"""Textures on the GPU: our own mip chain (dodgeshade.frame.textures) uploaded level by level,
trilinear and repeating. The reference renderer samples the same stored levels."""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.textures import stored_levels


def upload_texture(image: np.ndarray, texture_filter: str) -> int:
    """Upload an (H, W, 3) uint8 image (row 0 at the top) with its mip chain, stored at the
    precision `texture_filter` names; returns the GL texture name."""
    from OpenGL import GL

    levels = stored_levels(image, texture_filter)
    wide = levels[0].dtype == np.uint16
    internal, kind = (GL.GL_RGB16, GL.GL_UNSIGNED_SHORT) if wide else (GL.GL_RGB8, GL.GL_UNSIGNED_BYTE)
    texture = int(GL.glGenTextures(1))
    GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
    GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)  # rows of any width
    for i, level in enumerate(levels):
        height, width = level.shape[:2]
        GL.glTexImage2D(GL.GL_TEXTURE_2D, i, internal, width, height, 0, GL.GL_RGB, kind, np.ascontiguousarray(level))
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAX_LEVEL, len(levels) - 1)
    for name, value in (
        (GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR_MIPMAP_LINEAR),
        (GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR),
        (GL.GL_TEXTURE_WRAP_S, GL.GL_REPEAT),
        (GL.GL_TEXTURE_WRAP_T, GL.GL_REPEAT),
    ):
        GL.glTexParameteri(GL.GL_TEXTURE_2D, name, value)
    GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
    return texture


def bind_texture(texture: int, unit: int) -> None:
    from OpenGL import GL

    GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
    GL.glBindTexture(GL.GL_TEXTURE_2D, texture)


def clamp_one_level(kind, filt) -> None:
    """The bound texture of `kind` (GL_TEXTURE_2D or a cube map): filter `filt` both ways, clamped
    to its edges, its base level only (the passes' float targets)."""
    from OpenGL import GL

    wraps = (GL.GL_TEXTURE_WRAP_S, GL.GL_TEXTURE_WRAP_T)
    wraps += (GL.GL_TEXTURE_WRAP_R,) if kind == GL.GL_TEXTURE_CUBE_MAP else ()
    for name, value in (
        (GL.GL_TEXTURE_MIN_FILTER, filt),
        (GL.GL_TEXTURE_MAG_FILTER, filt),
        *((wrap, GL.GL_CLAMP_TO_EDGE) for wrap in wraps),
        (GL.GL_TEXTURE_MAX_LEVEL, 0),
    ):
        GL.glTexParameteri(kind, name, value)


def bind_units(units, cube: bool = False) -> None:
    """Bind each (unit, texture) of `units` (2D textures, or cube maps), then make unit 0 active
    again (the material maps' binds assume it)."""
    from OpenGL import GL

    kind = GL.GL_TEXTURE_CUBE_MAP if cube else GL.GL_TEXTURE_2D
    for unit, texture in units:
        GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
        GL.glBindTexture(kind, texture)
    GL.glActiveTexture(GL.GL_TEXTURE0)


def delete_texture(texture: int) -> None:
    from OpenGL import GL

    GL.glDeleteTextures([texture])
