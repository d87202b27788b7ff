"""Shadows in the float64 reference (docs/shadows.md, "Reference"): how much of each light
reaches a surface point, in one of two modes.

- `exact`: a shadow ray from the point to the light (to infinity along the sun's direction)
  against the caster triangles (reference.rays: the candidates from a grid per light, each
  decided in float64 as the brute force would), the party wobble applied as in the colour
  pass. Self-intersection rule: the receiver's own triangle is skipped, and a hit counts only
  for t in (EPS s, d - EPS s), s = max(1, |p|), d the light's distance (infinity for the sun),
  so neither a neighbour at the receiver's edge nor a surface the light sits on shadows it; a
  triangle the ray runs along (within rays.KAPPA of its plane) does not either.
- `imitate`: the maps of `Frame.shadows` rasterised in float64 by the contract (least window
  depth at texel centres, of both faces or of the front faces of closed parts as GL draws
  them, the rasteriser's snapping and top-left rule), then
  the contract's lookup (bias, face pick, nearest taps, PCF): what GL should compute.

Both return, per point and light (sun, point 0, point 1), the lit fraction in [0, 1], and
per point whether a light's result is *uncertain*: an imitating tap compares within
DEPTH_MARGIN of its stored depth, lies within TEXEL_MARGIN of a texel boundary whose other
side compares differently, or the face pick is a near tie; an exact ray runs within
TANGENT_MARGIN of its receiver's tangent plane. Those points, and those whose lit
fraction differs from a neighbour's, are the *shadow-edge* pixels of docs/accuracy.md; the
points whose answer is itself a tie are marked apart too (Shadowing.lit, ReferenceImage.ties).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from dodgeshade.frame.shadows import front_is_ccw
from dodgeshade.reference import raster
from dodgeshade.reference.rays import RayScene
from dodgeshade.reference.wall_grid import wall_lit

MODES = ("exact", "imitate")
EPS = 1e-9  # relative: the self-intersection margin of a shadow ray
DEPTH_MARGIN = 2.0**-20  # window depth: GL's float32 lookup against its stored depth (float32 or 24 bits), a few ulps
TEXEL_MARGIN = 1e-3  # texels: where float32 tap coordinates can fall in the next texel
FACE_MARGIN = 1e-6  # relative: a cube-face pick this close to a tie may go either way in float32
FACING_AWAY = 1e-5  # n.l below minus this: a caster's receiver faces away from the light, behind its own surface
FACING_MARGIN = 1e-6  # n.l: float32 may put a receiver this close to -FACING_AWAY on either side
TANGENT_MARGIN = 1e-9  # |n.l|: an exact ray this close to its receiver's tangent plane runs along its surface
TEXEL_REACH = 1.0  # texels: how far across its light an exact answer must hold for a map to be held to it
PAIR_CHUNK = 1 << 21  # texel x triangle tests per vectorised step
TILE = 16  # texels per side of a block of map queries


@dataclass
class Casters:
    """Every caster triangle of a frame in world space, and where each draw's start."""

    tris: np.ndarray  # (T, 3, 3)
    start: dict  # (id(draw), instance, part) -> index of its first triangle
    front_only: np.ndarray  # (T,) bool: the maps take only its front face (Draw.shadow_front_only)
    region: tuple | None = None  # FrameShadows.region: every receiver lies in its hull
    _scene: RayScene | None = None

    @property
    def scene(self) -> RayScene:
        """The triangles for shadow rays (made on the first exact query)."""
        if self._scene is None:
            self._scene = RayScene(self.tris, self.region or None)
        return self._scene

    @property
    def lo(self) -> np.ndarray:
        return self.tris.min(axis=1)

    @property
    def hi(self) -> np.ndarray:
        return self.tris.max(axis=1)


def casters(frame, resources, wobbled, in_maps: bool = False) -> Casters:
    """The triangles of the draws that cast (with `in_maps`, of those the maps take: not the
    walls a grid casts), each instance moved by its model (after the wobble, exactly as the
    colour pass's vertex stage moves them)."""
    tris, start, front, n = [], {}, [], 0
    for draw in frame.draws:
        if not (frame.shadows.in_maps(draw) if in_maps else draw.casts_shadow):
            continue
        mesh = resources.meshes[draw.mesh]
        mesh = mesh.flat() if draw.method == "flat" else mesh
        for k in range(draw.instances):
            model = draw.models[k]
            for j, part in enumerate(mesh.parts):
                p = wobbled(part.positions, draw.wobble, frame.wobble_phase) @ model[:3, :3].T + model[:3, 3]
                start[id(draw), k, j] = n
                tris.append(p[part.indices])
                front.append(np.full(len(part.indices), draw.front_only(j)))
                n += len(part.indices)
    region = frame.shadows.region if frame.shadows is not None else None
    if not tris:
        return Casters(np.zeros((0, 3, 3)), start, np.zeros(0, bool), region)
    return Casters(np.concatenate(tris), start, np.concatenate(front), region)


