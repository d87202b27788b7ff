"""Ray queries against a frame's triangles, in float64 (the reference's shadow rays; the one
place a ray meets a triangle, for every kind of ray the reference traces).

A query has two steps, kept apart so that the answer never depends on the speed-up:

- **candidates**: for each ray, a superset of the triangles it can hit. `SunGrid` and
  `PointGrid` serve rays that share a direction (to the sun) or an end point (a point light):
  the triangles are projected along the rays onto a plane (the sun's) or onto the six faces of a
  cube around the light, binned on a grid, and a ray's candidates are the triangles binned in the
  cell its origin projects to. Each triangle's box is padded by `max_miss`, the farthest a pair
  that `hits` accepts can be from the exact line (below), so no triangle a ray hits is left out.
- **the decision**, `hits`: Moller-Trumbore in float64 for each (ray, triangle) pair, a hit
  counting for t in (t_lo, t_hi) and never on the ray's own triangle. A ray within KAPPA
  (relative) of parallel to a triangle's plane does not hit it: the triangle is seen edge-on and
  hides nothing, and that bound is what makes `max_miss` finite (for |det| >= KAPPA |e1| |e2|
  the barycentrics' rounding moves the hit by at most about 20 eps |o - v0| / KAPPA).

So the answer is the brute force's (every ray against every triangle with `hits`), pair by
pair; the grids only spare the pairs that cannot hit. A query for rays of no shared end point
(reflections) needs another source of candidates (a hierarchy of boxes, padded the same way)
and `hits` (with the nearest t kept, not any) as it is.
"""

from __future__ import annotations

import math

import numpy as np

KAPPA = 1e-9  # |det| below KAPPA |e1| |e2| (unit d): the ray lies along the triangle's plane, no hit
ULP = 2.0**-52
PAIR_STEP = 1 << 20  # (ray, triangle) pairs decided per vectorised step
SLAB_STEP = 1 << 17  # (ray, box) slab tests per vectorised step (a dozen float64 arrays of it at once)
MAX_CELLS = 256  # cells per grid side at most (so that a cell's index fits 16 bits)
MAX_ENTRIES = 1 << 20  # (cell, triangle) entries of one grid at most


class Triangles:
    """World-space triangles (T, 3, 3) with what `hits` needs of each."""

    def __init__(self, tris: np.ndarray):
        self.tris = np.ascontiguousarray(tris, dtype=np.float64)
        self.v0 = self.tris[:, 0]
        self.e1 = self.tris[:, 1] - self.v0
        self.e2 = self.tris[:, 2] - self.v0
        self.floor = KAPPA * np.sqrt(np.einsum("ij,ij->i", self.e1, self.e1) * np.einsum("ij,ij->i", self.e2, self.e2))
        self.lo, self.hi = self.tris.min(axis=1), self.tris.max(axis=1)

    def __len__(self) -> int:
        return len(self.tris)

    def reach(self, points: np.ndarray) -> float:
        """A bound on |o - v0| and on every coordinate, for rays starting at `points`."""
        lo = np.minimum(self.lo.min(axis=0), points.min(axis=0))
        hi = np.maximum(self.hi.max(axis=0), points.max(axis=0))
        return float(np.linalg.norm(hi - lo) + np.abs(np.r_[lo, hi]).max())


def max_miss(reach: float) -> float:
    """How far from the exact line a pair that `hits` accepts can lie, for |o - v0| and the
    coordinates within `reach`: rounding moves u and v by at most about 5 eps (|o - v0| + |e1|) /
    (KAPPA |e1|) each (|det| >= KAPPA |e1| |e2|), so the hit by 20 eps reach / KAPPA; 64 for margin
    (and the projections' own rounding)."""
    return 64.0 * ULP * reach / KAPPA


