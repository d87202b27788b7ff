"""The one module that touches pyrender's private API.

dodgeshade takes from pyrender what it does well: starting an OSMesa or EGL context, and
uploading meshes (VAO, vertex and instance buffers, GL_STATIC_DRAW) once. It owns the rest
(programs, uniforms, draw order, textures with their mip chains (dodgeshade.render.textures),
framebuffer, readback).
pyrender-maintained is pinned (pyproject.toml); tests/test_pyrender_bridge.py checks every
internal relied on here, so a changed pyrender fails loudly instead of drawing garbage.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

PYRENDER_VERSION = "1.0.1"

# The vertex layout pyrender gives a primitive with normals, tangents and one UV set: the
# attributes in this order, then its per-instance model matrix (4 vec4 columns, divisor 1).
POSITION_LOC, NORMAL_LOC, TANGENT_LOC, UV_LOC, INSTANCE_MATRIX_LOC = 0, 1, 2, 3, 4
# Our own per-instance buffer follows: normal matrix (3 vec3), then 3 vec4 of material.
INSTANCE_EXTRA_LOC = 8
INSTANCE_EXTRA_FLOATS = 9 + 12
_VERTEX_BUFFER, _MODEL_BUFFER, _INDEX_BUFFER = 0, 1, 2  # order of Primitive._buffers


def pyrender_version() -> str:
    import pyrender

    return pyrender.__version__


def check_version() -> None:
    version = pyrender_version()
    if version != PYRENDER_VERSION:
        raise RuntimeError(
            f"dodgeshade relies on pyrender {PYRENDER_VERSION}'s internals but pyrender {version} is installed; "
            f"install pyrender-maintained=={PYRENDER_VERSION}"
        )


def create_context(platform: str, width: int, height: int):
    """Start a GL context on `platform` ("osmesa" or "egl") and make it current."""
    check_version()
    if platform == "osmesa":
        from pyrender.platforms.osmesa import OSMesaPlatform

        context = OSMesaPlatform(width, height)
    else:
        from pyrender.platforms import egl

        class _SharedDisplayEGL(egl.EGLPlatform):
            # pyrender's delete_context calls eglTerminate on the display every EGL context in
            # the process shares, breaking the others; destroy only our own context.
            def delete_context(self):
                from OpenGL.EGL import eglDestroyContext

                if self._egl_display is not None and self._egl_context is not None:
                    eglDestroyContext(self._egl_display, self._egl_context)
                self._egl_context = None

        context = _SharedDisplayEGL(width, height, device=egl.get_default_device())
    context.init_context()
    context.make_current()
    return context


@dataclass
class GpuMesh:
    """One sub-mesh on the GPU with room for `capacity` instances."""

    primitive: object  # pyrender.Primitive
    vao: int
    model_buffer: int
    extra_buffer: int
    index_count: int
    capacity: int


def upload_submesh(part, capacity: int) -> GpuMesh:
    """Upload a sub-mesh once through pyrender, plus our per-instance buffer."""
    import pyrender
    from OpenGL import GL

    primitive = pyrender.Primitive(
        positions=part.positions,
        normals=part.normals,
        tangents=part.tangents,
        texcoord_0=part.uvs,
        indices=part.indices,
        poses=np.tile(np.eye(4), (capacity, 1, 1)),
    )
    primitive._add_to_context()
    vao = primitive._vaid
    model_buffer = primitive._buffers[_MODEL_BUFFER]
    GL.glBindVertexArray(vao)
    extra = GL.glGenBuffers(1)
    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, extra)
    GL.glBufferData(GL.GL_ARRAY_BUFFER, 4 * INSTANCE_EXTRA_FLOATS * capacity, None, GL.GL_DYNAMIC_DRAW)
    stride = 4 * INSTANCE_EXTRA_FLOATS
    layout = [(3, 0), (3, 3), (3, 6), (4, 9), (4, 13), (4, 17)]  # (size, float offset)
    for i, (size, offset) in enumerate(layout):
        loc = INSTANCE_EXTRA_LOC + i
        GL.glEnableVertexAttribArray(loc)
        GL.glVertexAttribPointer(loc, size, GL.GL_FLOAT, GL.GL_FALSE, stride, ctypes.c_void_p(4 * offset))
        GL.glVertexAttribDivisor(loc, 1)
    GL.glBindVertexArray(0)
    primitive._buffers.append(extra)  # so that pyrender's delete frees it too
    return GpuMesh(primitive, vao, model_buffer, extra, int(part.indices.size), capacity)


def delete_mesh(mesh: GpuMesh) -> None:
    mesh.primitive.delete()
