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
from dodgeshade.frame.description import Frame, draw_order, normal_matrix
from dodgeshade.frame.scene import SceneResources
from dodgeshade.reference import raster, shading
from dodgeshade.reference.textures import level_of_detail, sampler_levels, trilinear

SAMPLE_COUNTS = (1, 4)
TAU = 6.283185307179586


@dataclass
class ReferenceImage:
    color: np.ndarray  # (H, W, 3) uint8, top row first: what GL's framebuffer would hold
    exact: np.ndarray  # (H, W, 3) float64: the unquantised colour (mean of the samples)
    edges: np.ndarray  # (H, W) bool: silhouette pixels (docs/accuracy.md)
    visible: np.ndarray  # (H, W, 5) triangle ids seen at the probes (raster.PROBES), -1 none; top row first


@dataclass
class Batch:
    """One sub-mesh of one instance of one draw: its vertex-stage outputs."""

    method: str
    tris: np.ndarray  # (F, 3) vertex indices
    vertex: dict  # name -> (V, k) array of vertex-stage outputs
    material: object
    draw: object
    normal_matrix: np.ndarray  # (3, 3)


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
    (shading.Model), which GL does not compile: for studying them one at a time."""

    def __init__(self, resources: SceneResources, samples: int = 1, model: shading.Model | None = None):
        if samples not in SAMPLE_COUNTS:
            raise UserError(
                f"{samples} samples per pixel: the reference renderer emulates 1 or 4 (llvmpipe's counts); "
                "pass --samples 1 or 4, or set render.samples to one of them."
            )
        self.resources = resources
        self.samples = samples
        self.model = model
        self._levels: dict[str, list[np.ndarray]] = {}
        self.texture_means = {n: im.reshape(-1, 3).mean(axis=0) / 255.0 for n, im in resources.textures.items()}

    def levels(self, name: str) -> list[np.ndarray]:
        if name not in self._levels:
            self._levels[name] = sampler_levels(self.resources.textures[name], self.resources.texture_filter)
        return self._levels[name]

    def render(self, frame: Frame) -> ReferenceImage:
        frame.validate()
        model = self.model or shading.MODELS[frame.lighting]
        lights = shading.EyeLights.of(frame)
        batches, clip, front = self._vertex_stage(frame, lights, model)
        tris = raster.Triangles(
            np.concatenate(clip) if clip else np.zeros((0, 3, 4)), np.concatenate(front) if front else np.zeros(0, bool)
        )
        owner = np.repeat(np.arange(len(batches)), [len(b.tris) for b in batches]).astype(np.int64)
        local = np.concatenate([np.arange(len(b.tris)) for b in batches]) if batches else np.zeros(0, np.int64)
        minv = raster.interpolation_matrices(tris.clip, frame.width, frame.height)
        seen, at_far = raster.visibility(tris, minv, frame.width, frame.height)  # (H, W, 5), row 0 = GL y 0 (bottom)
        probes = seen[..., 1:] if self.samples == 4 else seen[..., :1]
        colors, pair_of = self._fragment_stage(lights, model, batches, owner, local, minv, probes)
        background = np.asarray(frame.background, dtype=np.float64)
        colors = colors if len(colors) else np.zeros((1, 3))  # nothing drawn: every sample is background
        sample_exact = np.where((probes >= 0)[..., None], colors[np.maximum(pair_of, 0)], background)
        stored = to_unorm8(sample_exact)
        color = resolve(stored) if self.samples > 1 else stored[..., 0, :]
        edges = (seen != seen[..., :1]).any(axis=-1) | at_far.any(axis=-1)  # outlines, the far cut's too
        return ReferenceImage(
            color[::-1].copy(), sample_exact.mean(axis=-2)[::-1].copy(), edges[::-1].copy(), seen[::-1].copy()
        )

    def _vertex_stage(self, frame: Frame, lights, model):
        """Per sub-mesh, instance and draw, in GL's drawing order (draws by program and
        textures, instances not mirrored first, then by sub-mesh, instance, triangle)."""
        batches, clip, front = [], [], []
        for draw in draw_order(frame.draws):
            mv = frame.view @ draw.models
            nm = normal_matrix(mv)
            sign = np.where(np.linalg.det(mv[:, :3, :3]) < 0.0, -1.0, 1.0)
            mesh = self.resources.meshes[draw.mesh]
            mesh = mesh.flat() if draw.method == "flat" else mesh
            for orientation in (1.0, -1.0):
                chosen = np.nonzero(sign == orientation)[0]
                for part in mesh.parts:
                    for k in chosen:
                        vertex = self._vertex_outputs(
                            frame, lights, model, draw, part, mv[k], nm[k], sign[k], draw.materials[k]
                        )
                        batches.append(Batch(draw.method, part.indices, vertex, draw.materials[k], draw, nm[k]))
                        clip.append(vertex["clip"][part.indices])
                        front.append(np.full(len(part.indices), orientation > 0))
        return batches, clip, front

    def _vertex_outputs(self, frame, lights, model, draw, part, mv, nm, sign, material) -> dict:
        p = wobbled(part.positions, draw.wobble, frame.wobble_phase)
        eye = p @ mv[:3, :3].T + mv[:3, 3]
        out = {"clip": np.c_[eye, np.ones(len(eye))] @ frame.projection.T}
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
            out["color"] = shading.shade(
                eye,
                N,
                np.asarray(material.ambient) * mean,
                np.asarray(material.diffuse) * mean,
                np.asarray(material.specular),
                material.shininess,
                lights,
                model,
            )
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
        for b in np.unique(owner[pair_tri]) if len(unique) else []:
            rows = np.nonzero(owner[pair_tri] == b)[0]
            colors[rows] = self._shade_batch(
                lights, model, batches[b], local[pair_tri[rows]], minv[pair_tri[rows]], x[rows], y[rows]
            )
        return colors, pair_of

    def _shade_batch(self, lights, model, batch: Batch, tri, minv, x, y) -> np.ndarray:
        corners = batch.tris[tri]  # (n, 3) vertex indices

        def at(name, px, py):
            """The vertex output `name` interpolated at window points (px, py)."""
            b = raster.barycentrics(minv, px + 0.5, py + 0.5)
            values = batch.vertex[name][corners]  # (n, 3, k)
            return np.einsum("nj,njk->nk", b, values)

        if batch.method in ("flat", "unlit"):
            return batch.vertex["color"][corners[:, 2]]  # the provoking (last) vertex
        m = batch.material
        P = at("position", x, y)
        V = shading.safe_normalize(-P, shading.VIEW_FALLBACK)
        N = shading.safe_normalize(at("normal", x, y), V)
        ka, kd, ks = (np.asarray(c, dtype=np.float64) for c in (m.ambient, m.diffuse, m.specular))
        if batch.method == "phong":
            mean = self._color_mean(batch.draw)
            return shading.shade(P, N, ka * mean, kd * mean, ks, m.shininess, lights, model)
        # normalmap: derivatives of the uv across the pixel's 2x2 quad (its own row and column)
        qx, qy = x & ~1, y & ~1
        duv_dx = at("uv", qx + 1, y) - at("uv", qx, y)
        duv_dy = at("uv", x, qy + 1) - at("uv", x, qy)
        footprint = shading.footprint_log2(duv_dx, duv_dy)
        uv = at("uv", x, y)
        draw = batch.draw
        if draw.normal_map:
            levels = self.levels(draw.normal_map)
            sampled = trilinear(levels, uv, level_of_detail(footprint, levels[0].shape[1])) * 2.0 - 1.0
        else:
            sampled = np.tile([0.0, 0.0, 1.0], (len(uv), 1))
        if model.rodrigues:
            Nm = shading.mapped_normal_seed(N, at("object_normal", x, y), batch.normal_matrix, sampled)
        else:
            Nm = shading.mapped_normal_classic(N, at("tangent", x, y), at("sign", x, y)[:, 0], sampled)
        albedo = np.ones((len(uv), 3))
        if draw.color_map:
            levels = self.levels(draw.color_map)
            albedo = trilinear(levels, uv, level_of_detail(footprint, levels[0].shape[1]))
        return shading.shade(P, Nm, ka * albedo, kd * albedo, ks, m.shininess, lights, model)