def intersect(c: Triangles, o, d, tri):
    """Moller-Trumbore, written out per component, for ray pairs k (origin o[k], unit direction
    d[k]) and triangles tri[k]: (inside, t, u, v), `inside` where the line meets the triangle
    (not edge-on, barycentrics u, v >= 0 with u + v <= 1) at parameter t."""
    v0, e1, e2 = c.v0[tri], c.e1[tri], c.e2[tri]
    px = d[:, 1] * e2[:, 2] - d[:, 2] * e2[:, 1]
    py = d[:, 2] * e2[:, 0] - d[:, 0] * e2[:, 2]
    pz = d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]
    det = e1[:, 0] * px + e1[:, 1] * py + e1[:, 2] * pz
    ok = np.abs(det) > c.floor[tri]
    inv = 1.0 / np.where(ok, det, 1.0)
    tx, ty, tz = o[:, 0] - v0[:, 0], o[:, 1] - v0[:, 1], o[:, 2] - v0[:, 2]
    u = (tx * px + ty * py + tz * pz) * inv
    qx = ty * e1[:, 2] - tz * e1[:, 1]
    qy = tz * e1[:, 0] - tx * e1[:, 2]
    qz = tx * e1[:, 1] - ty * e1[:, 0]
    v = (d[:, 0] * qx + d[:, 1] * qy + d[:, 2] * qz) * inv
    t = (e2[:, 0] * qx + e2[:, 1] * qy + e2[:, 2] * qz) * inv
    return ok & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0), t, u, v


def hits(c: Triangles, o, d, tri, t_lo, t_hi, skip) -> np.ndarray:
    """(P,) bool: does ray pair k (origin o[k], unit direction d[k]) hit triangle tri[k] at
    t in (t_lo[k], t_hi[k]), tri[k] not being skip[k]? (`intersect`.)"""
    inside, t, _, _ = intersect(c, o, d, tri)
    return inside & (t > t_lo) & (t < t_hi) & (tri != skip)


CLUSTER = 32  # triangles per box of `nearest`'s candidates (consecutive ones: meshes are built cell by cell)


