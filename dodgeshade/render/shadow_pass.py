"""The shadow passes (docs/shadows.md): each frame's depth maps, drawn before the colour pass,
and the uniforms with which the shadowed programs look them up.

The sun's map is a 2D depth texture; the point lights' cube faces are the layers 6 i + f of one
2D array texture (an ordinary 2D map per face, not a GL cube texture). Both hold 32-bit float
depths and are read one texel per tap, at texel centres (nearest) computed in the shader and
clamped to the map, fetched (texelFetch) and compared z <= stored in the shader: no filtering
of the driver's takes part. A map takes both faces of a caster's open parts and only the front
faces of its closed ones (Draw.shadow_front_only: along any line from the light a closed surface
is entered by a front face, so the map is the same), and only the caster instances that can
reach it and what the camera sees; a face the builder left out (None) is neither drawn nor
read. The casters are drawn from meshes of the pass's own (CasterMesh). (One atlas texture for
all 13 maps, tried to spare llvmpipe a flush per map, made the pass slower, not faster.)
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from dodgeshade.frame.description import SHADOW_PROGRAM, Frame, swayed_box
from dodgeshade.frame.meshes import merged
from dodgeshade.frame.shadows import ShadowMap, front_is_ccw, visible_region
from dodgeshade.render.wall_grid import WallGridTexture, wall_uniforms

SUN_UNIT, POINT_UNIT = 2, 3  # texture units (0 and 1 hold the normal and colour maps)
LAYERS = 12  # two point lights, six faces each
MODEL_LOC, MATRIX_BYTES = 4, 64  # the instance matrix's attribute locations (4 - 7, a column each), its size


@dataclass
class ShadowStats:
    maps: int = 0  # maps drawn this frame
    calls: int = 0
    triangles: int = 0
    culled: int = 0  # caster instances left out of a map: they cannot reach it, or what is in view


def _depth_texture(target, size: int, layers: int = 0) -> int:
    from OpenGL import GL

    texture = GL.glGenTextures(1)
    GL.glBindTexture(target, texture)
    if layers:
        GL.glTexImage3D(
            target, 0, GL.GL_DEPTH_COMPONENT32F, size, size, layers, 0, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT, None
        )
    else:
        GL.glTexImage2D(target, 0, GL.GL_DEPTH_COMPONENT32F, size, size, 0, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT, None)
    for name in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
        GL.glTexParameteri(target, name, GL.GL_NEAREST)
    for name in (GL.GL_TEXTURE_WRAP_S, GL.GL_TEXTURE_WRAP_T):
        GL.glTexParameteri(target, name, GL.GL_CLAMP_TO_EDGE)
    GL.glTexParameteri(target, GL.GL_TEXTURE_COMPARE_MODE, GL.GL_NONE)  # the shader fetches and compares
    GL.glTexParameteri(target, GL.GL_TEXTURE_MAX_LEVEL, 0)
    return texture


def _depth_framebuffer(texture: int, layer: int | None) -> int:
    from OpenGL import GL

    fbo = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
    if layer is None:
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_TEXTURE_2D, texture, 0)
    else:
        GL.glFramebufferTextureLayer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, texture, 0, layer)
    GL.glDrawBuffer(GL.GL_NONE)
    GL.glReadBuffer(GL.GL_NONE)
    status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
    if status != GL.GL_FRAMEBUFFER_COMPLETE:
        raise RuntimeError(f"the shadow map's framebuffer is incomplete (status 0x{int(status):x})")
    return fbo


def clip_matrix(m: ShadowMap) -> np.ndarray:
    """World -> the map's clip space, float64."""
    return m.projection @ m.view


