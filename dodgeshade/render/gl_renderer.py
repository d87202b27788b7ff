"""The GL renderer: draws a `Frame` with our programs into our framebuffer.

Per frame it uploads only what changes: per-frame uniforms (projection, lights in eye
space), and for each draw its instances' model-view and normal matrices (computed in
float64 on the CPU) and materials, into buffers allocated once. Draws are sorted by program
and textures; each is one instanced draw call per sub-mesh. The walls and the floor draw only
their chunks in view (dodgeshade.frame.chunks), in that one call.
"""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from dodgeshade.frame.chunks import chunk_order, triangle_permutation
from dodgeshade.frame.curved import face_frame, face_views, instances_of
from dodgeshade.frame.description import (
    CLIPPED,
    CURVED,
    MIRROR,
    SHADOW_PROGRAM,
    Frame,
    draw_order,
    normal_matrix,
    program_feature,
    program_key,
    shadow_kernel,
    split_program_key,
    wall_mode,
    with_feature,
)
from dodgeshade.frame.scene import SceneResources
from dodgeshade.render import pyrender_bridge as bridge
from dodgeshade.render.curved_pass import CubeMaps, CurvedLookup, curved_uniforms
from dodgeshade.render.framebuffer import Framebuffer
from dodgeshade.render.mirror_pass import (
    MIRROR_SCALE,
    MIRROR_STEPS,
    MirrorTarget,
    floor_uniforms,
    mirror_size,
    pass_uniforms,
)
from dodgeshade.render.platform import INSTALL_HINTS, PlatformError
from dodgeshade.render.programs import ProgramCache
from dodgeshade.render.shadow_pass import ShadowPass
from dodgeshade.render.textures import bind_texture, delete_texture, upload_texture

NORMAL_UNIT, COLOR_UNIT = 0, 1


@dataclass
class RenderStats:
    draw_calls: int
    triangles: int
    render_ms: float
    readback_ms: float


@lru_cache(maxsize=256)
def material_block(materials: tuple) -> np.ndarray:
    """The materials of a draw's instances as the instance buffer holds them (k_a, shininess,
    k_d, sign slot, k_s, spare): packed once per distinct tuple, not per frame."""
    block = np.zeros((len(materials), 12))
    for i, m in enumerate(materials):
        block[i, 0:3], block[i, 3] = m.ambient, m.shininess
        block[i, 4:7], block[i, 8:11] = m.diffuse, m.specular
    return block


