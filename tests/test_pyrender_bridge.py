"""The pyrender internals dodgeshade relies on (all used in dodgeshade/render/pyrender_bridge.py).
If one of these fails after a pyrender upgrade, the bridge must be updated before anything else."""

import subprocess
import sys

import gl_helpers as g
import numpy as np
import pytest

from dodgeshade.render import pyrender_bridge as bridge


def test_pyrender_is_the_pinned_version():
    assert bridge.pyrender_version() == bridge.PYRENDER_VERSION


@pytest.fixture(scope="module")
def context():
    ctx = bridge.create_context("osmesa", 16, 16)
    yield ctx
    ctx.delete_context()


def attribute(loc, name):
    from OpenGL import GL

    return int(np.asarray(GL.glGetVertexAttribiv(loc, name)).ravel()[0])


def test_primitive_vertex_layout_is_the_one_our_shaders_declare(context):
    from OpenGL import GL

    part = g.quad().parts[0]
    mesh = bridge.upload_submesh(part, capacity=3)
    try:
        GL.glBindVertexArray(mesh.vao)
        expected = {
            bridge.POSITION_LOC: 3,
            bridge.NORMAL_LOC: 3,
            bridge.TANGENT_LOC: 4,
            bridge.UV_LOC: 2,
            **{bridge.INSTANCE_MATRIX_LOC + i: 4 for i in range(4)},
            bridge.INSTANCE_EXTRA_LOC: 3,
            bridge.INSTANCE_EXTRA_LOC + 3: 4,
            bridge.INSTANCE_EXTRA_LOC + 5: 4,
        }
        for loc, size in expected.items():
            assert attribute(loc, GL.GL_VERTEX_ATTRIB_ARRAY_ENABLED) == 1, loc
            assert attribute(loc, GL.GL_VERTEX_ATTRIB_ARRAY_SIZE) == size, loc
        for loc in range(bridge.INSTANCE_MATRIX_LOC, bridge.INSTANCE_MATRIX_LOC + 4):
            assert attribute(loc, GL.GL_VERTEX_ATTRIB_ARRAY_DIVISOR) == 1
            assert attribute(loc, GL.GL_VERTEX_ATTRIB_ARRAY_BUFFER_BINDING) == mesh.model_buffer
        for loc in range(bridge.POSITION_LOC, bridge.UV_LOC + 1):
            assert attribute(loc, GL.GL_VERTEX_ATTRIB_ARRAY_DIVISOR) == 0
        assert GL.glGetIntegerv(GL.GL_ELEMENT_ARRAY_BUFFER_BINDING) != 0
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, mesh.model_buffer)
        assert GL.glGetBufferParameteriv(GL.GL_ARRAY_BUFFER, GL.GL_BUFFER_SIZE) == 3 * 64  # room for 3 matrices
        assert mesh.index_count == 6
    finally:
        GL.glBindVertexArray(0)
        bridge.delete_mesh(mesh)


def test_egl_platform_attributes_the_bridge_overrides():
    # In a child process: importing pyrender's EGL module switches PyOpenGL's platform to EGL.
    code = (
        "from dodgeshade.render.platform import select_platform; select_platform('egl'); "
        "from pyrender.platforms import egl; p = egl.EGLPlatform(8, 8, device=egl.EGLDevice(None)); "
        "assert hasattr(p, '_egl_display') and hasattr(p, '_egl_context'); "
        "from dodgeshade.render import pyrender_bridge as b; c = b.create_context('egl', 8, 8); c2 = "
        "b.create_context('egl', 8, 8); "
        "c.delete_context(); c2.make_current(); print('ok')"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "ok", done.stderr