def in_frustum(clip: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Per box (corners (n, 8, 4), world): false where the box lies wholly beyond one plane of the
    clip volume of `clip` (a separating plane, so conservative: a box it keeps may still miss).
    With clip (m, 4, 4), every map at once: (m, n)."""
    c = corners @ np.swapaxes(clip, -1, -2)[..., None, :, :]
    x, y, z, w = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
    outside = ((x > w).all(-1) | (x < -w).all(-1)) | ((y > w).all(-1) | (y < -w).all(-1))
    outside |= (z > w).all(-1) | (z < -w).all(-1)
    return ~outside


def reaches_view(m: ShadowMap, region: np.ndarray, light: np.ndarray | None, corners: np.ndarray) -> np.ndarray:
    """Per box (corners (n, 8, 4), world): can it shadow a point of the region's hull? For a point
    light, only from inside the box around the region and the light (every segment from a point in
    view to the light lies in it); for the sun, only from no farther from the sun than the region's
    farthest point. Conservative, as in_frustum."""
    points = corners[..., :3]
    if light is None:
        towards = m.view[2, :3]  # the sun's view looks down -z: larger z is nearer the sun
        return (points @ towards).max(axis=-1) >= float((region @ towards).min()) - 1e-6
    lo = np.minimum(region.min(axis=0), light) - 1e-6
    hi = np.maximum(region.max(axis=0), light) + 1e-6
    return (points.max(axis=-2) >= lo).all(axis=-1) & (points.min(axis=-2) <= hi).all(axis=-1)


def caster_corners(bounds, wobble: float, models: np.ndarray) -> np.ndarray:
    """(n, 8, 4): the world corners of each instance's box: the mesh's box `bounds` (lo, hi, object
    space) widened by the party sway's reach (swayed_box: the shader sways every vertex, and a
    caster culled by its box at rest would drop a shadow its swayed vertices cast), placed by each
    model matrix of `models` (n, 4, 4)."""
    lo, hi = swayed_box(*(np.array(v) for v in bounds), wobble)
    local = np.array([[(lo, hi)[k & 1][0], (lo, hi)[k >> 1 & 1][1], (lo, hi)[k >> 2 & 1][2], 1.0] for k in range(8)])
    return np.einsum("nij,kj->nki", models, local)


@dataclass
class CasterMesh:
    """A caster's parts that share a face rule, merged, with the pass's own instance buffer:
    one draw per map, and no wait for the colour pass's use of the other buffers."""

    gpu: object  # pyrender_bridge.GpuMesh
    front_only: bool
    triangles: int
    at: int = -1  # the instance (row of its buffer) its matrices' attributes start at now