def cluster_pairs(c: Triangles, o, d, t_lo):
    """(ray, triangle) candidate pairs for rays o + t d, t > t_lo, at most PAIR_STEP at a time
    (so memory stays bounded whatever the number of rays): the triangles of every box of
    CLUSTER consecutive triangles, padded by `max_miss`, whose slab test the ray passes (so no
    pair `intersect` accepts is left out)."""
    n = len(c)
    starts = np.arange(0, n, CLUSTER)
    pad = max_miss(c.reach(o)) + 1e-12
    lo = np.minimum.reduceat(c.lo, starts, axis=0) - pad
    hi = np.maximum.reduceat(c.hi, starts, axis=0) + pad
    step = max(1, SLAB_STEP // len(starts))
    with np.errstate(divide="ignore", invalid="ignore"):
        for s in range(0, len(o), step):
            oo, dd = o[s : s + step, None, :], d[s : s + step, None, :]
            t1, t2 = (lo[None] - oo) / dd, (hi[None] - oo) / dd
            parallel = dd == 0.0  # such an axis: inside the slab or never
            inside = (oo >= lo[None]) & (oo <= hi[None])
            near = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)).max(axis=2)
            far = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)).min(axis=2)
            hit_r, hit_b = np.nonzero(far >= np.maximum(near, t_lo[s : s + step, None]))
            for h in range(0, len(hit_r), max(1, PAIR_STEP // CLUSTER)):  # each box expands to CLUSTER pairs
                r, b = hit_r[h : h + PAIR_STEP // CLUSTER] + s, hit_b[h : h + PAIR_STEP // CLUSTER]
                size = np.minimum(starts[b] + CLUSTER, n) - starts[b]
                k = np.arange(int(size.sum())) - np.repeat(np.cumsum(size) - size, size)
                yield np.repeat(r, size), np.repeat(starts[b], size) + k


def nearest(c: Triangles, o, d, t_lo) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The first triangle each ray o + t d (unit d) meets at t > t_lo: (triangle or -1, t or
    inf, barycentrics (N, 3) of its corners), decided by `intersect` for every candidate pair of
    `cluster_pairs`, the lower triangle index on a tie: the brute force's answer. For rays of
    no shared end point (reflections)."""
    best_t = np.full(len(o), np.inf)
    best = np.full(len(o), -1, np.int64)
    bary = np.zeros((len(o), 3))
    if len(c) == 0 or len(o) == 0:
        return best, best_t, bary
    for r, k in cluster_pairs(c, o, d, t_lo):
        inside, t, u, v = intersect(c, o[r], d[r], k)
        ok = inside & (t > t_lo[r])
        r, k, t, u, v = r[ok], k[ok], t[ok], u[ok], v[ok]
        # per ray, the least (t, triangle) of this step, then kept if better than the best so far
        order = np.lexsort((k, t, r))
        first = np.ones(len(order), bool)
        first[1:] = r[order][1:] != r[order][:-1]
        pick = order[first]
        rr = r[pick]
        better = (t[pick] < best_t[rr]) | ((t[pick] == best_t[rr]) & (k[pick] < best[rr]))
        pick, rr = pick[better], rr[better]
        best[rr], best_t[rr] = k[pick], t[pick]
        bary[rr] = np.stack([1.0 - u[pick] - v[pick], u[pick], v[pick]], axis=1)
    return best, best_t, bary


class Bins:
    """2D boxes (of triangles' projections) binned on a size x size grid over [lo, hi]^2;
    `pairs(q)` gives, for points q, (point, triangle) pairs of the boxes binned in their cells."""

    def __init__(self, box_lo: np.ndarray, box_hi: np.ndarray, ids: np.ndarray, lo: np.ndarray, hi: np.ndarray):
        self.lo, self.hi = lo, hi
        self.ids, self.box_lo, self.box_hi = ids, box_lo, box_hi
        extent = float(np.max(hi - lo))
        typical = float(np.median(np.max(box_hi - box_lo, axis=1))) if len(ids) else extent
        self.size = int(min(MAX_CELLS, max(1, math.ceil(extent / max(typical, 1e-300)))))
        while True:  # cells about a typical box wide, but no more entries than MAX_ENTRIES allows
            self.scale = self.size / np.maximum(hi - lo, 1e-300)
            c0, c1 = self._cells(box_lo), self._cells(box_hi)
            nx, ny = c1[:, 0] - c0[:, 0] + 1, c1[:, 1] - c0[:, 1] + 1
            n = nx * ny
            if self.size == 1 or int(n.sum()) <= MAX_ENTRIES:
                break
            self.size = max(1, self.size // 2)
        owner = np.repeat(np.arange(len(ids)), n)
        k = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        cell = (c0[owner, 1] + k // nx[owner]) * self.size + c0[owner, 0] + k % nx[owner]
        order = np.argsort(cell.astype(np.uint16), kind="stable")  # 16-bit keys: a radix sort
        self.tri = ids[owner[order]]
        self.count = np.bincount(cell, minlength=self.size * self.size)
        self.first = np.cumsum(self.count) - self.count

    def box(self, tri: int) -> tuple[np.ndarray, np.ndarray]:
        """The padded box triangle `tri` was binned by."""
        k = int(np.searchsorted(self.ids, tri))
        return self.box_lo[k], self.box_hi[k]

    def _cells(self, q: np.ndarray) -> np.ndarray:
        return np.clip(np.floor((q - self.lo) * self.scale), 0, self.size - 1).astype(np.int64)

    def pairs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self._cells(q)
        cell = c[:, 1] * self.size + c[:, 0]
        n = self.count[cell]
        point = np.repeat(np.arange(len(q)), n)
        k = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        return point, self.tri[np.repeat(self.first[cell], n) + k]


def _decide(c: Triangles, o, d, t_lo, t_hi, skip, point, tri) -> np.ndarray:
    """(N,) bool: any of ray `point[k]`'s candidate pairs `tri[k]` hits."""
    hit = np.zeros(len(o), bool)
    for s in range(0, len(point), PAIR_STEP):
        r, t = point[s : s + PAIR_STEP], tri[s : s + PAIR_STEP]
        ok = hits(c, o[r], d[r], t, t_lo[r], t_hi[r], skip[r])
        hit[r[ok]] = True
    return hit


def _basis(direction: np.ndarray) -> np.ndarray:
    """Two unit vectors orthogonal to the unit `direction` and to each other, as rows."""
    a = np.cross(direction, (1.0, 0.0, 0.0) if abs(direction[0]) < 0.9 else (0.0, 1.0, 0.0))
    a /= np.linalg.norm(a)
    return np.stack([a, np.cross(direction, a)])


class SunGrid:
    """Candidates of rays along one direction: the triangles projected onto the plane across it."""

    def __init__(self, c: Triangles, direction, reach: float):
        self.reach = reach
        self.direction = np.asarray(direction, dtype=np.float64)
        self.basis = _basis(self.direction)
        self.pad = pad = max_miss(reach)
        self.ahead = (c.tris @ self.direction).max(axis=1) + pad  # no hit of a ray starting farther along
        proj = c.tris @ self.basis.T  # (T, 3, 2)
        lo, hi = proj.min(axis=1) - pad, proj.max(axis=1) + pad
        ids = np.arange(len(c))
        # over the triangles' own extent: an origin outside it falls in an edge cell, whose
        # triangles are its candidates (more than it needs, never fewer)
        self.bins = Bins(lo, hi, ids, lo.min(axis=0), hi.max(axis=0))

    def coordinates(self, origins: np.ndarray) -> np.ndarray:
        return origins @ self.basis.T

    def pairs(self, origins: np.ndarray):
        ray, tri = self.bins.pairs(self.coordinates(origins))
        keep = self.ahead[tri] > (origins @ self.direction)[ray]
        return ray[keep], tri[keep]


# The cube faces' axes as (axis index, sign), in frame.shadows.CUBE_FACES's order.
FACES = ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0))
CLIP = 1e-12  # the clip plane's distance from the light along a face's axis (hits nearer are excluded)


def face_coordinates(v: np.ndarray, axis: int, sign: float) -> np.ndarray:
    """Directions v (..., 3), in front of a cube face, as coordinates on it (the face at 1)."""
    m = sign * v[..., axis]
    return np.stack([v[..., (axis + 1) % 3] / m, v[..., (axis + 2) % 3] / m], axis=-1)


class PointGrid:
    """Candidates of rays ending at one point (a light): the triangles projected from it onto the
    six faces of a cube around it, each triangle clipped to the half-space in front of a face."""

    def __init__(self, c: Triangles, light, reach: float):
        self.reach = reach
        self.light = np.asarray(light, dtype=np.float64)
        pad = max_miss(reach)
        # A hit at distance r from the light lies at least r / sqrt(3) along the face's axis, and
        # a triangle's points at least its box's distance from the light: the pad in face units.
        gap = np.linalg.norm(np.maximum(np.maximum(c.lo - self.light, self.light - c.hi), 0.0), axis=1)
        self.gap = gap - pad  # no hit of a ray starting nearer the light than its triangle
        self.v = c.tris - self.light  # (T, 3, 3)
        self.pad_face = pad * math.sqrt(3.0) / np.maximum(gap, CLIP)
        self.faces: dict[int, Bins] = {}  # made when a ray first looks up the face

    def face(self, f: int) -> Bins:
        """Face f's bins: each triangle clipped to the half-space in front of the face (along
        its axis from the light at least CLIP), its corners projected, their box padded."""
        if f in self.faces:
            return self.faces[f]
        axis, sign = FACES[f]
        v, pad_face = self.v, self.pad_face
        along = sign * v[..., axis]  # (T, 3)
        front = along >= CLIP
        seen = front.any(axis=1)
        points, valid = [v], [front]
        for i, j in ((0, 1), (1, 2), (2, 0)):  # where an edge crosses the clip plane
            a, b = along[:, i], along[:, j]
            cross = (a < CLIP) != (b < CLIP)
            w = np.where(cross, (CLIP - a) / np.where(cross, b - a, 1.0), 0.0)
            x = v[:, i] + w[:, None] * (v[:, j] - v[:, i])
            x[:, axis] = sign * np.maximum(sign * x[:, axis], CLIP)
            points.append(x[:, None])
            valid.append(cross[:, None])
        ids = np.nonzero(seen)[0]
        p = np.concatenate(points, axis=1)[ids]  # (T', 6, 3): the clipped polygon's corners among them
        ok = np.concatenate(valid, axis=1)[ids]
        safe = np.where(ok[..., None], p, np.where(np.arange(3) == axis, sign, 0.0))
        uv = np.clip(face_coordinates(safe, axis, sign), -2.0, 2.0)
        lo = np.where(ok[..., None], uv, np.inf).min(axis=1) - pad_face[ids, None]
        hi = np.where(ok[..., None], uv, -np.inf).max(axis=1) + pad_face[ids, None]
        square = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
        self.faces[f] = Bins(np.maximum(lo, -1.0), np.minimum(hi, 1.0), ids, *square)
        return self.faces[f]

    def pairs(self, origins: np.ndarray):
        """(ray, triangle) candidates; each ray on the face of the major axis of its direction
        from the light (any face that holds the direction would do: every triangle is binned on
        each face it has a part in front of)."""
        v = origins - self.light
        a = np.abs(v)
        axis = np.where((a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0, np.where(a[:, 1] >= a[:, 2], 1, 2))
        negative = v[np.arange(len(v)), axis] < 0.0
        face = 2 * axis + negative
        rays, tris = [], []
        for f, (ax, sign) in enumerate(FACES):
            rows = np.nonzero((face == f) & (a[np.arange(len(v)), axis] > 0.0))[0]
            if len(rows):
                r, t = self.face(f).pairs(np.clip(face_coordinates(v[rows], ax, sign), -1.0, 1.0))
                rays.append(rows[r])
                tris.append(t)
        if not rays:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        ray, tri = np.concatenate(rays), np.concatenate(tris)
        keep = self.gap[tri] < np.sqrt(np.einsum("ij,ij->i", v, v))[ray]
        return ray[keep], tri[keep]


class RayScene:
    """A frame's triangles and the grids of its lights, made on a light's first query (and made
    again should later rays start farther out than the pads allowed for)."""

    def __init__(self, tris: np.ndarray, origins_near=None):
        """`origins_near`: points whose hull holds every ray origin to come, if known (the
        frame's visible region), so that each light's grid is made once."""
        self.triangles = Triangles(tris)
        self._grids: dict = {}
        self._known = None if origins_near is None else np.asarray(origins_near, dtype=np.float64).reshape(-1, 3)

    def _grid(self, kind, key: tuple, o: np.ndarray):
        reach = self.triangles.reach(o if self._known is None else np.concatenate([o, self._known]))
        grid = self._grids.get((kind, key))
        if grid is None or grid.reach < reach:
            grid = self._grids[kind, key] = kind(self.triangles, np.array(key), 2.0 * reach)
        return grid

    def occluded(self, o, d, t_lo, t_hi, skip, towards=None, along=None) -> np.ndarray:
        """(N,) bool: do rays o + t d (unit d), t in (t_lo, t_hi), hit a triangle other than
        `skip`? Rays towards one point (`towards`: a point light) or along one direction
        (`along`: the sun's) take their candidates from its grid; the decision is `hits`'."""
        if len(self.triangles) == 0 or len(o) == 0:
            return np.zeros(len(o), bool)
        if towards is not None:
            grid = self._grid(PointGrid, tuple(float(x) for x in towards), o)
        else:
            grid = self._grid(SunGrid, tuple(float(x) for x in along), o)
        point, tri = grid.pairs(o)
        other = tri != skip[point]  # a ray's own triangle, often its most common candidate
        return _decide(self.triangles, o, d, t_lo, t_hi, skip, point[other], tri[other])
