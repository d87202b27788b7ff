"""The floor's planar mirror, exactly (docs/reflections.md): from each reflecting floor
fragment one float64 ray, reflected off its shading normal (the normal map's), to the first
triangle it meets (reference/bounce.py: every triangle but the floor's, as the colour pass
places them), shaded there with the frame's lights and shadows, seen along the ray, and mixed
into the floor's colour by Schlick's Fresnel term, as shaders/mirror.glsl mixes what GL's
mirror texture holds. A ray that meets nothing sees the background, and so does one whose
mirror image lies beyond the far plane (the eye's path unfolded: the frame's far plane clips the
mirror's image as it clips the scene).

The texture level of a reflected surface is the one its mirror image's pixel picks (the uv
footprint of the pixel's 2x2 quad on the mirrored triangle's plane, as GL's pass rasterises it):
a choice of filter, not of geometry."""

from __future__ import annotations

import numpy as np

from dodgeshade.frame.mirror import eye_plane
from dodgeshade.reference import raster, shading
from dodgeshade.reference.bounce import Targets, pixel_masks


def mirror_points(x: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Points (..., 3) mirrored in `plane` (n unit, d)."""
    return x - 2.0 * (x @ plane[:3] + plane[3])[..., None] * plane[:3]


def reflected_rays(V: np.ndarray, N: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Unit directions V (to the viewer) reflected off unit normals N; where that points into
    the floor (below the plane of unit normal `up`), mirrored back out of it (mirror.glsl)."""
    R = 2.0 * shading.dot(V, N)[:, None] * N - V
    below = R @ up
    return np.where((below < 0.0)[:, None], R - 2.0 * below[:, None] * up, R)


def schlick(f0: float, c: np.ndarray) -> np.ndarray:
    """F0 + (1 - F0) (1 - cos)^5, the cosine clamped to [0, 1]."""
    return f0 + (1.0 - f0) * (1.0 - np.clip(c, 0.0, 1.0)) ** 5


class MirrorRays:
    """One frame's reflected rays: its triangles (but the floor's) in eye space, each one's
    batch, and what is recorded of the floor's fragments (their pixels and what each ray met)."""

    def __init__(self, frame, batches):
        self.frame = frame
        self.floor = frame.draws[frame.mirror.floor]
        self.f0 = float(frame.mirror.reflectivity)
        self.plane = eye_plane(frame.view)
        self.background = np.asarray(frame.background, dtype=np.float64)
        self.targets = Targets(batches, [b for b, batch in enumerate(batches) if batch.draw is not self.floor])
        eye = self.targets.eye
        clip = np.concatenate([mirror_points(eye, self.plane), np.ones(eye.shape[:2] + (1,))], axis=2)
        self.minv = raster.interpolation_matrices(clip @ frame.projection.T, frame.width, frame.height)
        self.records: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (x, y, batch met or -1)

    def mix(self, renderer, lights, model, P, N, color, x, y) -> np.ndarray:
        """The floor's colour at eye points P (window pixels x, y) with shading normals N: its
        own `color` mixed with what the reflected rays see."""
        V = shading.safe_normalize(-P, shading.VIEW_FALLBACK)
        R = reflected_rays(V, N, self.plane[:3])
        tri, t, bary, met = self.targets.first_hits(P, R)
        far = self._beyond_far(P, V, t)
        tri, met = np.where(far, -1, tri), np.where(far, -1, met)

        def footprint_of(rows, b):
            """The uv footprint of the mirror image's pixel quad on the mirrored triangle."""
            corners = self.targets.batches[b].tris[self.targets.local[tri[rows]]]
            minv, px, py = self.minv[tri[rows]], x[rows], y[rows]

            def uv_at(qx, qy):
                bary = raster.barycentrics(minv, qx + 0.5, qy + 0.5)
                return np.einsum("nj,njk->nk", bary, self.targets.batches[b].vertex["uv"][corners])

            qx, qy = px & ~1, py & ~1
            return shading.footprint_log2(uv_at(qx + 1, py) - uv_at(qx, py), uv_at(px, qy + 1) - uv_at(px, qy))

        seen = self.targets.seen(renderer, lights, model, tri, bary, met, R, self.background, footprint_of)
        self.records.append((x, y, met))
        F = schlick(self.f0, shading.dot(N, V))[:, None]
        return np.clip(color * (1.0 - F) + seen * F, 0.0, 1.0)

    def _beyond_far(self, P, V, t) -> np.ndarray:
        """The rays whose unfolded path (eye to floor, on along the view ray by the reflected
        ray's length) ends beyond the far plane: the mirror's image lies there, which the frame's
        far plane clips as it clips the scene (and as GL's mirrored view clips its pass)."""
        hit = np.isfinite(t)
        image = P - np.where(hit, t, 0.0)[:, None] * V
        clip = image @ self.frame.projection[:, :3].T + self.frame.projection[:, 3]
        return hit & (clip[:, 2] > clip[:, 3])

    def masks(self, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) bool, y up: the pixels with a reflecting floor fragment, and the uncertain ones
        among them: their rays (or a 4-neighbour's) meet different objects, or some meet nothing
        (a reflected silhouette, which one pixel's shift moves)."""
        return pixel_masks(self.records, height, width)
