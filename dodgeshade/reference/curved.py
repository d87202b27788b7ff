"""Curved reflectors and refractors, exactly (docs/reflections.md, "Chrome and glass"): the
player and enemy instances whose material reflects or lets light through, drawn by a lit
method that reflects. From each of their fragments, in float64 and eye space:

- the reflected ray R = 2 (N.V) N - V to what it meets (reference/bounce.py, every triangle of
  the frame but the instance's own), mixed into the surface's own colour c by Schlick's term of
  the material's F0 (`reflectivity`);
- with `transparency` T > 0, the ray refracted into the body at index `ior` (Snell), through
  the instance's own triangles (interpolated normals; a total internal reflection turns it back
  inside, at most MAX_INSIDE segments, then it brings black), refracted out and on to what it
  meets, weighed against R's by the exact dielectric Fresnel reflectance of the entry.

colour = (1 - T) mix(c, seen(R), Fs) + T (Fd seen(R) + (1 - Fd) seen(out)), clamped to [0, 1].

A surface met by any of these rays shows its own colour (one bounce). The texture level there
is the uv footprint of the pixel's 2x2 quad: the quad's neighbouring rays (from the same
triangle's plane at the neighbouring pixel centres, following the same triangles' planes
inside) laid on the plane of the triangle met: a choice of filter, and the one that makes a
glass of index 1 vanish exactly."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dodgeshade.reference import shading
from dodgeshade.reference.bounce import Targets, pixel_masks
from dodgeshade.reference.mirror import schlick
from dodgeshade.reference.rays import intersect

MAX_INSIDE = 3  # segments a refracted ray may travel inside its body (total internal reflections + 1)
REFLECTING_METHODS = ("phong", "normalmap")  # the lit methods that reflect (flat does not)
ARENA_MESHES = ("walls", "floor")  # planar: never curved (the floor's mirror is frame/mirror.py's)

# how a refracted ray's inside path ended (part of a fragment's record)
LEFT, MISSED, TRAPPED = 0, 1, 2


def curved_instances(frame) -> tuple[tuple[int, int], ...]:
    """(draw index, instance) of each curved surface of `frame`: an instance of a lit draw
    that reflects (phong, normalmap), not the arena's, whose material reflects or lets light
    through."""
    return tuple(
        (i, k)
        for i, d in enumerate(frame.draws)
        if d.method in REFLECTING_METHODS and d.mesh not in ARENA_MESHES
        for k, m in enumerate(d.materials)
        if m.reflectivity > 0.0 or m.transparency > 0.0
    )


def dielectric_fresnel(cos_i: np.ndarray, n: float) -> np.ndarray:
    """The unpolarised reflectance (mean of s and p) of light from index 1 onto index n >= 1
    at incidence cosines `cos_i` (clamped to [0, 1]); 0 at every angle when n = 1."""
    c = np.clip(cos_i, 0.0, 1.0)
    g = np.sqrt(n * n - 1.0 + c * c)  # n cos(refracted): exactly c at n = 1, so nothing is reflected there
    s_num, s_den = c - g, c + g
    p_num, p_den = n * n * c - g, n * n * c + g
    with np.errstate(divide="ignore", invalid="ignore"):
        rs = np.where(s_den > 0.0, (s_num / s_den) ** 2, 0.0)
        rp = np.where(p_den > 0.0, (p_num / p_den) ** 2, 0.0)
    return 0.5 * (rs + rp)


def facing(N: np.ndarray, D: np.ndarray) -> np.ndarray:
    """N turned to face against the incident directions D (N.D <= 0), as faceforward does."""
    return np.where((shading.dot(N, D) > 0.0)[:, None], -N, N)


def refract(D: np.ndarray, N: np.ndarray, eta) -> tuple[np.ndarray, np.ndarray]:
    """GLSL's refract of unit incident directions D at unit normals N turned against them
    (`facing`), eta = n1 / n2: (directions, ok); not ok (zero direction) at a total internal
    reflection. At eta 1 the direction is D itself, bit for bit."""
    N = facing(N, D)
    c = shading.dot(N, D)
    k = 1.0 - eta * eta * (1.0 - c * c)
    ok = k >= 0.0
    T = eta * D - (eta * c + np.sqrt(np.where(ok, k, 0.0)))[:, None] * N
    return np.where(ok[:, None], T, 0.0), ok


def reflect(D: np.ndarray, N: np.ndarray) -> np.ndarray:
    """GLSL's reflect: D - 2 (N.D) N."""
    return D - 2.0 * shading.dot(N, D)[:, None] * N


class InsidePath(NamedTuple):
    """Refracted rays' paths through their own body (`inside_path`)."""

    origins: np.ndarray  # (N, 3) where each leaves
    directions: np.ndarray  # (N, 3) the leaving direction (of a trapped ray: its last, unused)
    segments: np.ndarray  # (N,) segments travelled inside (0 for one that met no own triangle)
    end: np.ndarray  # (N,) LEFT, MISSED or TRAPPED
    quad_origins: list  # per quad neighbour: the same for the neighbouring rays following it
    quad_directions: list


