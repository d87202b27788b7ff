"""One bounce of float64 rays, shared by the floor's mirror (mirror.py) and the curved
surfaces (curved.py), docs/reflections.md: some of the frame's triangles in eye space, the
first one a ray meets among them (reference/rays.py: nearest), that surface shaded there with
its own colour (its lit program, the frame's lights and shadows), seen along the ray; the
background where a ray meets nothing. And the uncertain pixels: where neighbouring rays tell
different stories."""

from __future__ import annotations

import numpy as np

from dodgeshade.reference import shading
from dodgeshade.reference.rays import Triangles, nearest

EPS = 1e-9  # relative: a bounced ray's self-intersection margin (as a shadow ray's)


class Targets:
    """The triangles of batches `chosen` (indices into `batches`) in eye space: each one's
    batch (`owner`) and index within it (`local`)."""

    def __init__(self, batches, chosen):
        chosen = list(chosen)
        tris = [batches[b].vertex["eye"][batches[b].tris] for b in chosen]
        self.batches = batches
        self.owner = np.repeat(np.array(chosen, np.int64), [len(t) for t in tris])
        self.local = np.concatenate([np.arange(len(t)) for t in tris]) if tris else np.zeros(0, np.int64)
        self.eye = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
        self.triangles = Triangles(self.eye)

    def first_hits(self, o: np.ndarray, d: np.ndarray):
        """(triangle or -1, t, barycentrics, batch met or -1) of rays o + t d (unit d), t past
        the margin EPS (relative to |o|, at least 1)."""
        scale = np.maximum(1.0, np.sqrt(shading.dot(o, o)))
        tri, t, bary = nearest(self.triangles, o, d, EPS * scale)
        return tri, t, bary, np.where(tri >= 0, self.owner[np.maximum(tri, 0)], -1)

    def interpolate(self, name: str, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """Vertex output `name` (3 wide) of triangles `tri` (>= 0) at barycentrics `bary`."""
        out = np.zeros((len(tri), 3))
        for b in np.unique(self.owner[tri]):
            rows = np.nonzero(self.owner[tri] == b)[0]
            batch = self.batches[b]
            out[rows] = np.einsum("nj,njk->nk", bary[rows], batch.vertex[name][batch.tris[self.local[tri[rows]]]])
        return out

    def seen(self, renderer, lights, model, tri, bary, met, d, background, footprint_of) -> np.ndarray:
        """(N, 3) colours the rays of direction d show: at each hit (`first_hits`) the surface
        met, shaded by `renderer._shade_at` seen along the ray (V = -d); `footprint_of(rows, b)`
        gives the uv footprints (log2) of rows `rows` on batch b (its normal and colour maps'
        level); the background where a ray met nothing."""
        seen = np.tile(np.asarray(background, dtype=np.float64), (len(d), 1))
        for b in np.unique(met[met >= 0]):
            rows = np.nonzero(met == b)[0]
            batch = self.batches[b]
            local = self.local[tri[rows]]
            corners = batch.tris[local]

            def at(name, corners=corners, weights=bary[rows], batch=batch):
                return np.einsum("nj,njk->nk", weights, batch.vertex[name][corners])

            def footprint(rows=rows, b=b):
                return footprint_of(rows, b)

            seen[rows] = renderer._shade_at(lights, model, batch, local, at, footprint, -d[rows])[0]
        return seen


def pixel_masks(records, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) bool, y up, from `records` [(x, y, key)] (one key per fragment, what its rays met):
    the pixels with a recorded fragment, and the uncertain ones among them, whose fragments' keys
    differ or differ from a recorded 4-neighbour's."""
    first = np.full((height, width), -2, np.int64)
    mixed = np.zeros((height, width), bool)
    for x, y, key in records:
        seen = first[y, x]
        mixed[y, x] |= (seen != -2) & (seen != key)
        first[y, x] = key
    recorded = first != -2
    uncertain = mixed.copy()
    dy = (first[1:] != first[:-1]) & recorded[1:] & recorded[:-1]
    dx = (first[:, 1:] != first[:, :-1]) & recorded[:, 1:] & recorded[:, :-1]
    uncertain[1:] |= dy
    uncertain[:-1] |= dy
    uncertain[:, 1:] |= dx
    uncertain[:, :-1] |= dx
    return recorded, uncertain & recorded