def instance_data(view: np.ndarray, models: np.ndarray, materials: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-instance GPU data: model-view matrices (column-major float32, 16 per instance),
    our extra floats (normal matrix, materials, orientation sign), and the orientation signs."""
    mv = view @ models  # float64: small eye-space numbers even for far-away world coordinates
    nm = normal_matrix(mv)
    sign = np.where(np.linalg.det(mv[:, :3, :3]) < 0.0, -1.0, 1.0)
    n = len(models)
    extra = np.empty((n, bridge.INSTANCE_EXTRA_FLOATS), dtype=np.float32)
    extra[:, 0:9] = nm.transpose(0, 2, 1).reshape(n, 9)  # columns, as GLSL's mat3 attribute
    extra[:, 9:21] = material_block(materials)
    extra[:, 16] = sign
    matrices = np.ascontiguousarray(mv.transpose(0, 2, 1), dtype=np.float32)
    return matrices, extra, sign


class GLRenderer:
    """Renders frames of one run: one context, one framebuffer and one upload of the assets."""

    def __init__(
        self,
        resources: SceneResources,
        width: int,
        height: int,
        *,
        samples: int,
        platform: str,
        methods: set[str],
        capacities: dict[str, int],
        culling: bool = True,
        nearest_first: bool = False,
        cull_instances: bool = True,
        mirror_scale: float = MIRROR_SCALE,
        mirror_steps: int = MIRROR_STEPS,
        curved_lookup: CurvedLookup | None = None,
    ):
        """`culling`, `nearest_first` (the chunks in view only, nearest first: the bench
        measures both; the reference draws in index order) and `cull_instances` (the shadow
        maps take only the caster instances that can shadow the view; a test turns it off).
        `mirror_scale` (the mirror texture's size over the frame's) and `mirror_steps` (the
        floor's lookup refinements), `curved_lookup` (the chrome and glass's cube maps and their
        lookup, if not the default): the studies of docs/reflections.md vary them.
        Set up in stages: the context, the programs, the meshes, the textures, the shadow
        pass, the fixed GL state."""
        self.width, self.height, self.samples = width, height, samples
        self.platform = platform
        self.culling, self.nearest_first = culling, nearest_first
        self._start_context()
        self.framebuffer = Framebuffer(width, height, samples)
        self.mirror_steps = mirror_steps
        self.curved_lookup = curved_lookup or CurvedLookup()
        self._compile(methods)
        self._upload_meshes(resources, capacities)
        self._upload_textures(resources)
        # Only a run that can shadow has the shadow program, and with it the pass (docs/shadows.md).
        self.shadow_pass = None
        if SHADOW_PROGRAM in methods:
            room = {name: self.meshes[name, False][0].capacity for name in resources.meshes}
            self.shadow_pass = ShadowPass(self.programs, resources.meshes, room, cull_instances)
        self.shadow_stats = None
        # Only a run whose floor reflects has the mirror's programs, and with them its target.
        mirrored = any(key.endswith("/" + MIRROR) for key in methods)
        self.mirror = MirrorTarget(*mirror_size(width, height, mirror_scale)) if mirrored else None
        # Only a run with chrome or glass has the curved programs, and with them cube maps.
        curved = any(program_feature(key) == CURVED for key in methods)
        self.cubes = CubeMaps(resources.meshes, bool(self.curved_lookup.mip)) if curved else None
        self.cube_targets = []
        self._fixed_state()

    def _start_context(self) -> None:
        from OpenGL import GL

        try:
            self.context = bridge.create_context(self.platform, self.width, self.height)
        except Exception as exc:  # each platform fails in its own way (ctypes, EGL, assertions)
            raise PlatformError(
                f"the {self.platform} platform did not start a GL context ({type(exc).__name__}: {exc}); "
                f"{INSTALL_HINTS[self.platform]}."
            ) from None
        self.gl_info = {
            "vendor": GL.glGetString(GL.GL_VENDOR).decode(),
            "renderer": GL.glGetString(GL.GL_RENDERER).decode(),
            "version": GL.glGetString(GL.GL_VERSION).decode(),
        }

    def _compile(self, methods: set[str]) -> None:
        """Every program the run can need, now: none is compiled after the first frame."""
        self.programs = ProgramCache(mirror_steps=self.mirror_steps, curved=self.curved_lookup)
        for method in sorted(methods):
            self.programs.get(method)
        self.methods = set(methods)

    def _upload_meshes(self, resources: SceneResources, capacities: dict[str, int]) -> None:
        """Each mesh (and its flat variant when flat shading can be asked for) once, with
        instance buffers for the most instances a frame draws; a chunked mesh's index buffer has
        room for the whole mesh, then for the chunks in view."""
        from OpenGL import GL

        self.meshes = {}  # (mesh name, flat?) -> list of GpuMesh
        self.triangles = {}
        flat_too = any(split_program_key(m)[0] == "flat" for m in self.methods)
        for name, mesh in resources.meshes.items():
            capacity = capacities.get(name, 1)
            for flat in [False] + ([True] if flat_too else []):
                data = mesh.flat() if flat else mesh
                self.meshes[name, flat] = [bridge.upload_submesh(part, capacity) for part in data.parts]
            self.triangles[name] = mesh.triangle_count
        # chunked single-part meshes: their index buffer holds the whole mesh, then the chunks in view
        self.chunks = {n: m.chunks for n, m in resources.meshes.items() if m.chunks is not None and len(m.parts) == 1}
        # their triangles' indices as uploaded, and what each index buffer holds now
        self.index_data = {
            (name, flat): np.ascontiguousarray(
                (resources.meshes[name].flat() if flat else resources.meshes[name]).parts[0].indices, dtype=np.uint32
            )
            for name, flat in self.meshes
            if name in self.chunks
        }
        self.uploaded: dict[int, bytes] = {}
        for key, indices in self.index_data.items():  # room for the mesh, then for a culled order
            for gpu in self.meshes[key]:
                GL.glBindVertexArray(gpu.vao)
                both = np.concatenate([indices, indices])
                GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, both.nbytes, both, GL.GL_STATIC_DRAW)
        GL.glBindVertexArray(0)

    def _upload_textures(self, resources: SceneResources) -> None:
        self.textures = {
            name: upload_texture(image, resources.texture_filter) for name, image in resources.textures.items()
        }
        self.texture_means = {
            name: image.reshape(-1, 3).mean(axis=0) / 255.0 for name, image in resources.textures.items()
        }

    def _fixed_state(self) -> None:
        from OpenGL import GL

        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glEnable(GL.GL_CULL_FACE)
        GL.glCullFace(GL.GL_BACK)
        GL.glDisable(GL.GL_BLEND)
        if self.samples > 1:
            GL.glEnable(GL.GL_MULTISAMPLE)
        error = GL.glGetError()
        if error != GL.GL_NO_ERROR:
            raise RuntimeError(f"GL error 0x{int(error):x} while setting up the renderer")

    def render(self, frame: Frame, depth: bool = False):
        """Draw `frame`; returns (colour (H, W, 3) uint8 top row first, depth or None, RenderStats).
        In stages: the shadow maps, the frame's uniforms, then each draw (its program chosen, its
        instances uploaded, drawn), then the resolve and the readback."""
        from OpenGL import GL

        frame.validate()  # NaN, infinity or a singular transform is refused, not drawn
        started = time.perf_counter()
        self.context.make_current()  # another renderer in this process may have taken over
        self._shadow_maps(frame)
        calls = triangles = 0
        if frame.curved:
            calls, triangles = self._cube_pass(frame)
        if frame.mirror is not None:
            more_calls, more_triangles = self._mirror_pass(frame)
            calls, triangles = calls + more_calls, triangles + more_triangles
        fb = self.framebuffer
        fb.bind()
        GL.glClearColor(*frame.background, 1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        floor = frame.draws[frame.mirror.floor] if frame.mirror is not None else None
        more_calls, more_triangles = self._draw_all(frame, "", floor)
        calls, triangles = calls + more_calls, triangles + more_triangles
        if self.shadow_stats is not None:
            calls += self.shadow_stats.calls
        fb.resolve(depth)
        drawn = time.perf_counter()
        color = fb.read_color()
        depth_image = fb.read_depth() if depth else None
        done = time.perf_counter()
        return color, depth_image, RenderStats(calls, triangles, (drawn - started) * 1e3, (done - drawn) * 1e3)

    def _draw_all(self, frame: Frame, feature: str, floor=None) -> tuple[int, int]:
        """Every draw of `frame` with the programs of `feature` ("" or CLIPPED), `floor` (the
        reflecting floor) with the mirror's; returns (draw calls, triangles)."""
        from OpenGL import GL

        per_frame = self._frame_uniforms(frame)
        kernel, walls = 0, wall_mode(frame.shadows)
        if frame.shadows is not None:
            kernel = shadow_kernel(frame.shadows.settings)
            per_frame.update(self.shadow_pass.uniforms(frame))
        if feature == CLIPPED:
            per_frame.update(pass_uniforms(frame))
        # By program, then textures; walls before the floor they hide (the depth test then
        # rejects hidden floor fragments before they are shaded).
        calls = triangles = 0
        current = None
        curved = self._curved_draws(frame) if not feature else {}
        for draw in draw_order(frame.draws):
            own = MIRROR if draw is floor else feature
            for part, surface, target in curved.get(id(draw), [(draw, None, None)]):
                current = self._choose(part, frame, (kernel, walls), current, per_frame, CURVED if surface else own)
                if surface is not None:
                    self._curved_uniforms(current, frame, surface, target)
                draw_calls, draw_triangles = self._draw(part, frame, current)
                calls, triangles = calls + draw_calls, triangles + draw_triangles
        GL.glBindVertexArray(0)
        GL.glFrontFace(GL.GL_CCW)
        return calls, triangles

    def _curved_draws(self, frame: Frame) -> dict:
        """For each draw holding curved surfaces (by id): its parts, (sub-draw, surface or None,
        cube target or None), its plain instances first; a surface that vanishes (T = 1, n = 1:
        its colour is exactly what lies behind it) is left out of the frame's pass."""
        out = {}
        for surface, target in zip(frame.curved, self.cube_targets):
            draw = frame.draws[surface.draw]
            if id(draw) not in out:
                curved = {s.instance for s in frame.curved if s.draw == surface.draw}
                plain = [i for i in range(draw.instances) if i not in curved]
                out[id(draw)] = [(instances_of(draw, plain), None, None)] if plain else []
            if not surface.vanishes:
                out[id(draw)].append((instances_of(draw, [surface.instance]), surface, target))
        return out

    def _curved_uniforms(self, program, frame: Frame, surface, target) -> None:
        """A curved draw's cube map bound, and for a glass its mesh's own triangles; its uniforms."""
        target.bind()
        uniforms = curved_uniforms(frame, surface)
        if surface.transparency > 0.0:
            own = self.cubes.triangles(frame.draws[surface.draw].mesh)
            own.bind()
            uniforms["u_inside_count"] = own.count
        for name, value in uniforms.items():
            if (
                name in program.locations
            ):  # (a chrome's program may read no triangles, a build without refinement no depth)
                program.set(name, value)

    def _cube_pass(self, frame: Frame) -> tuple[int, int]:
        """Each curved surface's cube map: the frame seen from its centre, six faces, without the
        surface (docs/reflections.md, "GL"); a surface that vanishes needs none."""
        if self.cubes is None:
            raise RuntimeError(
                "a frame with chrome or glass, but the curved programs were not compiled before the first frame"
            )
        from OpenGL import GL

        calls = triangles = 0
        self.cube_targets = []
        if self.curved_lookup.back_faces:
            GL.glDisable(GL.GL_CULL_FACE)
        for slot, surface in enumerate(frame.curved):
            target = self.cubes.target(slot, surface.face)
            self.cube_targets.append(target)
            if surface.vanishes:
                continue
            for face, view in enumerate(face_views(surface.centre)):
                target.begin(face, frame.background)
                more_calls, more_triangles = self._draw_all(face_frame(frame, surface, face, view), "")
                calls, triangles = calls + more_calls, triangles + more_triangles
            target.finish()
        GL.glEnable(GL.GL_CULL_FACE)
        return calls, triangles

    def _mirror_pass(self, frame: Frame) -> tuple[int, int]:
        """What the floor's mirror shows (frame.reflected()), drawn into its texture, which is
        then bound for the floor (docs/reflections.md)."""
        if self.mirror is None:
            raise RuntimeError(
                "a frame with a mirror, but the mirror's programs were not compiled before the first frame"
            )
        reflected = frame.reflected()
        self.mirror.begin(reflected)
        counts = self._draw_all(reflected, CLIPPED)
        self.mirror.end()
        return counts

    def _shadow_maps(self, frame: Frame) -> None:
        """The frame's shadow maps drawn and bound, before our framebuffer is bound (drawing or
        binding may allocate the maps' own)."""
        self.shadow_stats = None
        if frame.shadows is None:
            return
        if self.shadow_pass is None:
            raise RuntimeError("a frame with shadows, but the shadow program was not compiled before the first frame")
        self.shadow_stats = self.shadow_pass.render(frame)
        self.shadow_pass.bind_maps(frame)

    def _choose(self, draw, frame: Frame, shadowed: tuple[int, str], current, per_frame: dict, feature: str = ""):
        """The draw's program (`shadowed`: the frame's shadow kernel and wall mode; `feature`: one
        of description.FEATURES or ""), made current with the frame's uniforms when it changes;
        then the draw's own uniforms."""
        from OpenGL import GL

        key = program_key(draw.method, frame.lighting, *shadowed)
        key = with_feature(key, feature) if feature else key
        program = self.programs.programs.get(key)
        if program is None:
            raise RuntimeError(f"the {key} program was not compiled before the first frame")
        if program is not current:
            GL.glUseProgram(program.handle)
            for name, value in per_frame.items():
                if name in program.locations:
                    program.set(name, value)
        self._draw_uniforms(program, draw)
        if feature == MIRROR:
            for name, value in floor_uniforms(frame).items():
                program.set(name, value)
        return program

    def _draw(self, draw, frame: Frame, program) -> tuple[int, int]:
        """The draw's instances uploaded and drawn, mirrored ones apart (their front faces are
        clockwise); returns (draw calls, triangles)."""
        from OpenGL import GL

        matrices, extra, sign = instance_data(frame.view, draw.models, draw.materials)
        parts = self.meshes[draw.mesh, draw.method == "flat"]
        shown = self._visible_triangles(frame, draw)
        calls = triangles = 0
        for orientation in (1.0, -1.0):
            chosen = sign == orientation
            count = int(chosen.sum())
            if count == 0:
                continue
            GL.glFrontFace(GL.GL_CCW if orientation > 0 else GL.GL_CW)
            m, e = (matrices, extra) if count == len(sign) else (matrices[chosen], extra[chosen])
            for gpu in parts:
                if count > gpu.capacity:
                    raise RuntimeError(f"{draw.mesh}: {count} instances but room for {gpu.capacity}")
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, gpu.model_buffer)
                GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, m.nbytes, m)
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, gpu.extra_buffer)
                GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, e.nbytes, e)
                GL.glBindVertexArray(gpu.vao)
                index_count, offset = (gpu.index_count, None) if shown is None else self._upload_order(gpu, draw, shown)
                GL.glDrawElementsInstanced(GL.GL_TRIANGLES, index_count, GL.GL_UNSIGNED_INT, offset, count)
                calls += 1
            triangles += (self.triangles[draw.mesh] if shown is None else len(shown)) * count
        return calls, triangles

    def _visible_triangles(self, frame: Frame, draw) -> np.ndarray | None:
        """For a chunked mesh (the walls, the floor): its triangles in the chunks in view, in
        the order of dodgeshade.frame.chunks.chunk_order; None: the mesh is not chunked."""
        chunks = self.chunks.get(draw.mesh)
        if chunks is None:
            return None
        if not self.culling:
            return triangle_permutation(chunks, range(len(chunks)))  # as stored: the naive order
        drawn, _ = chunk_order(chunks, frame.view, frame.projection, draw.models, draw.wobble, self.nearest_first)
        return triangle_permutation(chunks, drawn)

    def _upload_order(self, gpu, draw, shown: np.ndarray) -> tuple[int, ctypes.c_void_p]:
        """Write `shown`'s triangles, in order, into the second half of the bound vertex array's
        index buffer (one draw call whatever the order: on llvmpipe each call costs about a
        draw's setup), unless it holds them already; the first half keeps the whole mesh for
        other passes (the shadow maps). Returns the index count and the byte offset."""
        from OpenGL import GL

        full = self.index_data[draw.mesh, draw.method == "flat"]
        data = full[shown]
        key = data.tobytes()
        if self.uploaded.get(gpu.vao) != key:
            GL.glBufferSubData(GL.GL_ELEMENT_ARRAY_BUFFER, full.nbytes, data.nbytes, data)
            self.uploaded[gpu.vao] = key
        return data.size, ctypes.c_void_p(full.nbytes)

    def _frame_uniforms(self, frame: Frame) -> dict:
        view = frame.view
        rotation = view[:3, :3]

        def eye_point(p):
            return rotation @ np.asarray(p) + view[:3, 3]

        return {
            "u_projection": frame.projection,
            "u_ambient": np.asarray(frame.ambient),
            "u_dir_direction": rotation @ np.asarray(frame.directional.direction),
            "u_dir_color": np.asarray(frame.directional.color),
            "u_point_position": np.array([eye_point(p.position) for p in frame.points]),
            "u_point_color": np.array([p.color for p in frame.points]),
            "u_point_attenuation": np.array([p.attenuation for p in frame.points]),
            "u_wobble_phase": float(frame.wobble_phase),
        }

    def _draw_uniforms(self, program, draw) -> None:
        if "u_wobble" in program.locations:
            program.set("u_wobble", float(draw.wobble))
        if "u_self_shadow" in program.locations:
            program.set("u_self_shadow", 1 if draw.casts_shadow else 0)
        if draw.method == "normalmap":
            for slot, unit, flag in (
                (draw.normal_map, NORMAL_UNIT, "u_has_normal_map"),
                (draw.color_map, COLOR_UNIT, "u_has_color_map"),
            ):
                if slot is not None:
                    bind_texture(self.textures[slot], unit)
                program.set(flag, 1 if slot is not None else 0)
            program.set("u_normal_map", NORMAL_UNIT)
            program.set("u_color_map", COLOR_UNIT)
        elif draw.method in ("flat", "phong"):
            mean = self.texture_means[draw.color_map] if draw.color_map else np.ones(3)
            program.set("u_color_mean", mean)

    def program_count(self) -> int:
        """GL programs compiled so far in this renderer (constant after the first frame)."""
        return self.programs.compiled

    def delete(self) -> None:
        self.context.make_current()
        for parts in self.meshes.values():
            for gpu in parts:
                bridge.delete_mesh(gpu)
        for texture in self.textures.values():
            delete_texture(texture)
        if self.shadow_pass is not None:
            self.shadow_pass.delete()
        if self.mirror is not None:
            self.mirror.delete()
        if self.cubes is not None:
            self.cubes.delete()
        self.programs.delete()
        self.framebuffer.delete()
        self.context.delete_context()