def inside_path(own: Targets, P, V, N, ior: float, quad=()) -> InsidePath:
    """Rays refracted at points P (to the eye V, unit normals N, from index 1 into `ior`)
    through the triangles `own` (interpolated normals): out where a refraction succeeds, turned
    back by each total internal reflection, TRAPPED after MAX_INSIDE segments; one that meets
    no own triangle leaves at once, unbent further (MISSED). `quad`: (P, V, N) of neighbouring
    rays that follow the same triangles' planes (their footprints)."""
    o, d = P.copy(), refract(-V, N, 1.0 / ior)[0]
    qo = [q[0].copy() for q in quad]
    qd = [refract(-v, n, 1.0 / ior)[0] for _, v, n in quad]
    out_o, out_d = o.copy(), d.copy()
    q_out_o, q_out_d = [a.copy() for a in qo], [a.copy() for a in qd]
    segments = np.zeros(len(P), np.int64)
    end = np.full(len(P), TRAPPED, np.int64)
    alive = np.arange(len(P))
    for step in range(MAX_INSIDE):
        tri, t, bary, _ = own.first_hits(o[alive], d[alive])
        missed = tri < 0
        gone = alive[missed]  # an open mesh or a grazing entry: it leaves at once, as if thin
        end[gone], out_o[gone], out_d[gone] = MISSED, o[gone], d[gone]
        for k in range(len(quad)):
            q_out_o[k][gone], q_out_d[k][gone] = qo[k][gone], qd[k][gone]
        alive, tri, t, bary = alive[~missed], tri[~missed], t[~missed], bary[~missed]
        segments[alive] = step + 1
        exit_point = o[alive] + t[:, None] * d[alive]
        N2 = shading.safe_normalize(own.interpolate("normal", tri, bary), d[alive])
        t2, ok = refract(d[alive], N2, ior)
        for k in range(len(quad)):  # the neighbours meet the same triangles' planes, bend by their normals there
            qk_o, qk_d = qo[k][alive], qd[k][alive]
            _, tk, uk, vk = intersect(own.triangles, qk_o, qk_d, tri)
            hit_k = qk_o + np.nan_to_num(tk)[:, None] * qk_d
            nk = shading.safe_normalize(own.interpolate("normal", tri, np.stack([1.0 - uk - vk, uk, vk], axis=1)), qk_d)
            tk2, okk = refract(qk_d, nk, ior)
            # where only one of the two refracts, the neighbour goes on straight or turns as the ray does
            leaving = np.where((ok & okk)[:, None], tk2, np.where(ok[:, None], qk_d, reflect(qk_d, nk)))
            qo[k][alive], qd[k][alive] = hit_k, leaving
            q_out_o[k][alive[ok]], q_out_d[k][alive[ok]] = hit_k[ok], leaving[ok]
        left = alive[ok]
        end[left], out_o[left], out_d[left] = LEFT, exit_point[ok], t2[ok]
        o[alive], d[alive] = exit_point, np.where(ok[:, None], t2, reflect(d[alive], N2))
        alive = alive[~ok]
    out_o[alive], out_d[alive] = o[alive], d[alive]
    return InsidePath(out_o, out_d, segments, end, q_out_o, q_out_d)


class CurvedFragments(NamedTuple):
    """What the rays of one batch's curved fragments met (`CurvedRays.fragments`)."""

    batch: int
    x: np.ndarray  # window pixels, y up
    y: np.ndarray
    reflected: np.ndarray  # the batch the reflected ray met, -1 none
    through: np.ndarray  # the batch the leaving ray met, -1 none (or trapped, or opaque)
    segments: np.ndarray  # inside path's segments (0: opaque, or no own triangle met)
    end: np.ndarray  # LEFT (or opaque), MISSED or TRAPPED


