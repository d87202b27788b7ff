"""Static meshes built from the map, split into chunks of cells: each chunk is a contiguous
range of the mesh's triangles with an axis-aligned box around it, so that a renderer can
draw only the chunks the camera can see (dodgeshade.frame.culling).

Both renderers take the drawing order from `chunk_order`, so the triangles that exact depth
ties depend on come in the same order in both. Pure numpy, no GL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dodgeshade.frame.culling import aabbs_in_frustum, clip_matrix, eye_distances, eye_position, frustum_planes
from dodgeshade.frame.description import swayed_box

# Cells per chunk side (docs/speed.md, "Culling and PNG encoding"): 2 x 2 blocks cull within a
# cell or two of the view for about 0.2 ms of CPU a frame; the renderer draws any set of
# chunks in one call, so small chunks cost no draw calls.
CHUNK_CELLS = 2
IDENTITY = np.eye(4)


@dataclass(frozen=True, eq=False)
class Chunks:
    """K chunks of one single-part mesh, in the mesh's triangle order."""

    first: np.ndarray  # (K,) int64: each chunk's first triangle
    count: np.ndarray  # (K,) int64: its number of triangles
    lo: np.ndarray  # (K, 3) float64: the box around its vertices, object space
    hi: np.ndarray  # (K, 3)
    sway_height: float = 0.0  # the highest y a vertex sways at (walls: 1); 0: never sways

    def __len__(self) -> int:
        return len(self.first)

    @property
    def triangles(self) -> int:
        return int(self.count.sum())

    def bounds(self, wobble: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The boxes widened by the party-mode sway (vertex_inputs.glsl: x and z move by at most
        |wobble| * y), so that a swaying chunk is never culled while a part of it shows."""
        return swayed_box(self.lo, self.hi, wobble, self.sway_height)


def cell_groups(cells, size: int = CHUNK_CELLS) -> list[list[tuple[int, int]]]:
    """Cells (row, column) grouped by the size x size block they fall in, blocks in reading
    order, each block's cells in their given order."""
    groups: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for r, c in cells:
        groups.setdefault((r // size, c // size), []).append((r, c))
    return [groups[key] for key in sorted(groups)]


def chunks_of(positions: np.ndarray, indices: np.ndarray, triangle_counts, sway_height: float = 0.0) -> Chunks:
    """Chunks over consecutive triangle ranges of the given lengths, boxed around their vertices."""
    count = np.asarray(triangle_counts, dtype=np.int64)
    first = np.cumsum(count) - count
    lo, hi = np.zeros((len(count), 3)), np.zeros((len(count), 3))
    for k, (f, n) in enumerate(zip(first, count)):
        corners = positions[indices[f : f + n].reshape(-1)]
        lo[k], hi[k] = corners.min(axis=0), corners.max(axis=0)
    return Chunks(first, count, lo, hi, sway_height)


def world_boxes(model: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boxes in object space through an affine model matrix: the box around each transformed box."""
    if np.array_equal(model, IDENTITY):
        return lo, hi
    centre, half = (lo + hi) * 0.5, (hi - lo) * 0.5
    m = np.asarray(model, dtype=np.float64)
    out_c = np.stack(
        [m[i, 0] * centre[:, 0] + m[i, 1] * centre[:, 1] + m[i, 2] * centre[:, 2] + m[i, 3] for i in range(3)], axis=1
    )
    out_h = np.stack(
        [abs(m[i, 0]) * half[:, 0] + abs(m[i, 1]) * half[:, 1] + abs(m[i, 2]) * half[:, 2] for i in range(3)], axis=1
    )
    return out_c - out_h, out_c + out_h


def chunk_order(
    chunks: Chunks,
    view: np.ndarray,
    projection: np.ndarray,
    models: np.ndarray,
    wobble: float = 0.0,
    nearest_first: bool = False,
):
    """(drawn, culled): the chunks that may show for any of the draw's instances, in index
    order (the map's order, by blocks) or, with `nearest_first`, nearest to the eye first (ties
    by index); and the others in index order. Nearest first cuts the samples shaded twice
    (1.02 per covered sample instead of 1.05 - 1.12) but was slower on llvmpipe, up to 1.2x in
    the top camera (docs/speed.md), so the renderers use index order. The GL renderer draws
    `drawn`; the reference renderer draws `drawn` then `culled` (they cover no sample), so
    culling wrongly would show as a difference between the two, not hide in both."""
    planes = frustum_planes(clip_matrix(projection, view))
    eye = eye_position(view)
    lo, hi = chunks.bounds(wobble)
    keep = np.zeros(len(chunks), dtype=bool)
    distance = np.full(len(chunks), np.inf)
    for model in models:
        wlo, whi = world_boxes(model, lo, hi)
        keep |= aabbs_in_frustum(planes, wlo, whi)
        distance = np.minimum(distance, eye_distances(eye, wlo, whi))
    index = np.arange(len(chunks))
    drawn = index[keep][np.lexsort((index[keep], distance[keep]))] if nearest_first else index[keep]
    return drawn, index[~keep]


def triangle_ranges(chunks: Chunks, order) -> list[tuple[int, int]]:
    """(first triangle, count) of the chunks in `order`, neighbours in the buffer merged."""
    ranges: list[tuple[int, int]] = []
    for k in order:
        f, n = int(chunks.first[k]), int(chunks.count[k])
        if ranges and ranges[-1][0] + ranges[-1][1] == f:
            ranges[-1] = (ranges[-1][0], ranges[-1][1] + n)
        else:
            ranges.append((f, n))
    return ranges


def triangle_permutation(chunks: Chunks, order) -> np.ndarray:
    """The mesh's triangle indices in the order of `order`'s chunks (each chunk's in its own order)."""
    order = np.asarray(order, dtype=np.int64)
    lengths, starts = chunks.count[order], chunks.first[order]
    before = np.cumsum(lengths) - lengths  # where each chunk starts in the result
    return np.arange(int(lengths.sum()), dtype=np.int64) + np.repeat(starts - before, lengths)
