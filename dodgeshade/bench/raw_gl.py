"""The raw-GL lower bound: the same geometry, the same shaders and the same per-instance
data as dodgeshade's renderer, drawn with the fewest calls there can be, straight against
PyOpenGL: each mesh's sub-meshes in one vertex and index buffer, one instanced draw per
mesh and method, one instance-buffer upload per draw, uniform locations looked up once,
one framebuffer, one readback into a reused buffer. "The limit" the renderer is held to."""

from __future__ import annotations

import ctypes

import numpy as np

from dodgeshade.frame.description import Frame
from dodgeshade.render import pyrender_bridge as bridge
from dodgeshade.render.gl_renderer import instance_data
from dodgeshade.render.programs import build_program
from dodgeshade.render.textures import upload_texture

FLOATS_PER_VERTEX = 12  # position 3, normal 3, tangent 4, uv 2
FLOATS_PER_INSTANCE = 16 + bridge.INSTANCE_EXTRA_FLOATS


class _Mesh:
    def __init__(self, data, capacity: int):
        from OpenGL import GL

        vertices, indices, base = [], [], 0
        for p in data.parts:
            vertices.append(np.hstack([p.positions, p.normals, p.tangents, p.uvs]))
            indices.append(p.indices + base)
            base += len(p.positions)
        vertex_data = np.ascontiguousarray(np.vstack(vertices), dtype=np.float32)
        index_data = np.ascontiguousarray(np.vstack(indices), dtype=np.uint32)
        self.count = index_data.size
        self.vao = GL.glGenVertexArrays(1)
        GL.glBindVertexArray(self.vao)
        vbo, ebo, self.instances = GL.glGenBuffers(3)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, vertex_data.nbytes, vertex_data, GL.GL_STATIC_DRAW)
        offset = 0
        for loc, size in ((0, 3), (1, 3), (2, 4), (3, 2)):
            GL.glEnableVertexAttribArray(loc)
            GL.glVertexAttribPointer(
                loc, size, GL.GL_FLOAT, GL.GL_FALSE, 4 * FLOATS_PER_VERTEX, ctypes.c_void_p(4 * offset)
            )
            offset += size
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, ebo)
        GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, index_data.nbytes, index_data, GL.GL_STATIC_DRAW)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.instances)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, 4 * FLOATS_PER_INSTANCE * capacity, None, GL.GL_DYNAMIC_DRAW)
        layout = [(4, 0), (4, 4), (4, 8), (4, 12), (3, 16), (3, 19), (3, 22), (4, 25), (4, 29), (4, 33)]
        for i, (size, offset) in enumerate(layout):
            loc = bridge.INSTANCE_MATRIX_LOC + i
            GL.glEnableVertexAttribArray(loc)
            GL.glVertexAttribPointer(
                loc, size, GL.GL_FLOAT, GL.GL_FALSE, 4 * FLOATS_PER_INSTANCE, ctypes.c_void_p(4 * offset)
            )
            GL.glVertexAttribDivisor(loc, 1)
        GL.glBindVertexArray(0)
        self.staging = np.empty((capacity, FLOATS_PER_INSTANCE), dtype=np.float32)