def light_vectors(frame, p: np.ndarray, n: np.ndarray):
    """Per light (sun, points): unit direction towards it (N, 3) and its distance (N,) (inf for
    the sun). A point light at the receiver (within raster precision) lights it along n."""
    out = [
        (np.broadcast_to(np.asarray(frame.directional.direction, dtype=np.float64), p.shape), np.full(len(p), np.inf))
    ]
    for light in frame.points:
        d = np.asarray(light.position, dtype=np.float64) - p
        dist = np.sqrt(np.einsum("ij,ij->i", d, d))
        at = dist <= EPS * np.maximum(1.0, np.sqrt(np.einsum("ij,ij->i", p, p)))
        out.append((np.where(at[:, None], n, d / np.where(at, 1.0, dist)[:, None]), np.where(at, 0.0, dist)))
    return out


def exact_lit(frame, c: Casters, p, n, skip, only: int | None = None):
    """(N, 3) lit fractions (0 or 1) of the sun and the two point lights, by shadow rays
    (reference.rays: every ray's candidate triangles from its light's grid, each pair decided
    by Moller-Trumbore in float64, so the answer is the brute force's); with `only`, that
    light's column (N,) alone."""
    lit = np.ones((len(p), 1 + len(frame.points)))
    scale = EPS * np.maximum(1.0, np.sqrt(np.einsum("ij,ij->i", p, p)))
    for k, (direction, dist) in enumerate(light_vectors(frame, p, n)):
        color = frame.directional.color if k == 0 else frame.points[k - 1].color
        if not any(color) or (only is not None and k != only):
            continue  # a black light: nothing to shadow
        d = np.ascontiguousarray(direction)
        where = {"along": frame.directional.direction} if k == 0 else {"towards": frame.points[k - 1].position}
        blocked = c.scene.occluded(p, d, scale, dist - scale, skip, **where)
        away = (np.einsum("ij,ij->i", n, d) < -FACING_AWAY) & (
            skip >= 0
        )  # a caster facing away: behind its own surface
        lit[:, k] = np.where(blocked | away, 0.0, 1.0)
    return lit if only is None else lit[:, only]


def texel_step(frame, p: np.ndarray) -> list[np.ndarray | None]:
    """Per light (sun, points): the world size (N,) of a texel of the frame's map at each point,
    or None where the light has no map: the sun's is one size, a cube face's grows with the
    distance along its axis."""
    shadows = frame.shadows
    sun = shadows.directional
    steps = [None if sun is None else np.full(len(p), float(sun.texel_world))]
    for light, faces in zip(frame.points, shadows.points):
        drawn = [f for f in faces or () if f is not None]
        if not drawn:
            steps.append(None)
            continue
        d = np.abs(p - np.asarray(light.position, dtype=np.float64))
        steps.append(float(drawn[0].texel_world) * d.max(axis=1))
    return steps