class CurvedRays:
    """One frame's curved surfaces: for each, the triangles it may see (all but its own) and its
    own (its inside), and what is recorded of its fragments (pixels, what their rays met)."""

    def __init__(self, frame, batches):
        self.background = np.asarray(frame.background, dtype=np.float64)
        self.batches = batches
        index = {id(d): i for i, d in enumerate(frame.draws)}
        self.instance_of = {}  # batch -> (draw index, instance)
        curved = set(curved_instances(frame))
        for b, batch in enumerate(batches):
            key = (index[id(batch.draw)], batch.instance)
            if key in curved:
                self.instance_of[b] = key
        self._batch_index = {id(batches[b]): b for b in self.instance_of}
        self._own: dict[tuple[int, int], Targets] = {}
        self._others: dict[tuple[int, int], Targets] = {}
        self.fragments: list[CurvedFragments] = []

    def is_curved(self, batch) -> bool:
        return id(batch) in self._batch_index

    def _targets(self, key):
        if key not in self._own:
            own = [b for b, k in self.instance_of.items() if k == key]
            self._own[key] = Targets(self.batches, own)
            self._others[key] = Targets(self.batches, [b for b in range(len(self.batches)) if b not in own])
        return self._own[key], self._others[key]

    def mix(self, renderer, lights, model, batch, color, N, at, x, y) -> np.ndarray:
        """The colour of curved fragments at window pixels (x, y) of `batch`: its own `color`
        with shading normals N (the normal map's, if any); `at(name, px, py)` interpolates the
        batch's vertex outputs on the fragments' triangles at other window pixels."""
        b = self._batch_index[id(batch)]
        own, others = self._targets(self.instance_of[b])
        m = batch.material
        P = at("position", x, y)
        V = shading.safe_normalize(-P, shading.VIEW_FALLBACK)
        R = reflect(-V, N)
        quad = self._quad(at, x, y)  # the 2x2 quad's neighbouring (P, V, N): the rays' footprints
        quad_o, quad_R = [q[0] for q in quad], [reflect(-v, n) for _, v, n in quad]
        tri_r, _, bary_r, met_r = others.first_hits(P, R)
        footprints = _footprints(others, tri_r, quad_o, quad_R)
        seen_r = others.seen(renderer, lights, model, tri_r, bary_r, met_r, R, self.background, footprints)
        Fs = schlick(m.reflectivity, shading.dot(N, V))[:, None]
        color_out = color * (1.0 - Fs) + seen_r * Fs
        met_t, segments, end = np.full(len(P), -1), np.zeros(len(P), np.int64), np.full(len(P), LEFT)
        if m.transparency > 0.0:
            path = inside_path(own, P, V, N, m.ior, quad)
            segments, end = path.segments, path.end
            tri_t, _, bary_t, met_t = others.first_hits(path.origins, path.directions)
            footprints = _footprints(others, tri_t, path.quad_origins, path.quad_directions)
            seen_t = others.seen(
                renderer, lights, model, tri_t, bary_t, met_t, path.directions, self.background, footprints
            )
            seen_t[end == TRAPPED] = 0.0  # the light stays in the glass
            Fd = dielectric_fresnel(shading.dot(N, V), m.ior)[:, None]
            T = m.transparency
            color_out = (1.0 - T) * color_out + T * (Fd * seen_r + (1.0 - Fd) * seen_t)
            met_t = np.where(end == TRAPPED, -1, met_t)
        self.fragments.append(CurvedFragments(b, x, y, met_r, met_t, segments, end))
        return np.clip(color_out, 0.0, 1.0)

    @staticmethod
    def _quad(at, x, y):
        """(P, V, N) at the pixel centres of the fragments' 2x2 quads: the two of their own row,
        then the two of their own column, on the fragments' own triangles (as GL's derivatives)."""
        qx, qy = x & ~1, y & ~1
        out = []
        for px, py in ((qx, y), (qx + 1, y), (x, qy), (x, qy + 1)):
            P = at("position", px, py)
            V = shading.safe_normalize(-P, shading.VIEW_FALLBACK)
            out.append((P, V, shading.safe_normalize(at("normal", px, py), V)))
        return out

    def masks(self, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) bool, y up: the curved pixels, and the uncertain ones among them: their
        reflected or leaving rays (or a 4-neighbour's) meet different objects, or one meets
        nothing where the other meets something, or their inside paths differ (segments, total
        internal reflection, an exit missed)."""
        span = len(self.batches) + 1
        records = [
            (f.x, f.y, (((f.reflected + 1) * span + f.through + 1) * (MAX_INSIDE + 1) + f.segments) * 3 + f.end)
            for f in self.fragments
        ]
        curved, uncertain = pixel_masks(records, height, width)
        for f in self.fragments:  # an inside ray that met none of its own triangles: a guess
            uncertain[f.y[f.end == MISSED], f.x[f.end == MISSED]] = True
        return curved, uncertain


def _footprints(targets: Targets, tri, origins, directions):
    """footprint_of for Targets.seen: the uv footprint (log2) on the met triangles' planes of
    the quad's four neighbouring rays (origins[k] + t directions[k])."""

    def footprint_of(rows, b):
        batch = targets.batches[b]
        corners = batch.tris[targets.local[tri[rows]]]
        uv = []
        for o, d in zip(origins, directions):
            _, t, u, v = intersect(targets.triangles, o[rows], d[rows], tri[rows])
            bary = np.nan_to_num(np.stack([1.0 - u - v, u, v], axis=1), posinf=0.0, neginf=0.0)
            uv.append(np.einsum("nj,njk->nk", bary, batch.vertex["uv"][corners]))
        return shading.footprint_log2(uv[1] - uv[0], uv[3] - uv[2])

    return footprint_of