class RawGLRenderer:
    def __init__(self, resources, width: int, height: int, *, samples: int, platform: str, methods, capacities):
        from OpenGL import GL

        self.width, self.height, self.samples = width, height, samples
        self.context = bridge.create_context(platform, width, height)
        self.programs = {m: build_program(m) for m in methods}
        self.locations = {m: p.locations for m, p in self.programs.items()}
        self.meshes = {}
        for name, data in resources.meshes.items():
            capacity = capacities.get(name, 1)
            self.meshes[name, False] = _Mesh(data, capacity)
            if "flat" in methods:
                self.meshes[name, True] = _Mesh(data.flat(), capacity)
        # The very texels the renderer uploads (our mip chain, at the config's precision).
        self.textures = {
            name: upload_texture(image, resources.texture_filter) for name, image in resources.textures.items()
        }
        self.means = {n: im.reshape(-1, 3).mean(axis=0) / 255.0 for n, im in resources.textures.items()}
        self.fbo, self.resolve_fbo = GL.glGenFramebuffers(2)
        buffers = GL.glGenRenderbuffers(4)
        for fbo, (color, depth), n in ((self.fbo, buffers[:2], samples), (self.resolve_fbo, buffers[2:], 1)):
            for rb, kind in ((color, GL.GL_RGBA8), (depth, GL.GL_DEPTH_COMPONENT24)):
                GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
                GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, n if n > 1 else 0, kind, width, height)
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, color)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, depth)
        self.color = np.empty((height, width, 3), dtype=np.uint8)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glEnable(GL.GL_CULL_FACE)
        if samples > 1:
            GL.glEnable(GL.GL_MULTISAMPLE)

    def render(self, frame: Frame) -> np.ndarray:
        from OpenGL import GL

        self.context.make_current()
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo if self.samples > 1 else self.resolve_fbo)
        GL.glViewport(0, 0, self.width, self.height)
        GL.glClearColor(*frame.background, 1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        rotation, shift = frame.view[:3, :3], frame.view[:3, 3]
        eye_points = np.array([rotation @ p.position + shift for p in frame.points], dtype=np.float32)
        per_frame = {
            "u_projection": np.ascontiguousarray(frame.projection.T, dtype=np.float32),
            "u_ambient": np.asarray(frame.ambient, np.float32),
            "u_dir_direction": (rotation @ np.asarray(frame.directional.direction)).astype(np.float32),
            "u_dir_color": np.asarray(frame.directional.color, np.float32),
            "u_point_position": eye_points,
            "u_point_color": np.array([p.color for p in frame.points], np.float32),
            "u_point_attenuation": np.array([p.attenuation for p in frame.points], np.float32),
        }
        by_method = {}
        for draw in frame.draws:
            by_method.setdefault(draw.method, []).append(draw)
        for method, draws in by_method.items():
            GL.glUseProgram(self.programs[method].handle)
            loc = self.locations[method]
            for name, value in per_frame.items():
                if name not in loc:
                    continue
                if name == "u_projection":
                    GL.glUniformMatrix4fv(loc[name], 1, GL.GL_FALSE, value)
                else:
                    GL.glUniform3fv(loc[name], len(value) // 3 if value.ndim == 1 else len(value), value)
            GL.glUniform1f(loc["u_wobble_phase"], frame.wobble_phase)
            for draw in draws:
                GL.glUniform1f(loc["u_wobble"], draw.wobble)
                if method == "normalmap":
                    for slot, unit, flag in (
                        (draw.normal_map, 0, "u_has_normal_map"),
                        (draw.color_map, 1, "u_has_color_map"),
                    ):
                        if slot:
                            GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
                            GL.glBindTexture(GL.GL_TEXTURE_2D, self.textures[slot])
                        GL.glUniform1i(loc[flag], 1 if slot else 0)
                    GL.glUniform1i(loc["u_normal_map"], 0)
                    GL.glUniform1i(loc["u_color_map"], 1)
                elif method in ("phong", "flat"):
                    mean = self.means[draw.color_map] if draw.color_map else np.ones(3)
                    GL.glUniform3fv(loc["u_color_mean"], 1, mean.astype(np.float32))
                mesh = self.meshes[draw.mesh, method == "flat"]
                matrices, extra, _ = instance_data(frame.view, draw.models, draw.materials)
                n = len(matrices)
                mesh.staging[:n, :16] = matrices.reshape(n, 16)
                mesh.staging[:n, 16:] = extra
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, mesh.instances)
                GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, 4 * FLOATS_PER_INSTANCE * n, mesh.staging)
                GL.glBindVertexArray(mesh.vao)
                GL.glDrawElementsInstanced(GL.GL_TRIANGLES, mesh.count, GL.GL_UNSIGNED_INT, None, n)
        if self.samples > 1:
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.fbo)
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self.resolve_fbo)
            GL.glBlitFramebuffer(
                0, 0, self.width, self.height, 0, 0, self.width, self.height, GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST
            )
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.resolve_fbo)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE, self.color)
        return self.color[::-1]
