"""A `Frame` to an image, in float64: the vertex stage of each method (mirroring the .vert
shaders), rasterisation (raster.py), then the fragment stage (the .frag shaders) once per
pixel and visible triangle, then GL's 8-bit storage and multisample resolve.

Slow by design (numpy per frame, not per pixel, but still seconds for a game frame): it is
meant for small sizes, to be read and trusted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dodgeshade.errors import UserError
from dodgeshade.frame.chunks import chunk_order, triangle_permutation
from dodgeshade.frame.description import Frame, draw_order, normal_matrix
from dodgeshade.frame.scene import SceneResources
from dodgeshade.reference import raster, shading
from dodgeshade.reference.curved import CurvedRays, curved_instances
from dodgeshade.reference.mirror import MirrorRays
from dodgeshade.reference.mirror_imitate import ImitatedMirror
from dodgeshade.reference.shadows import MODES as SHADOW_MODES
from dodgeshade.reference.shadows import Shadowing
from dodgeshade.reference.textures import level_of_detail, sampler_levels, trilinear

SAMPLE_COUNTS = (1, 4)
MIRROR_MODES = ("exact", "imitate")
TAU = 6.283185307179586


@dataclass
class ReferenceImage:
    color: np.ndarray  # (H, W, 3) uint8, top row first: what GL's framebuffer would hold
    exact: np.ndarray  # (H, W, 3) float64: the unquantised colour (mean of the samples)
    edges: np.ndarray  # (H, W) bool: silhouette pixels (docs/accuracy.md)
    visible: np.ndarray  # (H, W, 5) triangle ids seen at the probes (raster.PROBES), -1 none; top row first
    shadow_edges: np.ndarray | None = None  # (H, W) bool: shadow-edge pixels (docs/accuracy.md); None: no shadows
    lit: np.ndarray | None = None  # (H, W, 3) lit fractions of sun, point 0, point 1 (mean of the samples)
    mirror: np.ndarray | None = None  # (H, W) bool: pixels of the reflecting floor; None: no mirror
    mirror_edges: np.ndarray | None = None  # (H, W) bool: those whose reflected rays meet different things
    ties: np.ndarray | None = None  # (H, W) bool: shadow-edge pixels whose reference answer is itself a tie
    curved: np.ndarray | None = None  # (H, W) bool: pixels of curved reflectors and refractors; None: none drawn
    curved_edges: np.ndarray | None = None  # (H, W) bool: those whose rays or inside paths differ from a neighbour's


@dataclass
class Batch:
    """One sub-mesh of one instance of one draw: its vertex-stage outputs."""

    method: str
    tris: np.ndarray  # (F, 3) vertex indices
    vertex: dict  # name -> (V, k) array of vertex-stage outputs
    material: object
    draw: object
    normal_matrix: np.ndarray  # (3, 3)
    instance: int = 0
    part: int = 0


def to_unorm8(x: np.ndarray) -> np.ndarray:
    """A colour in [0, 1] as GL stores it in an 8-bit channel (round to nearest)."""
    return np.round(np.clip(x, 0.0, 1.0) * 255.0).astype(np.uint8)


def resolve(samples: np.ndarray) -> np.ndarray:
    """llvmpipe's multisample resolve of 8-bit samples (..., S, 3), as measured: each sample
    times float32(1/255), summed in order in float32, times 0.25, stored by clamping and
    adding 2^15 to x * 255/256 (round half to even at 1/256)."""
    f32 = np.float32
    values = samples.astype(f32) * f32(1.0 / 255.0)
    total = values[..., 0, :]
    for k in range(1, samples.shape[-2]):
        total = (total + values[..., k, :]).astype(f32)
    mean = np.clip(total * f32(1.0 / samples.shape[-2]), f32(0.0), f32(1.0)).astype(f32)
    magic = ((mean * f32(255.0 / 256.0)).astype(f32) + f32(32768.0)).astype(f32)
    return (magic.view(np.int32) & 0xFF).astype(np.uint8)


def wobbled(p: np.ndarray, wobble: float, phase: float) -> np.ndarray:
    """vertex_inputs.glsl: the party-mode sway of object-space positions, growing with height."""
    if wobble == 0.0:
        return p
    a = TAU * (phase + 0.37 * p[:, 2] + 0.21 * p[:, 0])
    b = TAU * (phase + 0.29 * p[:, 0] - 0.17 * p[:, 2])
    return p + wobble * p[:, 1:2] * np.stack([np.sin(a), np.zeros_like(a), np.cos(b)], axis=1)


class ReferenceRenderer:
    """Renders frames with the float64 reference; textures are prepared once per renderer.
    `model` overrides the frame's lighting model with any mix of the seed's formulas
    (shading.Model), which GL does not compile: for studying them one at a time.
    `shadows` says how a frame with `Frame.shadows` is shadowed (reference/shadows.py):
    "imitate" (GL's maps, in float64: what GL should draw) or "exact" (shadow rays); `mirror`
    how the floor's mirror is drawn: "exact" (reflected rays, reference/mirror.py, the judge) or
    "imitate" (GL's pass reproduced, reference/mirror_imitate.py, to find which step differs)."""

    def __init__(
        self,
        resources: SceneResources,
        samples: int = 1,
        model: shading.Model | None = None,
        shadows: str = "imitate",
        mirror: str = "exact",
    ):
        if shadows not in SHADOW_MODES:
            raise UserError(f"shadows {shadows!r}: the reference shadows frames 'exact' or 'imitate'.")
        if mirror not in MIRROR_MODES:
            raise UserError(f"mirror {mirror!r}: the reference draws the floor's mirror 'exact' or 'imitate'.")
        self.shadows = shadows
        self.mirror = mirror
        if samples not in SAMPLE_COUNTS:
            raise UserError(
                f"{samples} samples per pixel: the reference renderer emulates 1 or 4 (llvmpipe's counts); "
                "pass --samples 1 or 4, or set render.samples to one of them."
            )
        self.resources = resources
        self.samples = samples
        self.model = model
        self._levels: dict[str, list[np.ndarray]] = {}
        self.curved_rays = None
        self.texture_means = {n: im.reshape(-1, 3).mean(axis=0) / 255.0 for n, im in resources.textures.items()}

    def levels(self, name: str) -> list[np.ndarray]:
        if name not in self._levels:
            self._levels[name] = sampler_levels(self.resources.textures[name], self.resources.texture_filter)
        return self._levels[name]

    def render(self, frame: Frame) -> ReferenceImage:
        frame.validate()
        model = self.model or shading.MODELS[frame.lighting]
        lights = shading.EyeLights.of(frame)
        self._shadowing = Shadowing(frame, self.resources, self.shadows, wobbled) if frame.shadows else None
        self._world = np.linalg.inv(frame.view)
        batches, clip, front = self._vertex_stage(frame, lights, model)
        self._mirror = None
        if frame.mirror is not None:
            if self.mirror == "imitate":  # the texture is drawn as GL's pass draws it: one sample, no mirror
                self._mirror = ImitatedMirror(ReferenceRenderer(self.resources, 1, self.model, self.shadows), frame)
            else:
                self._mirror = MirrorRays(frame, batches)
        self._curved = CurvedRays(frame, batches) if curved_instances(frame) else None
        self.curved_rays = self._curved  # the last frame's curved surfaces' rays (their inside paths), or None
        tris = raster.Triangles(
            np.concatenate(clip) if clip else np.zeros((0, 3, 4)), np.concatenate(front) if front else np.zeros(0, bool)
        )
        owner = np.repeat(np.arange(len(batches)), [len(b.tris) for b in batches]).astype(np.int64)
        local = np.concatenate([np.arange(len(b.tris)) for b in batches]) if batches else np.zeros(0, np.int64)
        minv = raster.interpolation_matrices(tris.clip, frame.width, frame.height)
        seen, at_far = raster.visibility(tris, minv, frame.width, frame.height)  # (H, W, 5), row 0 = GL y 0 (bottom)
        self.last_raster = (tris, minv, owner)  # what the imitating mirror reads its texture's depth from
        probes = seen[..., 1:] if self.samples == 4 else seen[..., :1]
        colors, pair_of, lit, unsure, tie, weight = self._fragment_stage(
            lights, model, batches, owner, local, minv, probes
        )
        background = np.asarray(frame.background, dtype=np.float64)
        colors = colors if len(colors) else np.zeros((1, 3))  # nothing drawn: every sample is background
        sample_exact = np.where((probes >= 0)[..., None], colors[np.maximum(pair_of, 0)], background)
        stored = to_unorm8(sample_exact)
        color = resolve(stored) if self.samples > 1 else stored[..., 0, :]
        edges = (seen != seen[..., :1]).any(axis=-1) | at_far.any(axis=-1)  # outlines, the far cut's too
        shadow_edges = pixel_lit = ties = None
        if self._shadowing is not None:
            shadow_edges, pixel_lit = shadow_edge_pixels(probes, pair_of, lit, unsure, weight)
            ties = uncertain_pixels(probes, pair_of, tie, weight)
            shadow_edges, pixel_lit, ties = shadow_edges[::-1].copy(), pixel_lit[::-1].copy(), ties[::-1].copy()
        mirror = mirror_edges = None
        if self._mirror is not None:
            mirror, mirror_edges = (m[::-1].copy() for m in self._mirror.masks(frame.height, frame.width))
        curved = curved_edges = None
        if self._curved is not None:
            curved, curved_edges = (m[::-1].copy() for m in self._curved.masks(frame.height, frame.width))
        return ReferenceImage(
            color[::-1].copy(),
            sample_exact.mean(axis=-2)[::-1].copy(),
            edges[::-1].copy(),
            seen[::-1].copy(),
            shadow_edges,
            pixel_lit,
            mirror,
            mirror_edges,
            ties,
            curved,
            curved_edges,
        )

    def _vertex_stage(self, frame: Frame, lights, model):
        """Per sub-mesh, instance and draw, in GL's drawing order (draws by program and
        textures, instances not mirrored first, then by sub-mesh, instance, triangle; a chunked
        mesh's triangles chunk by chunk as the GL renderer draws them, then those it culls)."""
        batches, clip, front = [], [], []
        for draw in draw_order(frame.draws):
            mv = frame.view @ draw.models
            nm = normal_matrix(mv)
            sign = np.where(np.linalg.det(mv[:, :3, :3]) < 0.0, -1.0, 1.0)
            mesh = self.resources.meshes[draw.mesh]
            mesh = mesh.flat() if draw.method == "flat" else mesh
            order = None
            if mesh.chunks is not None and len(mesh.parts) == 1:
                drawn, culled = chunk_order(mesh.chunks, frame.view, frame.projection, draw.models, draw.wobble)
                order = triangle_permutation(mesh.chunks, np.concatenate([drawn, culled]))
            for orientation in (1.0, -1.0):
                chosen = np.nonzero(sign == orientation)[0]
                for j, part in enumerate(mesh.parts):
                    tris = part.indices if order is None else part.indices[order]
                    for k in chosen:
                        vertex = self._vertex_outputs(
                            frame, lights, model, draw, part, mv[k], nm[k], sign[k], draw.materials[k]
                        )
                        batches.append(Batch(draw.method, tris, vertex, draw.materials[k], draw, nm[k], int(k), j))
                        clip.append(vertex["clip"][tris])
                        front.append(np.full(len(tris), orientation > 0))
        return batches, clip, front

    def _vertex_outputs(self, frame, lights, model, draw, part, mv, nm, sign, material) -> dict:
        p = wobbled(part.positions, draw.wobble, frame.wobble_phase)
        eye = p @ mv[:3, :3].T + mv[:3, 3]
        out = {"clip": np.c_[eye, np.ones(len(eye))] @ frame.projection.T, "eye": eye}
        if draw.method in ("phong", "normalmap"):
            out["position"], out["normal"] = eye, part.normals @ nm.T
        if draw.method == "normalmap":
            out["tangent"] = part.tangents[:, :3] @ mv[:3, :3].T
            out["sign"] = part.tangents[:, 3:4] * sign
            out["uv"] = part.uvs
            out["object_normal"] = part.normals
        if draw.method == "flat":
            mean = self._color_mean(draw)
            V = shading.safe_normalize(-eye, shading.VIEW_FALLBACK)
            N = shading.safe_normalize(part.normals @ nm.T, V)
            base, terms = shading.shade_terms(
                eye,
                N,
                np.asarray(material.ambient) * mean,
                np.asarray(material.diffuse) * mean,
                np.asarray(material.specular),
                material.shininess,
                lights,
                model,
            )
            out["color"] = shading.combine_terms(base, terms)
            if self._shadowing is not None:  # the lights' terms of the provoking vertex, shadowed per fragment
                out["base"], out["terms"] = np.broadcast_to(base, (len(eye), 3)), np.stack(terms, axis=1)
                out["position"], out["normal"] = eye, part.normals @ nm.T
        if draw.method == "unlit":
            out["color"] = np.tile(np.clip(np.asarray(material.diffuse, dtype=np.float64), 0.0, 1.0), (len(eye), 1))
        return out

    def _color_mean(self, draw) -> np.ndarray:
        return self.texture_means[draw.color_map] if draw.color_map else np.ones(3)

    def _fragment_stage(self, lights, model, batches, owner, local, minv, probes):
        """Shade each (pixel, visible triangle) pair once, at the pixel centre; returns the
        colours and, for every sample, the index of its pair (-1 for the background)."""
        height, width, count = probes.shape
        pixel = np.broadcast_to(np.arange(height * width).reshape(height, width, 1), probes.shape)
        hit = probes >= 0
        keys = pixel[hit] * max(len(owner), 1) + probes[hit]
        unique, inverse = np.unique(keys, return_inverse=True)
        pair_of = np.full(probes.shape, -1, np.int64)
        pair_of[hit] = inverse
        pair_pixel, pair_tri = unique // max(len(owner), 1), unique % max(len(owner), 1)
        x, y = pair_pixel % width, pair_pixel // width
        colors = np.zeros((len(unique), 3))
        lit = np.ones((len(unique), 3))
        unsure = np.zeros((len(unique), 3), bool)
        tie = np.zeros((len(unique), 3), bool)
        weight = np.zeros((len(unique), 3))
        for b in np.unique(owner[pair_tri]) if len(unique) else []:
            rows = np.nonzero(owner[pair_tri] == b)[0]
            colors[rows], lit[rows], unsure[rows], tie[rows], weight[rows] = self._shade_batch(
                lights, model, batches[b], local[pair_tri[rows]], minv[pair_tri[rows]], x[rows], y[rows]
            )
        return colors, pair_of, lit, unsure, tie, weight

    def _shade_batch(self, lights, model, batch: Batch, tri, minv, x, y) -> np.ndarray:
        corners = batch.tris[tri]  # (n, 3) vertex indices

        def at(name, px, py):
            """The vertex output `name` interpolated at window points (px, py)."""
            b = raster.barycentrics(minv, px + 0.5, py + 0.5)
            values = batch.vertex[name][corners]  # (n, 3, k)
            return np.einsum("nj,njk->nk", b, values)

        def footprint():
            """The uv's footprint across the pixel's 2x2 quad (its own row and column)."""
            qx, qy = x & ~1, y & ~1
            return shading.footprint_log2(at("uv", qx + 1, y) - at("uv", qx, y), at("uv", x, qy + 1) - at("uv", x, qy))

        result = self._shade_at(lights, model, batch, tri, lambda name: at(name, x, y), footprint)
        if self._mirror is not None and batch.draw is self._mirror.floor:
            color, P, Nm = result[0], at("position", x, y), result[-1]
            return (self._mirror.mix(self, lights, model, P, Nm, color, x, y), *result[1:-1])
        if self._curved is not None and self._curved.is_curved(batch):
            color = self._curved.mix(self, lights, model, batch, result[0], result[-1], at, x, y)
            return (color, *result[1:-1])
        return result[:-1]

    def _shade_at(self, lights, model, batch: Batch, tri, at, footprint, V=None):
        """(colour, lit, unsure, tie, weight, shading normal) of batch triangles `tri` where `at(name)`
        interpolates their vertex outputs; `footprint()` their uv's (normal maps); `V`: the unit
        directions to the viewer (default: towards the eye)."""
        corners = batch.tris[tri]
        no_shadow = np.ones((len(tri), 3)), np.zeros((len(tri), 3), bool), np.zeros((len(tri), 3), bool)
        if batch.method == "unlit" or (batch.method == "flat" and self._shadowing is None):
            return (batch.vertex["color"][corners[:, 2]], *no_shadow, np.zeros((len(tri), 3)), None)
        m = batch.material
        P = at("position")
        V = shading.safe_normalize(-P, shading.VIEW_FALLBACK) if V is None else V
        N = shading.safe_normalize(at("normal"), V)
        lit, unsure, tie = self._lit(batch, tri, P, N) if self._shadowing is not None else no_shadow
        if batch.method == "flat":
            provoking = corners[:, 2]
            terms = batch.vertex["terms"][provoking]
            color = shading.combine_terms(batch.vertex["base"][provoking], list(terms.swapaxes(0, 1)), lit)
            return color, lit, unsure, tie, terms.max(axis=-1), N
        ka, kd, ks = (np.asarray(c, dtype=np.float64) for c in (m.ambient, m.diffuse, m.specular))
        if batch.method == "phong":
            mean = self._color_mean(batch.draw)
            base, terms = shading.shade_terms(P, N, ka * mean, kd * mean, ks, m.shininess, lights, model, V)
            return shading.combine_terms(base, terms, lit), lit, unsure, tie, np.stack(terms, axis=1).max(axis=-1), N
        uv = at("uv")
        draw = batch.draw
        lod = footprint() if draw.normal_map or draw.color_map else None
        if draw.normal_map:
            levels = self.levels(draw.normal_map)
            sampled = trilinear(levels, uv, level_of_detail(lod, levels[0].shape[1])) * 2.0 - 1.0
        else:
            sampled = np.tile([0.0, 0.0, 1.0], (len(uv), 1))
        if model.rodrigues:
            Nm = shading.mapped_normal_seed(N, at("object_normal"), batch.normal_matrix, sampled)
        else:
            Nm = shading.mapped_normal_classic(N, at("tangent"), at("sign")[:, 0], sampled)
        albedo = np.ones((len(uv), 3))
        if draw.color_map:
            levels = self.levels(draw.color_map)
            albedo = trilinear(levels, uv, level_of_detail(lod, levels[0].shape[1]))
        base, terms = shading.shade_terms(P, Nm, ka * albedo, kd * albedo, ks, m.shininess, lights, model, V)
        return shading.combine_terms(base, terms, lit), lit, unsure, tie, np.stack(terms, axis=1).max(axis=-1), Nm

    def _lit(self, batch: Batch, tri, P, N):
        """Lit fractions, uncertain flags and ties (Shadowing.lit) at eye points P with unit eye
        normals N (before any normal map): the receiver's own triangle is never its own caster."""
        p = P @ self._world[:3, :3].T + self._world[:3, 3]
        n = shading.safe_normalize(N @ self._world[:3, :3].T, N)
        skip = self._shadowing.receiver_ids(batch.draw, batch.instance, batch.part, tri)
        return self._shadowing.lit(p, n, skip)


HALF_COUNT = 0.5 / 255.0  # a change of light below this cannot move an 8-bit value by more than one count


def shadow_edge_pixels(probes, pair_of, lit, unsure, weight) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) shadow-edge pixels (y up) and (H, W, 3) lit fractions (the mean of the samples',
    background lit). A pixel is on a shadow edge when a light that brings it at least half a
    count (`weight`, the largest channel of its term) is uncertain at one of its fragments, or
    when its lit fraction differs from a 4-neighbour's by enough to move either by half a count."""
    hit = probes >= 0
    index = np.maximum(pair_of, 0)
    sample_lit = np.where(hit[..., None], lit[index] if len(lit) else 1.0, 1.0)
    sample_weight = np.where(hit[..., None], weight[index] if len(weight) else 0.0, 0.0)
    pixel_lit, pixel_weight = sample_lit.mean(axis=-2), sample_weight.max(axis=-2)
    edge = uncertain_pixels(probes, pair_of, unsure, weight)

    def differ(a, b, wa, wb):
        return (np.abs(a - b) * np.maximum(wa, wb) >= HALF_COUNT).any(axis=-1)

    dy = differ(pixel_lit[1:], pixel_lit[:-1], pixel_weight[1:], pixel_weight[:-1])
    dx = differ(pixel_lit[:, 1:], pixel_lit[:, :-1], pixel_weight[:, 1:], pixel_weight[:, :-1])
    edge[1:] |= dy
    edge[:-1] |= dy
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    return edge, pixel_lit


def uncertain_pixels(probes, pair_of, flags, weight) -> np.ndarray:
    """(H, W) pixels (y up) at one of whose fragments a light that brings at least half a count
    is flagged (`flags`, per fragment and light): shadow_edge_pixels' first rule, for the ties."""
    hit = probes >= 0
    index = np.maximum(pair_of, 0)
    sample_weight = np.where(hit[..., None], weight[index] if len(weight) else 0.0, 0.0)
    strong = sample_weight >= HALF_COUNT
    return (hit[..., None] & strong & (flags[index] if len(flags) else False)).any(axis=(-1, -2))
