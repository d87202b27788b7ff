"""The walls' grid on the GPU (docs/shadows.md, "Walls"): the cells of frame.wall_grid in an
integer texture the shadowed programs' walk reads (shaders/wall_grid.glsl), uploaded once per
grid, and the walk's uniforms."""

from __future__ import annotations

import numpy as np

WALL_UNIT = 4  # texture unit (0, 1: normal and colour maps; 2, 3: the shadow maps)


class WallGridTexture:
    """One R8UI texture of the cells (texel (c, r) = cells[r, c]), replaced only when a frame
    brings other cells."""

    def __init__(self):
        self.texture = None
        self.cells = b""

    def bind(self, grid) -> None:
        from OpenGL import GL

        if self.texture is None:
            self.texture = int(GL.glGenTextures(1))
        GL.glActiveTexture(GL.GL_TEXTURE0 + WALL_UNIT)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.texture)
        cells = np.ascontiguousarray(grid.cells if grid is not None else np.zeros((1, 1)), dtype=np.uint8)
        key = cells.shape + (cells.tobytes(),)
        if key != self.cells:
            GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
            rows, columns = cells.shape
            GL.glTexImage2D(
                GL.GL_TEXTURE_2D, 0, GL.GL_R8UI, columns, rows, 0, GL.GL_RED_INTEGER, GL.GL_UNSIGNED_BYTE, cells
            )
            for name in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
                GL.glTexParameteri(GL.GL_TEXTURE_2D, name, GL.GL_NEAREST)
            GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAX_LEVEL, 0)
            self.cells = key
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def delete(self) -> None:
        from OpenGL import GL

        if self.texture is not None:
            GL.glDeleteTextures([self.texture])
        self.texture, self.cells = None, b""


def wall_uniforms(grid) -> dict:
    """The walk's uniforms: the grid's size (0: none), its sway and texture unit."""
    size = np.array([grid.columns, grid.rows] if grid is not None else [0, 0], dtype=np.int32)
    return {
        "u_wall_cells": WALL_UNIT,
        "u_wall_size": size,
        "u_wall_sway": float(grid.wobble) if grid is not None else 0.0,
    }
