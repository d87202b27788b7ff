"""Rasterisation with GL's conventions, as llvmpipe applies them (measured: docs/accuracy.md).

- Window coordinates x_w = (x/w + 1) W/2, y_w = (y/w + 1) H/2, y up; pixel (i, j) has its
  centre at (i + 0.5, j + 0.5).
- Triangles are clipped in clip space against the viewport's four sides and the near and far
  planes, as Mesa's draw module does it for llvmpipe (which has no guard band): planes in
  order, new vertices interpolated from the end nearer the plane, the polygon drawn as a fan.
  The union is the same triangle, but the new vertices are snapped too, which moves the
  edges by up to 1/512 pixel near the viewport's border.
- Vertex positions are snapped to 1/256 pixel (round half to even) and edges are tested
  exactly, in integers, with the top-left rule: a sample exactly on an edge is covered when
  the edge is a left edge or a bottom edge (y up), after the triangle is turned
  counter-clockwise. Back faces (by the sign of the snapped area) are culled; zero-area
  triangles cover nothing.
- Samples: the pixel centre, and GL's standard 4x positions; a pixel's fragment is shaded
  once, at the pixel centre, for every triangle that covers any of its samples.
- Interpolation is perspective-correct, from the unsnapped vertices, in 2D homogeneous form
  (Olano and Greer 1997): c = M^-1 (x, y, 1) with M's columns (x_w w, y_w w, w) of the three
  vertices; the barycentrics are c / sum(c) and z_ndc = c . z_clip, everywhere on the plane
  (so helper pixels outside the triangle extrapolate, as in GL).
- Depth: window z in [0, 1], quantised to 24 bits, GL_LESS: the first drawn wins a tie, and
  a sample at the cleared value (1.0, stored as 2^24 - 1) is never drawn. GL's window z is
  float32, whose spacing below 1 is one 24-bit step, so whether it draws a sample within
  FAR_BAND steps of the clear is a matter of rounding: such a sample (the far plane's cut
  through a surface) makes its pixel a silhouette pixel, like a triangle's edge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SUBPIXEL = 256  # llvmpipe's fixed point: 8 bits below the pixel
SAMPLES_4 = ((0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875))  # glGetMultisamplefv, y up
PROBES = ((0.5, 0.5),) + SAMPLES_4  # probe 0: the pixel centre; probes 1-4: the 4x samples
DEPTH_MAX = (1 << 24) - 1  # also the cleared depth buffer's value (1.0)
# Steps below the clear within which GL draws a surface or not by float32 rounding: GL left out
# samples 0, 1 and 2 steps below it, never 3 or more (docs/accuracy.md); twice that, for margin.
FAR_BAND = 6
CHUNK = 1 << 22  # probe evaluations per vectorised step


@dataclass
class Triangles:
    """Every triangle of a frame, in drawing order (the index is the id that breaks depth ties)."""

    clip: np.ndarray  # (N, 3, 4) clip-space vertices
    front_ccw: np.ndarray  # (N,) bool: front faces are counter-clockwise (False for mirroring transforms)

    def __len__(self) -> int:
        return len(self.clip)


def homogeneous_window(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """(..., 3) columns (x_w w, y_w w, w): window coordinates before the division by w."""
    x, y, w = clip[..., 0], clip[..., 1], clip[..., 3]
    return np.stack([(x + w) * (width / 2.0), (y + w) * (height / 2.0), w], axis=-1)


def interpolation_matrices(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """(N, 3, 3) M^-1 per triangle: c = M^-1 (x, y, 1) at window point (x, y). Rows are the
    cross products of the other two vertices over det(M), so a degenerate triangle gives
    infinities, never a linear-algebra error (it covers nothing)."""
    h = homogeneous_window(clip, width, height)
    v0, v1, v2 = h[:, 0], h[:, 1], h[:, 2]
    rows = np.stack([np.cross(v1, v2), np.cross(v2, v0), np.cross(v0, v1)], axis=1)
    det = np.einsum("ij,ij->i", v0, rows[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        return rows / det[:, None, None]


def plane_coordinates(minv: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """c = M^-1 (x, y, 1) for each row: (N, 3)."""
    return minv[:, :, 0] * x[:, None] + minv[:, :, 1] * y[:, None] + minv[:, :, 2]


def barycentrics(minv: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Perspective-correct barycentrics (N, 3) of window points on their triangles' planes."""
    c = plane_coordinates(minv, x, y)
    with np.errstate(divide="ignore", invalid="ignore"):
        return c / c.sum(axis=1, keepdims=True)


# The clip planes in llvmpipe's order (Mesa's draw module, which clips against the viewport
# itself: llvmpipe has no guard band): dp = plane . (x, y, z, w) >= 0 is inside.
CLIP_PLANES = np.array(
    [[-1, 0, 0, 1], [1, 0, 0, 1], [0, -1, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]], dtype=np.float64
)


