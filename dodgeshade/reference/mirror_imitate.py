"""GL's mirror pass reproduced in float64 (docs/reflections.md, "Imitating GL"): the mirror
texture drawn by the reference's own rasteriser from the mirrored camera (frame.reflected(),
one sample, its float colour and window depth), then the floor's lookup of shaders/mirror.glsl
step by step: the texel at the fragment's pixel, the reflected ray's length refined
MIRROR_STEPS times from the texture's depth, stopping where a lookup shows nothing, and a
bilinear read (clamped to the edge) where the last estimate looks, mixed by the same Fresnel
term as exact rays. It shares GL's assumptions (what the mirrored camera does not see, the
mirror cannot show), so it finds which step differs and is no oracle: exact rays
(reference/mirror.py) judge. The clip plane of GL's pass is not imitated: nothing the game
draws lies below the floor.

Its uncertain pixels: where the last read's four texels show different objects (or some
nothing), so that a texel's shift changes what the pixel shows."""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.mirror import MIRROR_STEPS, eye_plane
from dodgeshade.reference import raster, shading
from dodgeshade.reference.mirror import mirror_points, reflected_rays, schlick


class MirrorTexture:
    """What GL's pass draws: the reflected frame's colour (H, W, 3) and window depth (H, W)
    (1 where nothing is drawn), and which batch each texel shows (-1: none), rows from GL's y 0."""

    def __init__(self, inner, frame):
        """`inner`: a one-sample ReferenceRenderer, which draws the reflected frame."""
        image = inner.render(frame.reflected())
        self.color = image.exact[::-1]
        tris, minv, owner = inner.last_raster
        seen = image.visible[::-1][..., 0]
        h, w = seen.shape
        self.depth = np.ones((h, w))
        self.owner = np.where(seen >= 0, owner[np.maximum(seen, 0)], -1)
        ys, xs = np.nonzero(seen >= 0)
        if len(ys):
            t = seen[ys, xs]
            b = raster.barycentrics(minv[t], xs + 0.5, ys + 0.5)
            clip = np.einsum("nj,njk->nk", b, tris.clip[t])
            self.depth[ys, xs] = clip[:, 2] / clip[:, 3] * 0.5 + 0.5
        self.size = np.array([w, h], dtype=np.float64)

    def texel(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ix = np.clip(np.floor(uv * self.size), 0, self.size - 1).astype(np.int64)
        return ix[:, 0], ix[:, 1]

    def bilinear(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The colour at `uv` (GL_LINEAR, clamped to the edge), and whether its four texels show
        different objects."""
        p = uv * self.size - 0.5
        x0, y0 = np.floor(p[:, 0]).astype(np.int64), np.floor(p[:, 1]).astype(np.int64)
        fx, fy = p[:, 0] - x0, p[:, 1] - y0
        w, h = int(self.size[0]), int(self.size[1])
        xs = np.clip(np.stack([x0, x0 + 1]), 0, w - 1)
        ys = np.clip(np.stack([y0, y0 + 1]), 0, h - 1)
        out = np.zeros((len(uv), 3))
        owners = []
        for j, wy in ((0, 1.0 - fy), (1, fy)):
            for i, wx in ((0, 1.0 - fx), (1, fx)):
                out += (wx * wy)[:, None] * self.color[ys[j], xs[i]]
                owners.append(self.owner[ys[j], xs[i]])
        owners = np.stack(owners)
        return out, (owners != owners[:1]).any(axis=0)


class ImitatedMirror:
    """The floor's mirror as GL draws it, with MirrorRays' interface (mix, masks)."""

    def __init__(self, inner, frame, steps: int = MIRROR_STEPS):
        self.frame = frame
        self.floor = frame.draws[frame.mirror.floor]
        self.f0 = float(frame.mirror.reflectivity)
        self.plane = eye_plane(frame.view)
        self.steps = steps
        self.texture = MirrorTexture(inner, frame)
        self.projection = frame.projection
        self.unproject = np.linalg.inv(frame.projection)
        self.window = np.array([frame.width, frame.height], dtype=np.float64)
        self.records: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (x, y, uncertain)

    def _project(self, points: np.ndarray, w: float) -> tuple[np.ndarray, np.ndarray]:
        clip = np.c_[points, np.full(len(points), w)] @ self.projection.T
        return clip[:, :2] / np.where(clip[:, 3:] == 0.0, 1.0, clip[:, 3:]) * 0.5 + 0.5, clip[:, 3] > 0.0

    def lookup(self, P: np.ndarray, R: np.ndarray, x, y) -> np.ndarray:
        """mirror.glsl's refinements: where the mirror texture is read for each fragment."""
        t = self.texture
        start = (np.c_[x, y] + 0.5) / self.window
        uv = start.copy()
        active = np.ones(len(P), bool)
        for k in range(self.steps):
            tx, ty = t.texel(uv)
            z = t.depth[ty, tx]
            if k > 0:
                active &= z < 1.0
            ndc = np.c_[(np.c_[tx, ty] + 0.5) / t.size * 2.0 - 1.0, z * 2.0 - 1.0, np.ones(len(z))]
            q = ndc @ self.unproject.T
            q = mirror_points(q[:, :3] / q[:, 3:], self.plane)
            d = np.maximum(shading.dot(q - P, R), 0.0)
            near_uv, near_ok = self._project(mirror_points(P + d[:, None] * R, self.plane), 1.0)
            far_uv, far_ok = self._project(R - 2.0 * (R @ self.plane[:3])[:, None] * self.plane[:3], 0.0)
            hit = z < 1.0
            new = np.where(hit[:, None], near_uv, far_uv)
            ok = np.where(hit, near_ok, far_ok)
            new = np.where(ok[:, None], new, start)
            uv = np.where(active[:, None], new, uv)
        return uv

    def mix(self, renderer, lights, model, P, N, color, x, y) -> np.ndarray:
        V = shading.safe_normalize(-P, shading.VIEW_FALLBACK)
        R = reflected_rays(V, N, self.plane[:3])
        seen, unsure = self.texture.bilinear(self.lookup(P, R, x, y))
        self.records.append((x, y, unsure))
        F = schlick(self.f0, shading.dot(N, V))[:, None]
        return np.clip(color * (1.0 - F) + seen * F, 0.0, 1.0)

    def masks(self, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) bool, y up: the floor's pixels, and those whose read mixes objects."""
        floor = np.zeros((height, width), bool)
        unsure = np.zeros((height, width), bool)
        for x, y, mixed in self.records:
            floor[y, x] = True
            unsure[y, x] |= mixed
        return floor, unsure