class ShadowPass:
    """The depth textures and framebuffers of one renderer, made at the first shadowed frame
    (and again only if a frame asks for another map size), and the casters' merged meshes, made
    at the first frame that draws each."""

    def __init__(self, programs, meshes: dict, capacities: dict[str, int], cull_instances: bool = True):
        self.program = programs.programs[SHADOW_PROGRAM]
        self.meshes, self.capacities = meshes, capacities  # MeshData by name; instances per colour draw
        self.bounds = {name: mesh.bounds() for name, mesh in meshes.items()}
        self.casters: dict[tuple, list[CasterMesh]] = {}  # (mesh, front-only flag per part) -> merged groups
        self.cull_instances = cull_instances  # off (a test): every map takes every caster instance
        self.size = (0, 0)  # the sun's map, a cube face
        self.sun_texture = self.point_texture = None
        self.sun_fbo, self.point_fbos = None, []
        self.walls = WallGridTexture()  # the walls' cells, for the lookups' walk (render.wall_grid)

    def _allocate(self, size: tuple[int, int]) -> None:
        from OpenGL import GL

        self._delete_maps()
        self.sun_texture = _depth_texture(GL.GL_TEXTURE_2D, size[0])
        self.point_texture = _depth_texture(GL.GL_TEXTURE_2D_ARRAY, size[1], LAYERS)
        self.sun_fbo = _depth_framebuffer(self.sun_texture, None)
        self.point_fbos = [_depth_framebuffer(self.point_texture, layer) for layer in range(LAYERS)]
        self.size = size

    def _caster_meshes(self, draw) -> list[CasterMesh]:
        """The draw's parts merged by face rule (a group per rule in use), uploaded once, with room
        for every map's instances (each map's set at its own rows: no rewrite between maps)."""
        from dodgeshade.render import pyrender_bridge as bridge

        parts = self.meshes[draw.mesh].parts
        flags = tuple(draw.front_only(k) for k in range(len(parts)))
        key = (draw.mesh, flags)
        if key not in self.casters:
            capacity = (LAYERS + 1) * max(self.capacities.get(draw.mesh, 1), draw.instances)
            groups = []
            for front_only in (True, False):
                chosen = [p for p, f in zip(parts, flags) if f == front_only]
                if chosen:
                    gpu = bridge.upload_submesh(merged(draw.mesh, chosen), capacity)
                    groups.append(CasterMesh(gpu, front_only, sum(p.triangle_count for p in chosen)))
            self.casters[key] = groups
        return self.casters[key]

    def _corners(self, draw) -> np.ndarray:
        return caster_corners(self.bounds[draw.mesh], draw.wobble, draw.models)

    def _reach(self, frame: Frame, boxes: list[np.ndarray]) -> np.ndarray:
        """The vertices (m, 3) of the part of the arena in view, as the frame builder fits the maps
        to it: the camera's frustum clipped to the box around every lit draw."""
        points = np.concatenate([b.reshape(-1, 4)[:, :3] for b in boxes])
        lo, hi = points.min(axis=0), points.max(axis=0)
        box = (tuple(float(v) for v in lo), tuple(float(v) for v in hi))
        return np.array(visible_region(frame.view, frame.projection, box)).reshape(-1, 3)

    def render(self, frame: Frame) -> ShadowStats:
        """Draw this frame's maps (the colour pass's framebuffer and culling are restored by the
        caller), in stages: the maps to draw, the caster instances each keeps, those instances
        placed in the casters' buffers, the maps drawn."""
        stats = ShadowStats()
        maps = self._maps(frame)
        if not maps:
            return stats
        lit = [d for d in frame.draws if d.method != "unlit" or d.casts_shadow]
        corners = {id(d): self._corners(d) for d in lit}
        if frame.shadows.region is not None:
            region = np.array(frame.shadows.region, dtype=np.float64).reshape(-1, 3)
        else:
            region = self._reach(frame, list(corners.values()))
        if len(region) == 0:
            return stats  # nothing in view: no lookup reads a map
        casters = [
            (d, np.ascontiguousarray(d.models.transpose(0, 2, 1), dtype=np.float32), corners[id(d)])
            for d in lit
            if frame.shadows.in_maps(d)
        ]
        clips = np.stack([clip_matrix(m) for _, m, _ in maps])
        kept = self._kept(maps, clips, region, casters)
        rows = self._place(casters, kept, stats)
        self._draw_maps(frame, maps, clips, casters, rows, stats)
        return stats

    def _maps(self, frame: Frame) -> list[tuple[int, ShadowMap, np.ndarray | None]]:
        """(framebuffer, map, light position or None for the sun) of every map this frame draws,
        the depth textures (re)allocated at the frame's sizes."""
        shadows = frame.shadows
        maps = [(None, shadows.directional, None)] if shadows.directional is not None else []  # (layer, map, light)
        for i, faces in enumerate(shadows.points):
            light = np.array(frame.points[i].position)
            maps += [(6 * i + f, face, light) for f, face in enumerate(faces or ()) if face is not None]
        if not maps:
            return []
        size = (shadows.settings.map_size, shadows.settings.face_size)
        if size != self.size:
            self._allocate(size)
        return [(self.sun_fbo if layer is None else self.point_fbos[layer], m, light) for layer, m, light in maps]

    def _kept(self, maps, clips: np.ndarray, region: np.ndarray, casters) -> np.ndarray:
        """(maps, instances): which caster instances each map takes, those that can shadow what
        is in view from its light and lie in its frustum."""
        # Every caster instance's box at once: one test per map, one reach per light (not per map
        # and caster: numpy's per-call cost was a fifth of the pass).
        boxes = np.concatenate([c for _, _, c in casters]) if casters else np.zeros((0, 8, 4))  # none: maps cleared
        reach = {}  # light key -> per instance: can it shadow what is in view from that light?
        rows = []
        for _, m, light in maps:
            key = None if light is None else tuple(light)
            if key not in reach:
                reach[key] = reaches_view(m, region, light, boxes)
            rows.append(reach[key])
        kept = in_frustum(clips, boxes) & np.stack(rows)  # and every map's frustum test in one product
        return kept if self.cull_instances else np.ones_like(kept)

    def _place(self, casters, kept_all: np.ndarray, stats: ShadowStats) -> list[list[tuple[int, int] | None]]:
        """Each caster's instances for every map, at rows of its buffers, written before the first
        draw; returns per caster, per map, (first row, count) or None."""
        from OpenGL import GL

        starts = np.cumsum([0] + [len(c) for _, _, c in casters])
        rows = []
        for index, (draw, matrices, corners) in enumerate(casters):
            at, blocks, placed = 0, [], {}
            per_map = []
            for kept in kept_all:
                chosen = np.flatnonzero(kept[starts[index] : starts[index + 1]])
                stats.culled += len(corners) - len(chosen)
                keep = tuple(chosen.tolist())
                if not keep:
                    per_map.append(None)
                    continue
                if keep not in placed:
                    placed[keep] = at
                    blocks.append(matrices[chosen])
                    at += len(keep)
                per_map.append((placed[keep], len(keep)))
            rows.append(per_map)
            if blocks:
                data = np.ascontiguousarray(np.concatenate(blocks))
                for mesh in self._caster_meshes(draw):
                    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, mesh.gpu.model_buffer)
                    GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, data.nbytes, data)
        return rows

    def _draw_maps(self, frame: Frame, maps, clips: np.ndarray, casters, rows, stats: ShadowStats) -> None:
        """Each map cleared and drawn: its casters' instances from their rows, the face rule of
        each merged part (front faces only, or both)."""
        from OpenGL import GL

        GL.glUseProgram(self.program.handle)
        GL.glCullFace(GL.GL_BACK)
        culling = None  # GL_CULL_FACE as last set here
        if "u_wobble_phase" in self.program.locations:
            self.program.set("u_wobble_phase", float(frame.wobble_phase))
        wobble = None
        for k, ((fbo, m, _), clip) in enumerate(zip(maps, clips)):
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
            GL.glViewport(0, 0, m.size, m.size)
            GL.glClear(GL.GL_DEPTH_BUFFER_BIT)
            self.program.set("u_light_matrix", clip)
            GL.glFrontFace(GL.GL_CCW if front_is_ccw(m) else GL.GL_CW)
            stats.maps += 1
            for index, (draw, _, _) in enumerate(casters):
                if rows[index][k] is None:
                    continue
                first, count = rows[index][k]
                if "u_wobble" in self.program.locations and draw.wobble != wobble:
                    wobble = draw.wobble
                    self.program.set("u_wobble", float(wobble))
                for mesh in self._caster_meshes(draw):
                    if mesh.front_only != culling:
                        (GL.glEnable if mesh.front_only else GL.glDisable)(GL.GL_CULL_FACE)
                        culling = mesh.front_only
                    GL.glBindVertexArray(mesh.gpu.vao)
                    if mesh.at != first:  # the matrices' attributes (locations 4 - 7) start at that row
                        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, mesh.gpu.model_buffer)
                        for column in range(4):
                            offset = ctypes.c_void_p(MATRIX_BYTES * first + 16 * column)
                            GL.glVertexAttribPointer(
                                MODEL_LOC + column, 4, GL.GL_FLOAT, GL.GL_FALSE, MATRIX_BYTES, offset
                            )
                        mesh.at = first
                    GL.glDrawElementsInstanced(GL.GL_TRIANGLES, mesh.gpu.index_count, GL.GL_UNSIGNED_INT, None, count)
                    stats.calls += 1
                    stats.triangles += mesh.triangles * count
        GL.glBindVertexArray(0)
        GL.glEnable(GL.GL_CULL_FACE)
        GL.glFrontFace(GL.GL_CCW)

    def uniforms(self, frame: Frame) -> dict:
        """The shadowed programs' per-frame uniforms: each map's eye -> clip matrix (float64 here),
        which faces exist and their windows, the texel sizes, the filter and the bias; and the
        walls' grid (render.wall_grid) with the world positions its walk starts from."""
        shadows = frame.shadows
        settings = shadows.settings
        eye_to_world = np.linalg.inv(frame.view)
        sun = shadows.directional
        depth = np.zeros((2, 2))
        faces = np.zeros(2, dtype=np.int32)
        window = np.full((12, 4), 0.5)  # uv = xy / m * (x, z) + (y, w): the whole face, 0.5 and 0.5
        texel = np.zeros(2)  # per light, its coarsest face's (the bias does not depend on the face picked)
        for i, light in enumerate(shadows.points[:2]):
            for f, face in enumerate(light or ()):
                if face is not None:
                    p = face.projection
                    depth[i] = p[2, 2], p[2, 3]
                    faces[i] |= 1 << f
                    window[6 * i + f] = 0.5 * p[0, 0], 0.5 - 0.5 * p[0, 2], 0.5 * p[1, 1], 0.5 - 0.5 * p[1, 2]
                    texel[i] = max(texel[i], face.texel_world)
        sun_matrix = clip_matrix(sun) @ eye_to_world if sun is not None else np.eye(4)
        towards = frame.view[:3, :3] @ np.asarray(frame.directional.direction)  # eye space
        return {
            "u_sun_matrix": sun_matrix,
            "u_sun_step": sun_matrix[:3, :3] @ towards,
            "u_sun_texel": float(sun.texel_world) if sun is not None else 0.0,
            "u_sun_map": SUN_UNIT,
            "u_point_depth": depth,
            "u_point_faces": faces,
            "u_point_window": window,
            "u_point_texel": texel,
            "u_point_maps": POINT_UNIT,
            "u_eye_to_world": eye_to_world[:3, :3],
            "u_eye_world": eye_to_world[:3, 3],
            "u_sun_world": np.asarray(frame.directional.direction, dtype=np.float64),
            "u_point_world": np.array([p.position for p in frame.points[:2]], dtype=np.float64).reshape(-1, 3),
            "u_sun_size": int(settings.map_size),
            "u_point_size": int(settings.face_size),
            "u_bias_constant": float(settings.bias_constant),
            "u_bias_slope": float(settings.bias_slope),
            **wall_uniforms(shadows.walls),
        }

    def bind_maps(self, frame: Frame) -> None:
        from OpenGL import GL

        self.walls.bind(frame.shadows.walls)
        if self.sun_texture is None:  # no map drawn yet: the lookups see no map (every texel lit)
            self._allocate((1, 1))
        GL.glActiveTexture(GL.GL_TEXTURE0 + SUN_UNIT)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.sun_texture)
        GL.glActiveTexture(GL.GL_TEXTURE0 + POINT_UNIT)
        GL.glBindTexture(GL.GL_TEXTURE_2D_ARRAY, self.point_texture)
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def _delete_maps(self) -> None:
        from OpenGL import GL

        for fbo in [self.sun_fbo, *self.point_fbos]:
            if fbo is not None:
                GL.glDeleteFramebuffers(1, [fbo])
        for texture in (self.sun_texture, self.point_texture):
            if texture is not None:
                GL.glDeleteTextures([texture])
        self.sun_texture = self.point_texture = self.sun_fbo = None
        self.point_fbos = []
        self.size = (0, 0)

    def delete(self) -> None:
        from dodgeshade.render import pyrender_bridge as bridge

        self._delete_maps()
        self.walls.delete()
        for groups in self.casters.values():
            for mesh in groups:
                bridge.delete_mesh(mesh.gpu)
        self.casters.clear()