def _clip_polygon(vertices: np.ndarray, planes: list[int], clip_planes: np.ndarray = CLIP_PLANES) -> list[np.ndarray]:
    """Sutherland-Hodgman in clip space, the way Mesa's draw module does it: planes in
    order, each new vertex interpolated from the end nearer the plane."""
    poly = list(vertices)
    for k in planes:
        plane = clip_planes[k]
        out = []
        prev, dp_prev = poly[0], float(plane @ poly[0])
        for vert in poly[1:] + poly[:1]:
            dp = float(plane @ vert)
            if dp_prev >= 0.0:
                out.append(prev)
                crossing = dp < 0.0
            else:
                crossing = not dp < 0.0
            if crossing:
                denom = dp - dp_prev
                going_out = dp < 0.0
                if (-dp < dp_prev) if going_out else not (-dp_prev < dp):
                    out.append(vert + (dp / denom) * (prev - vert))
                else:
                    out.append(prev + (-dp_prev / denom) * (vert - prev))
            prev, dp_prev = vert, dp
        poly = out
        if len(poly) < 3:
            return []
    return poly


def _snap(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """Window positions in integer 1/256 pixels, (..., 2) int64."""
    w = clip[..., 3]
    x = (clip[..., 0] / w + 1.0) * (width / 2.0)
    y = (clip[..., 1] / w + 1.0) * (height / 2.0)
    return np.round(np.stack([x, y], axis=-1) * SUBPIXEL).astype(np.int64)


def coverage_triangles(
    tris: Triangles, width: int, height: int, clip_planes: np.ndarray = CLIP_PLANES
) -> tuple[np.ndarray, np.ndarray]:
    """The triangles the rasteriser tests: (ids (M,), snapped CCW vertices (M, 3, 2) int64),
    front faces only, near/far-clipped ones as fans sharing their triangle's id."""
    clip = tris.clip
    outside = np.einsum("tvc,pc->tvp", clip, clip_planes) < 0.0  # (N, 3, 6)
    masks = outside.any(axis=1)
    whole = ~masks.any(axis=1)
    gone = outside.all(axis=1).any(axis=1)
    ids = [np.nonzero(whole)[0]]
    snapped = [_snap(clip[whole], width, height)]
    for t in np.nonzero(~whole & ~gone)[0]:
        poly = _clip_polygon(clip[t], [k for k in range(len(clip_planes)) if masks[t, k]], clip_planes)
        if poly:
            fan = np.array([[poly[i - 1], poly[i], poly[0]] for i in range(2, len(poly))])  # Mesa's emit_poly
            ids.append(np.full(len(fan), t))
            snapped.append(_snap(fan, width, height))
    ids, v = np.concatenate(ids), np.concatenate(snapped) if snapped else np.zeros((0, 3, 2), np.int64)
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    front = np.where(tris.front_ccw[ids], area > 0, area < 0)
    ids, v, area = ids[front], v[front], area[front]
    ccw = v.copy()
    ccw[area < 0, 1], ccw[area < 0, 2] = v[area < 0, 2], v[area < 0, 1]
    return ids, ccw


def _edge_inside(ax, ay, bx, by, px, py):
    """Edge a->b of a CCW triangle: strictly inside, or on a left or bottom edge (top-left rule, y up)."""
    dx, dy = bx - ax, by - ay
    e = dx * (py - ay) - dy * (px - ax)
    top_left = (dy < 0) | ((dy == 0) & (dx > 0))
    return (e > 0) | ((e == 0) & top_left)


def rasterise(ids: np.ndarray, v: np.ndarray, width: int, height: int, probes=PROBES):
    """Covered probes: (triangle ids, pixel x, pixel y, probe index), each an int64 array.
    Triangles are grouped by bounding-box size and tested in vectorised blocks."""
    offsets = np.round(np.array(probes) * SUBPIXEL).astype(np.int64)  # (P, 2)
    lo = np.clip(v.min(axis=1) // SUBPIXEL, 0, [width - 1, height - 1])
    hi = np.clip(v.max(axis=1) // SUBPIXEL, 0, [width - 1, height - 1])
    onscreen = (v.max(axis=1) >= 0).all(axis=1) & (v.min(axis=1) < [width * SUBPIXEL, height * SUBPIXEL]).all(axis=1)
    size = hi - lo + 1
    classes = 1 << np.ceil(np.log2(np.maximum(size, 1))).astype(np.int64)
    out = [[], [], [], []]
    keys = classes[:, 0] * (1 << 20) + classes[:, 1]
    for key in np.unique(keys[onscreen]):
        members = np.nonzero(onscreen & (keys == key))[0]
        bw, bh = int(key >> 20), int(key & ((1 << 20) - 1))
        step = max(1, CHUNK // (bw * bh * len(offsets)))
        for start in range(0, len(members), step):
            m = members[start : start + step]
            px = lo[m, 0, None, None] + np.arange(bw)[None, None, :]  # (T, 1, bw)
            py = lo[m, 1, None, None] + np.arange(bh)[None, :, None]  # (T, bh, 1)
            valid = (px <= hi[m, 0, None, None]) & (py <= hi[m, 1, None, None])  # (T, bh, bw)
            sx = px[..., None] * SUBPIXEL + offsets[:, 0]  # (T, 1, bw, P)
            sy = py[..., None] * SUBPIXEL + offsets[:, 1]  # (T, bh, 1, P)
            covered = np.repeat(valid[..., None], len(offsets), axis=-1)
            for k in range(3):
                a, b = v[m, k], v[m, (k + 1) % 3]
                shape = (-1, 1, 1, 1)
                covered &= _edge_inside(
                    a[:, 0].reshape(shape),
                    a[:, 1].reshape(shape),
                    b[:, 0].reshape(shape),
                    b[:, 1].reshape(shape),
                    sx,
                    sy,
                )
            t, j, i, p = np.nonzero(covered)
            out[0].append(ids[m][t])
            out[1].append(lo[m[t], 0] + i)
            out[2].append(lo[m[t], 1] + j)
            out[3].append(p)
    if not out[0]:
        return tuple(np.zeros(0, np.int64) for _ in range(4))
    return tuple(np.concatenate(a).astype(np.int64) for a in out)


def window_depth(tris: Triangles, minv: np.ndarray, ids, x, y) -> np.ndarray:
    """Window z in [0, 1] of triangles `ids` at window points (x, y): affine in the window."""
    c = plane_coordinates(minv[ids], x, y)
    z_ndc = np.einsum("ij,ij->i", c, tris.clip[ids, :, 2])
    return np.clip(0.5 * z_ndc + 0.5, 0.0, 1.0)


def visible(tris: Triangles, minv: np.ndarray, width: int, height: int, probes=PROBES) -> np.ndarray:
    """The triangle seen at every probe, (H, W, P) int64, -1 for none (visibility's first half)."""
    return visibility(tris, minv, width, height, probes)[0]


def visibility(tris: Triangles, minv: np.ndarray, width: int, height: int, probes=PROBES):
    """(seen, at_far): the triangle seen at every probe, (H, W, P) int64, -1 for none: the
    nearest by 24-bit depth, the first drawn on a tie (GL_LESS), none where the nearest is at
    the cleared depth; and (H, W, P) bool, where the nearest surface lies within FAR_BAND
    steps of the clear, on either side of the far plane, so that GL may draw it or not."""
    ids, v = coverage_triangles(tris, width, height)
    t, px, py, p = rasterise(ids, v, width, height, probes)
    offsets = np.array(probes)
    z = window_depth(tris, minv, t, px + offsets[p, 0], py + offsets[p, 1])
    zq = np.round(z * DEPTH_MAX).astype(np.int64)
    key = (py * width + px) * len(probes) + p
    order = np.lexsort((t, zq, key))
    key, t, zq = key[order], t[order], zq[order]
    first = np.ones(len(key), bool)
    first[1:] = key[1:] != key[:-1]
    seen = np.full(height * width * len(probes), -1, np.int64)
    seen[key[first]] = np.where(zq[first] < DEPTH_MAX, t[first], -1)
    # Where the far plane cuts a surface, GL's float32 clip may also put its cut up to FAR_BAND
    # steps further out: those triangles, clipped that far beyond it, cover the samples GL may
    # draw there (at the clear's depth, for the nearest-surface test below).
    cut = (np.einsum("tvc,c->tv", tris.clip, CLIP_PLANES[5]) < 0.0).any(axis=1)
    beyond = CLIP_PLANES.copy()
    beyond[5, 3] += 2.0 * FAR_BAND / DEPTH_MAX  # window z = 0.5 z_ndc + 0.5
    ids2, v2 = coverage_triangles(Triangles(tris.clip[cut], tris.front_ccw[cut]), width, height, beyond)
    _, px2, py2, p2 = rasterise(ids2, v2, width, height, probes)
    key = np.concatenate([key, (py2 * width + px2) * len(probes) + p2])
    zq = np.concatenate([zq, np.full(len(px2), DEPTH_MAX)])
    nearest = np.full(height * width * len(probes), DEPTH_MAX + 1, np.int64)
    np.minimum.at(nearest, key, zq)
    at_far = nearest.reshape(height, width, len(probes)) > DEPTH_MAX - FAR_BAND
    at_far &= nearest.reshape(height, width, len(probes)) <= DEPTH_MAX
    return seen.reshape(height, width, len(probes)), at_far
