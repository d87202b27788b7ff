"""The shadow passes (docs/shadows.md): each frame's depth maps, drawn before the colour pass,
and the uniforms with which the shadowed programs look them up.

The sun's map is a 2D depth texture; the point lights' cube faces are the layers 6 i + f of one
2D array texture (an ordinary 2D map per face, not a GL cube texture). Both hold 32-bit float
depths and are read one texel per tap, at texel centres (nearest) computed in the shader and
clamped to the map, fetched (texelFetch) and compared z <= stored in the shader: no filtering of the driver's takes
part. A map is drawn with culling off (both faces cast), and only with the caster instances
that can reach it and what the camera sees; a face the builder left out (None) is neither
drawn nor read. (One atlas texture for all 13 maps, tried to spare llvmpipe a flush per map,
made the pass slower, not faster.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dodgeshade.frame.description import SHADOW_PROGRAM, Frame
from dodgeshade.frame.shadows import ShadowMap, visible_region

SUN_UNIT, POINT_UNIT = 2, 3  # texture units (0 and 1 hold the normal and colour maps)
LAYERS = 12  # two point lights, six faces each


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


class ShadowPass:
    """The depth textures and framebuffers of one renderer, made at the first shadowed frame
    (and again only if a frame asks for another map size)."""

    def __init__(self, programs, meshes: dict, triangles: dict[str, int], bounds: dict):
        self.program = programs.programs[SHADOW_PROGRAM]
        self.meshes, self.triangles, self.bounds = meshes, triangles, bounds
        self.size = (0, 0)  # the sun's map, a cube face
        self.sun_texture = self.point_texture = None
        self.sun_fbo, self.point_fbos = None, []

    def _allocate(self, size: tuple[int, int]) -> None:
        from OpenGL import GL

        self.delete()
        self.sun_texture = _depth_texture(GL.GL_TEXTURE_2D, size[0])
        self.point_texture = _depth_texture(GL.GL_TEXTURE_2D_ARRAY, size[1], LAYERS)
        self.sun_fbo = _depth_framebuffer(self.sun_texture, None)
        self.point_fbos = [_depth_framebuffer(self.point_texture, layer) for layer in range(LAYERS)]
        self.size = size

    def _corners(self, draw) -> np.ndarray:
        """(n, 8, 4): the world corners of each instance's box (the mesh's box, the wobble's reach added)."""
        lo, hi = (np.array(v) for v in self.bounds[draw.mesh])
        if draw.wobble > 0.0:  # the wobble sways a vertex by up to amplitude * its height in x and z
            sway = draw.wobble * max(abs(lo[1]), abs(hi[1]))
            lo, hi = lo - [sway, 0.0, sway], hi + [sway, 0.0, sway]
        local = np.array(
            [[(lo, hi)[k & 1][0], (lo, hi)[k >> 1 & 1][1], (lo, hi)[k >> 2 & 1][2], 1.0] for k in range(8)]
        )
        return np.einsum("nij,kj->nki", draw.models, local)

    def _reach(self, frame: Frame, boxes: list[np.ndarray]) -> np.ndarray:
        """The vertices (m, 3) of the part of the arena in view, as the frame builder fits the maps
        to it: the camera's frustum clipped to the box around every lit draw."""
        points = np.concatenate([b.reshape(-1, 4)[:, :3] for b in boxes])
        lo, hi = points.min(axis=0), points.max(axis=0)
        box = (tuple(float(v) for v in lo), tuple(float(v) for v in hi))
        return np.array(visible_region(frame.view, frame.projection, box)).reshape(-1, 3)

    def render(self, frame: Frame) -> ShadowStats:
        """Draw this frame's maps (the colour pass's framebuffer and culling are restored by the caller)."""
        from OpenGL import GL

        shadows = frame.shadows
        stats = ShadowStats()
        maps = [(None, shadows.directional, None)] if shadows.directional is not None else []  # (layer, map, light)
        for i, faces in enumerate(shadows.points):
            light = np.array(frame.points[i].position)
            maps += [(6 * i + f, face, light) for f, face in enumerate(faces or ()) if face is not None]
        if not maps:
            return stats
        size = (shadows.settings.map_size, shadows.settings.face_size)
        if size != self.size:
            self._allocate(size)
        maps = [(self.sun_fbo if layer is None else self.point_fbos[layer], m, light) for layer, m, light in maps]
        lit = [d for d in frame.draws if d.method != "unlit" or d.casts_shadow]
        corners = {id(d): self._corners(d) for d in lit}
        region = self._reach(frame, list(corners.values()))
        if len(region) == 0:
            return stats  # nothing in view: no lookup reads a map
        casters = [
            (d, np.ascontiguousarray(d.models.transpose(0, 2, 1), dtype=np.float32), corners[id(d)])
            for d in lit
            if d.casts_shadow
        ]
        # Every caster instance's box at once: one test per map, one reach per light (not per map
        # and caster: numpy's per-call cost was a fifth of the pass).
        boxes = np.concatenate([c for _, _, c in casters])
        starts = np.cumsum([0] + [len(c) for _, _, c in casters])
        # and every map's frustum test in one product (per map, numpy's per-call cost added up)
        clips = np.stack([clip_matrix(m) for _, m, _ in maps])
        reach = {}  # light key -> per instance: can it shadow what is in view from that light?
        rows = []
        for _, m, light in maps:
            key = None if light is None else tuple(light)
            if key not in reach:
                reach[key] = reaches_view(m, region, light, boxes)
            rows.append(reach[key])
        kept_all = in_frustum(clips, boxes) & np.stack(rows)
        GL.glUseProgram(self.program.handle)
        GL.glDisable(GL.GL_CULL_FACE)
        if "u_wobble_phase" in self.program.locations:
            self.program.set("u_wobble_phase", float(frame.wobble_phase))
        uploaded = {}  # draw index -> the instances its buffer holds now
        wobble = None
        for (fbo, m, _), clip, kept in zip(maps, clips, kept_all):
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
            GL.glViewport(0, 0, m.size, m.size)
            GL.glClear(GL.GL_DEPTH_BUFFER_BIT)
            self.program.set("u_light_matrix", clip)
            stats.maps += 1
            for index, (draw, matrices, corners) in enumerate(casters):
                # Object -> world into the caster's instance buffer (the colour pass writes its own
                # object -> eye there afterwards), only the instances whose box reaches the map.
                chosen = np.flatnonzero(kept[starts[index] : starts[index + 1]])
                stats.culled += len(corners) - len(chosen)
                if not len(chosen):
                    continue
                keep = tuple(chosen.tolist())
                if uploaded.get(index) != keep:
                    data = matrices if len(keep) == len(matrices) else np.ascontiguousarray(matrices[chosen])
                    for gpu in self.meshes[draw.mesh, False]:
                        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, gpu.model_buffer)
                        GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, data.nbytes, data)
                    uploaded[index] = keep
                if "u_wobble" in self.program.locations and draw.wobble != wobble:
                    wobble = draw.wobble
                    self.program.set("u_wobble", float(wobble))
                for gpu in self.meshes[draw.mesh, False]:
                    GL.glBindVertexArray(gpu.vao)
                    GL.glDrawElementsInstanced(GL.GL_TRIANGLES, gpu.index_count, GL.GL_UNSIGNED_INT, None, len(keep))
                    stats.calls += 1
                stats.triangles += self.triangles[draw.mesh] * len(keep)
        GL.glBindVertexArray(0)
        GL.glEnable(GL.GL_CULL_FACE)
        return stats

    def uniforms(self, frame: Frame) -> dict:
        """The shadowed programs' per-frame uniforms: each map's eye -> clip matrix (float64 here),
        which faces exist, the texel sizes, the filter and the bias."""
        shadows = frame.shadows
        settings = shadows.settings
        eye_to_world = np.linalg.inv(frame.view)
        sun = shadows.directional
        depth = np.zeros((2, 2))
        faces = np.zeros(2, dtype=np.int32)
        for i, light in enumerate(shadows.points[:2]):
            for f, face in enumerate(light or ()):
                if face is not None:
                    depth[i] = face.projection[2, 2], face.projection[2, 3]
                    faces[i] |= 1 << f
        texel = next((face.texel_world for light in shadows.points for face in (light or ()) if face is not None), 0.0)
        sun_matrix = clip_matrix(sun) @ eye_to_world if sun is not None else np.eye(4)
        towards = frame.view[:3, :3] @ np.asarray(frame.directional.direction)  # eye space
        return {
            "u_sun_matrix": sun_matrix,
            "u_sun_step": sun_matrix[:3, :3] @ towards,
            "u_sun_texel": float(sun.texel_world) if sun is not None else 0.0,
            "u_sun_map": SUN_UNIT,
            "u_point_depth": depth,
            "u_point_faces": faces,
            "u_point_texel": float(texel),
            "u_point_maps": POINT_UNIT,
            "u_eye_to_world": eye_to_world[:3, :3],
            "u_sun_size": int(settings.map_size),
            "u_point_size": int(settings.face_size),
            "u_bias_constant": float(settings.bias_constant),
            "u_bias_slope": float(settings.bias_slope),
        }

    def bind_maps(self) -> None:
        from OpenGL import GL

        if self.sun_texture is None:  # no map drawn yet: the lookups see no map (every texel lit)
            self._allocate((1, 1))
        GL.glActiveTexture(GL.GL_TEXTURE0 + SUN_UNIT)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.sun_texture)
        GL.glActiveTexture(GL.GL_TEXTURE0 + POINT_UNIT)
        GL.glBindTexture(GL.GL_TEXTURE_2D_ARRAY, self.point_texture)
        GL.glActiveTexture(GL.GL_TEXTURE0)

    def delete(self) -> None:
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