def within_a_texel(frame, c: Casters, p, n, skip, lit) -> np.ndarray:
    """(N, 3): does a light's exact answer change within TEXEL_REACH texels of its map across
    the light (and, with PCF, at the kernel's radius more too)? The point is moved that far
    along either axis orthogonal to its ray, then along
    the ray back onto its tangent plane (at most 16 times as far, the bias's grazing cap), so
    that it stays on its surface, not inside its caster. Where the answer changes, no map of
    the frame's texels can resolve it: the map's own shadow edge, which exact rays draw as a
    line, may fall anywhere in that band. Measured in the map, not on the screen, so that a
    texel seen across many pixels (a narrow field of view, a grazing light) counts as one."""
    out = np.zeros(lit.shape, bool)
    steps = texel_step(frame, p)
    settings = frame.shadows.settings
    pcf_radius = (settings.pcf_kernel - 1) / 2.0 if settings.filter == "pcf" else 0.0  # the taps' reach
    for k, (direction, _) in enumerate(light_vectors(frame, p, n)):
        if steps[k] is None:
            continue
        a = np.cross(direction, np.where(np.abs(direction[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]))
        a /= np.linalg.norm(a, axis=1, keepdims=True)
        b = np.cross(direction, a)
        facing = np.einsum("ij,ij->i", n, direction)
        for texels, offset in itertools.product(sorted({TEXEL_REACH, TEXEL_REACH + pcf_radius}), (a, -a, b, -b)):
            reach = texels * steps[k]
            across = reach[:, None] * offset
            back = np.einsum("ij,ij->i", across, n) / np.where(np.abs(facing) > 1e-12, facing, 1.0)
            back = np.clip(np.where(np.abs(facing) > 1e-12, back, 0.0), -16.0 * reach, 16.0 * reach)
            moved = exact_lit(frame, c, p + across - back[:, None] * direction, n, skip, only=k)
            out[:, k] |= moved != lit[:, k]
    return out


def facing_uncertain(facing: np.ndarray, casts: np.ndarray) -> np.ndarray:
    """Where float32 may decide either way whether a caster's receiver faces away from a light."""
    return (np.abs(facing + FACING_AWAY) <= FACING_MARGIN) & casts


def along_surface(frame, p, n, casts) -> np.ndarray:
    """(N, 3): is each light's exact ray uncertain, running within TANGENT_MARGIN of its
    receiver's tangent plane? Then it runs along the receiver's own surface, and the rounding of
    the receiver's position decides what it meets (the sun in a wall's plane, which a normal
    map still lights). And for a caster's receiver (`casts`), is it within float32's reach of
    FACING_AWAY, where GL may or may not put it behind its own surface?"""
    out = []
    for d, _ in light_vectors(frame, p, n):
        facing = np.einsum("ij,ij->i", n, d)
        out.append((np.abs(facing) <= TANGENT_MARGIN) | facing_uncertain(facing, casts))
    return np.stack(out, axis=1)


class MapDepths:
    """One shadow map, rasterised in float64 on demand: the least window depth of the
    casters' triangles covering a texel's centre (both faces, or the front face only where the
    caster's part is closed), 1 where none does."""

    def __init__(self, smap, c: Casters):
        self.size = smap.size
        m = smap.projection @ smap.view
        world = np.concatenate([c.tris, np.ones(c.tris.shape[:2] + (1,))], axis=2)
        clip = world @ m.T
        # Each triangle once as front-facing by the map's winding; both faces: once more, the
        # other way round.
        ccw = front_is_ccw(smap)
        both = ~c.front_only
        self.tris = raster.Triangles(
            np.concatenate([clip, clip[both]]), np.r_[np.full(len(clip), ccw), np.full(int(both.sum()), not ccw)]
        )
        self.ids, self.v = raster.coverage_triangles(self.tris, self.size, self.size)
        self.minv = raster.interpolation_matrices(self.tris.clip, self.size, self.size)
        self.lo, self.hi = self.v.min(axis=1), self.v.max(axis=1)  # (M, 2) in 1/256 texels
        self._keys, self._values = np.zeros(0, np.int64), np.zeros(0)  # texels rasterised so far, sorted
        # Triangles binned on a coarse grid of tiles (at most about 64 x 64 of them).
        self.tile = max(TILE, -(-self.size // 64))
        self.tiles = -(-self.size // self.tile)
        t0 = np.clip(self.lo // (raster.SUBPIXEL * self.tile), 0, self.tiles - 1)
        t1 = np.clip(self.hi // (raster.SUBPIXEL * self.tile), 0, self.tiles - 1)
        nx, ny = t1[:, 0] - t0[:, 0] + 1, t1[:, 1] - t0[:, 1] + 1
        tri = np.repeat(np.arange(len(self.ids)), nx * ny)
        k = _ranks(nx * ny)
        cell = (t0[tri, 1] + k // nx[tri]) * self.tiles + t0[tri, 0] + k % nx[tri]
        order = np.argsort(cell, kind="stable")
        self.binned = tri[order]
        self.count = np.bincount(cell, minlength=self.tiles * self.tiles)
        self.first = np.cumsum(self.count) - self.count

    def at(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Depths at texels (i, j) (column, row from the bottom), already in [0, size)."""
        key = j * self.size + i
        unique, inverse = np.unique(key, return_inverse=True)
        pos = np.searchsorted(self._keys, unique)
        known = (
            (pos < len(self._keys)) & (self._keys[np.minimum(pos, len(self._keys) - 1)] == unique)
            if len(self._keys)
            else np.zeros(len(unique), bool)
        )
        if not known.all():
            missing = unique[~known]
            keys = np.concatenate([self._keys, missing])
            values = np.concatenate([self._values, self._query(missing % self.size, missing // self.size)])
            order = np.argsort(keys, kind="stable")
            self._keys, self._values = keys[order], values[order]
            pos = np.searchsorted(self._keys, unique)
        return self._values[pos][inverse]

    def _query(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Each texel against the triangles binned in its tile, with the rasteriser's rules."""
        out = np.ones(len(i))
        cell = (j // self.tile) * self.tiles + i // self.tile
        n = self.count[cell]
        q = np.repeat(np.arange(len(i)), n)
        t = self.binned[np.repeat(self.first[cell], n) + _ranks(n)]
        for s in range(0, len(q), PAIR_CHUNK):
            qq, tt = q[s : s + PAIR_CHUNK], t[s : s + PAIR_CHUNK]
            sx = i[qq] * raster.SUBPIXEL + raster.SUBPIXEL // 2
            sy = j[qq] * raster.SUBPIXEL + raster.SUBPIXEL // 2
            v = self.v[tt]
            covered = np.ones(len(qq), bool)
            for k in range(3):
                a, b = v[:, k], v[:, (k + 1) % 3]
                covered &= raster._edge_inside(a[:, 0], a[:, 1], b[:, 0], b[:, 1], sx, sy)
            qq, tt = qq[covered], tt[covered]
            z = raster.window_depth(self.tris, self.minv, self.ids[tt], i[qq] + 0.5, j[qq] + 0.5)
            np.minimum.at(out, qq, z)
        return out


def _ranks(counts: np.ndarray) -> np.ndarray:
    """0, 1, ..., c - 1 for each count c, concatenated."""
    total = int(counts.sum())
    return np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)


class Imitation:
    """The contract's lookup against MapDepths, for one frame."""

    def __init__(self, frame, c: Casters):
        self.frame, self.shadows = frame, frame.shadows
        self.maps: dict[int, MapDepths] = {}
        self.casters = c

    def depths(self, smap) -> MapDepths:
        if id(smap) not in self.maps:
            self.maps[id(smap)] = MapDepths(smap, self.casters)
        return self.maps[id(smap)]

    def lit(self, p, n, casts) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) lit fractions and (N, 3) uncertain flags, per light: the maps', times the
        walls' grid walk's where the frame has one (reference.wall_grid); `casts`: (N,) bool, is
        the receiver a caster (then facing away from a light, it is behind its own surface)."""
        fs = self.shadows
        lit = np.ones((len(p), 1 + len(self.frame.points)))
        unsure = np.zeros(lit.shape, bool)
        for k, (direction, dist) in enumerate(light_vectors(self.frame, p, n)):
            if not any(self.frame.directional.color if k == 0 else self.frame.points[k - 1].color):
                continue  # a black light: nothing to shadow
            if fs.walls is not None:
                lit[:, k], unsure[:, k] = wall_lit(fs.walls, self.frame.wobble_phase, p, n, direction, dist)
            if k == 0:
                if fs.directional is None:
                    continue
                offset = self._offset(n, direction, np.full(len(p), fs.directional.texel_world))
                q = p + offset[:, None] * direction
                mapped, u = self._lookup(fs.directional, q, np.arange(len(p)))
                lit[:, k] *= mapped
                unsure[:, k] |= u
                self._facing_away(n, direction, casts, lit[:, k], unsure[:, k])
                continue
            faces = fs.points[k - 1] if k - 1 < len(fs.points) else None
            if faces is None or all(face is None for face in faces):
                continue
            light = np.asarray(self.frame.points[k - 1].position, dtype=np.float64)
            texel_world = max(face.texel_world for face in faces if face is not None)  # the coarsest face's
            texel = texel_world * np.abs(p - light).max(axis=1)
            q = p + self._offset(n, direction, texel)[:, None] * direction
            face, tie = major_face(q - light)
            unsure[:, k] |= tie
            for f in range(6):
                rows = np.nonzero(face == f)[0]
                if len(rows) and faces[f] is not None:
                    mapped, u = self._lookup(faces[f], q[rows], rows)
                    lit[rows, k] *= mapped
                    unsure[rows, k] |= u
            self._facing_away(n, direction, casts, lit[:, k], unsure[:, k])
        return lit, unsure

    @staticmethod
    def _facing_away(n, towards, casts, lit, unsure) -> None:
        """A caster's receiver whose normal faces away from the light is behind its own surface
        (lit 0, in place), whatever its map says: the bias would move its lookup out through
        it. Within FACING_MARGIN of the tangent plane float32 may decide either way: uncertain."""
        facing = np.einsum("ij,ij->i", n, towards)
        lit[(facing < -FACING_AWAY) & casts] = 0.0
        unsure |= facing_uncertain(facing, casts)

    def _offset(self, n, towards, texel):
        s = self.shadows.settings
        c = np.maximum(np.einsum("ij,ij->i", n, towards), 0.0)
        tan_t = np.sqrt(np.maximum(1.0 - c * c, 0.0)) / np.maximum(c, 1.0 / 16.0)
        return s.bias_constant + s.bias_slope * texel * tan_t

    def _lookup(self, smap, q, rows):
        s = self.shadows.settings
        clip = np.c_[q, np.ones(len(q))] @ (smap.projection @ smap.view).T
        w = clip[:, 3]
        ahead = w > 0.0  # a point at (or behind) a perspective map's eye is outside it: lit
        w = np.where(ahead, w, 1.0)
        uv = 0.5 * clip[:, :2] / w[:, None] + 0.5
        z = 0.5 * clip[:, 2] / w + 0.5
        margin = 0.5 / smap.size  # half a texel beyond the edge reads the edge texel (docs/shadows.md)
        inside = ahead & (uv >= -margin).all(axis=1) & (uv <= 1.0 + margin).all(axis=1) & (z <= 1.0)
        k = s.pcf_kernel if s.filter == "pcf" else 1
        taps = np.arange(k) - (k - 1) / 2.0
        depths = self.depths(smap)
        size = smap.size
        lit = np.ones(len(q))
        unsure = np.zeros(len(q), bool)
        idx = np.nonzero(inside)[0]
        if len(idx) == 0:
            return lit, unsure
        base = uv[idx] * size
        zi = z[idx]
        total = np.zeros(len(idx))
        for dx in taps:
            for dy in taps:
                t = base + (dx, dy)
                cell = np.clip(np.floor(t), 0, size - 1).astype(np.int64)
                stored = depths.at(cell[:, 0], cell[:, 1])
                passed = zi <= stored
                total += passed
                unsure[idx] |= np.abs(zi - stored) < DEPTH_MARGIN
                frac = t - np.floor(t)
                for axis in (0, 1):
                    for side, near in ((-1, frac[:, axis] < TEXEL_MARGIN), (1, frac[:, axis] > 1.0 - TEXEL_MARGIN)):
                        if not near.any():
                            continue
                        other = cell[near].copy()
                        other[:, axis] = np.clip(other[:, axis] + side, 0, size - 1)
                        differs = (zi[near] <= depths.at(other[:, 0], other[:, 1])) != passed[near]
                        unsure[idx[np.nonzero(near)[0][differs]]] = True
        lit[idx] = total / (k * k)
        return lit, unsure


def major_face(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cube face (0..5: +x -x +y -y +z -z) of each direction's major axis, ties x before y
    before z, and whether the pick is within FACE_MARGIN of a tie."""
    a = np.abs(v)
    axis = np.where((a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0, np.where(a[:, 1] >= a[:, 2], 1, 2))
    top = a[np.arange(len(v)), axis]
    second = np.sort(a, axis=1)[:, 1]
    negative = v[np.arange(len(v)), axis] < 0.0
    return 2 * axis + negative, top - second <= FACE_MARGIN * top


class Shadowing:
    """A frame's shadows for the reference renderer: lit fractions of receiver points."""

    def __init__(self, frame, resources, mode: str, wobbled):
        self.frame, self.mode = frame, mode
        self.casters = casters(frame, resources, wobbled)
        mapped = casters(frame, resources, wobbled, in_maps=True) if mode == "imitate" else None
        self.imitation = Imitation(frame, mapped) if mode == "imitate" else None

    def receiver_ids(self, draw, instance: int, part: int, local: np.ndarray) -> np.ndarray:
        start = self.casters.start.get((id(draw), instance, part))
        return np.full(len(local), -1, np.int64) if start is None else start + local

    def lit(self, p, n, skip) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N, 3) lit fractions, uncertain flags and ties per light. The ties are the marks of
        the answer itself: exact rays along their receiver's surface or at FACING_AWAY
        (along_surface), where no renderer can be wrong; exact's texel band is not one (it says
        where a map cannot be finer, and a map's error there is error). All of imitate's marks
        are ties of its comparisons."""
        if self.mode == "exact":
            lit = exact_lit(self.frame, self.casters, p, n, skip)
            tie = along_surface(self.frame, p, n, skip >= 0)
            return lit, tie | within_a_texel(self.frame, self.casters, p, n, skip, lit), tie
        lit, unsure = self.imitation.lit(p, n, skip >= 0)
        return lit, unsure, unsure
