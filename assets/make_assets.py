"""Generate dodgeshade's meshes and textures into assets/ (or --out DIR).

    python assets/make_assets.py [--out DIR]

Deterministic: fixed seeds, no clocks, fixed number formatting, so two runs write
byte-identical files. Conventions (axes, facing, winding, normal maps) are in assets/README.md.
"""

from __future__ import annotations

import argparse
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

TEXTURE_SIZE = 512

# Brick wall layout: one texture repeat covers one wall face (1 x 1 world unit).
BRICK_ROWS = 8  # courses per repeat; even, so the half-brick offset tiles
BRICKS_PER_ROW = 4
MORTAR_PX = 8.0  # total width of a mortar joint
BRICK_BEVEL_PX = 8.0  # the brick face rounds off into the joint over this width
BRICK_RELIEF = 0.010  # world units the brick face stands above the mortar

# Cobblestone floor: a jittered grid of Voronoi cells, one texture repeat per map cell.
STONE_GRID = 5
STONE_GAP_PX = 3.0  # half width of the gap between stones
STONE_BEVEL_PX = 10.0
STONE_RELIEF = 0.008
STONE_DOME = 0.006  # extra height at a stone's middle, so stones look rounded

NORMAL_STRENGTH = 1.0  # s in n = normalize(-s dh/du, -s dh/dv, 1); h and uv in world units


# ---------------------------------------------------------------- mesh building blocks


@dataclass(frozen=True)
class Part:
    """One named sub-mesh: per-vertex position, normal and uv; triangles CCW seen from outside."""

    name: str
    positions: np.ndarray  # (n, 3) float
    normals: np.ndarray  # (n, 3) unit
    uvs: np.ndarray  # (n, 2)
    faces: np.ndarray  # (m, 3) int, 0-based


def merge(name: str, *parts: Part) -> Part:
    offsets = np.cumsum([0] + [len(p.positions) for p in parts[:-1]])
    return Part(
        name,
        np.concatenate([p.positions for p in parts]),
        np.concatenate([p.normals for p in parts]),
        np.concatenate([p.uvs for p in parts]),
        np.concatenate([p.faces + o for p, o in zip(parts, offsets)]),
    )


def rotation(axis: str, degrees: float) -> np.ndarray:
    """Right-handed rotation about x, y or z."""
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def transformed(part: Part, matrix: np.ndarray, offset=(0.0, 0.0, 0.0)) -> Part:
    """Rotate (about the origin) then move; rotations keep normals unit and winding unchanged."""
    return Part(
        part.name, part.positions @ matrix.T + np.asarray(offset), part.normals @ matrix.T, part.uvs, part.faces
    )


def _orient_and_clean(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Drop zero-area triangles (grid poles) and wind the rest CCW about their vertex normals."""
    a, b, c = (positions[faces[:, k]] for k in range(3))
    cross = np.cross(b - a, c - a)
    area2 = np.linalg.norm(cross, axis=1)
    keep = area2 > 1e-12 * max(1.0, float(area2.max()))
    faces, cross = faces[keep], cross[keep]
    flip = np.einsum("ij,ij->i", cross, normals[faces].sum(axis=1)) < 0
    faces[flip] = faces[flip][:, ::-1]
    return faces


def _compacted(name: str, positions, normals, uvs, faces) -> Part:
    """Drop vertices no face uses (a grid's spare pole copies): loaders may choke on them."""
    used = np.unique(faces)
    remap = np.zeros(len(positions), dtype=int)
    remap[used] = np.arange(len(used))
    return Part(name, positions[used], normals[used], uvs[used], remap[faces])


def _grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two triangles per quad of a (rows + 1) x (cols + 1) vertex grid."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    v00 = (r * (cols + 1) + c).ravel()
    v01, v10 = v00 + 1, v00 + cols + 1
    v11 = v10 + 1
    return np.concatenate([np.stack([v00, v01, v11], 1), np.stack([v00, v11, v10], 1)])


def _spow(x: np.ndarray, p: float) -> np.ndarray:
    return np.sign(x) * np.abs(x) ** p


def superellipsoid(name: str, center, radii, exponent: float = 1.0, rings: int = 12, segments: int = 16) -> Part:
    """|x/a|^(2/e) + |y/b|^(2/e) + |z/c|^(2/e) = 1 with smooth (analytic) normals.

    e = 1 is an ellipsoid; e < 1 a rounded box, which gives the robot its machined look.
    """
    phi = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)  # latitude, bottom to top
    theta = np.linspace(0.0, 2 * np.pi, segments + 1)  # longitude; seam duplicated for uvs
    cp, sp = np.cos(phi), np.sin(phi)
    cp[[0, -1]], sp[[0, -1]] = 0.0, (-1.0, 1.0)  # exact poles, so their triangles are dropped cleanly
    ct, st = np.cos(theta), np.sin(theta)
    ct[-1], st[-1] = ct[0], st[0]
    cp, ct = np.meshgrid(cp, ct, indexing="ij")
    sp, st = np.meshgrid(sp, st, indexing="ij")
    a, b, c = radii
    e = exponent
    pos = np.stack([a * _spow(cp, e) * _spow(ct, e), b * _spow(sp, e), c * _spow(cp, e) * _spow(st, e)], -1)
    nrm = np.stack(
        [_spow(cp, 2 - e) * _spow(ct, 2 - e) / a, _spow(sp, 2 - e) / b, _spow(cp, 2 - e) * _spow(st, 2 - e) / c], -1
    )
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    u, v = np.meshgrid(theta / (2 * np.pi), (phi + np.pi / 2) / np.pi)
    pos, nrm = pos.reshape(-1, 3) + np.asarray(center), nrm.reshape(-1, 3)
    faces = _orient_and_clean(pos, nrm, _grid_faces(rings, segments))
    return _compacted(name, pos, nrm, np.stack([u.ravel(), v.ravel()], 1), faces)


def cone(name: str, base_center, tip, radius: float, segments: int = 10) -> Part:
    """Open cone (the base is hidden inside whatever it sticks out of), smooth side normals."""
    base_center, tip = np.asarray(base_center, float), np.asarray(tip, float)
    axis = tip - base_center
    length = np.linalg.norm(axis)
    axis /= length
    side = np.cross(axis, [0.0, 1.0, 0.0] if abs(axis[1]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    other = np.cross(axis, side)
    angles = np.linspace(0.0, 2 * np.pi, segments + 1)
    mid = (angles[:-1] + angles[1:]) / 2

    def radial(t):
        return np.cos(t)[:, None] * side + np.sin(t)[:, None] * other

    def slant_normal(t):
        n = radial(t) * length + axis * radius  # perpendicular to the slant line
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    ring = base_center + radius * radial(angles)
    pos = np.concatenate([ring, np.repeat(tip[None], segments, 0)])
    nrm = np.concatenate([slant_normal(angles), slant_normal(mid)])
    uvs = np.concatenate(
        [
            np.stack([angles / (2 * np.pi), np.zeros_like(angles)], 1),
            np.stack([mid / (2 * np.pi), np.ones_like(mid)], 1),
        ]
    )
    j = np.arange(segments)
    faces = np.stack([j, j + 1, segments + 1 + j], 1)
    return _compacted(name, pos, nrm, uvs, _orient_and_clean(pos, nrm, faces))


def faceted(name: str, triangles: np.ndarray, center=(0.0, 0.0, 0.0)) -> Part:
    """Flat-shaded solid from (m, 3, 3) triangles, each wound to face away from `center`."""
    tris = np.asarray(triangles, float).copy()
    cross = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    flip = np.einsum("ij,ij->i", cross, tris.mean(axis=1) - np.asarray(center)) < 0
    tris[flip] = tris[flip][:, ::-1]
    cross[flip] *= -1
    nrm = np.repeat(cross / np.linalg.norm(cross, axis=1, keepdims=True), 3, axis=0)
    pos = tris.reshape(-1, 3)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    uvs = (pos[:, [0, 1]] - lo[[0, 1]]) / (hi - lo)[[0, 1]]  # front projection; these are drawn untextured
    return Part(name, pos, nrm, uvs, np.arange(len(pos)).reshape(-1, 3))


# ---------------------------------------------------------------- the meshes


def player_parts() -> list[Part]:
    """A small round robot: legs, boxy body with a chest lamp, arms, head with antenna, eyes on -z."""
    body = merge(
        "body",
        superellipsoid("", (0, 0.29, 0), (0.165, 0.17, 0.135), 0.55, 14, 20),
        superellipsoid("", (0, 0.31, -0.125), (0.05, 0.04, 0.025), 1.0, 8, 12),  # chest lamp, front
    )
    legs = [superellipsoid("", (x, 0.07, -0.015), (0.055, 0.07, 0.07), 0.8, 8, 12) for x in (-0.085, 0.085)]
    arm = superellipsoid("", (0, -0.1, 0), (0.045, 0.11, 0.05), 1.0, 8, 12)  # hangs from its shoulder
    arms = [transformed(arm, rotation("z", 12 * side), (0.205 * side, 0.39, 0)) for side in (-1, 1)]
    limbs = merge("limbs", *legs, *arms)
    head = merge(
        "head",
        superellipsoid("", (0, 0.585, 0), (0.15, 0.12, 0.13), 0.6, 12, 20),
        superellipsoid("", (0, 0.725, 0), (0.012, 0.05, 0.012), 1.0, 6, 8),  # antenna stalk
        superellipsoid("", (0, 0.775, 0), (0.025, 0.025, 0.025), 1.0, 8, 12),  # antenna ball, top at 0.8
    )
    eye = superellipsoid("", (0, 0.6, -0.125), (0.035, 0.045, 0.028), 1.0, 8, 12)
    eyes = merge("eyes", *(transformed(eye, np.eye(3), (x, 0, 0)) for x in (-0.06, 0.06)))
    return [body, limbs, head, eyes]


def _fibonacci_directions(count: int) -> np.ndarray:
    i = np.arange(count) + 0.5
    y = 1 - 2 * i / count
    r = np.sqrt(1 - y * y)
    t = np.pi * (3 - np.sqrt(5)) * i
    return np.stack([r * np.cos(t), y, r * np.sin(t)], 1)


def enemy_parts() -> list[Part]:
    """A hovering spiky ball with slanted, angry eyes on its spike-free front (-z)."""
    center = np.array([0.0, 0.3, 0.0])
    body = superellipsoid("body", center, (0.17, 0.17, 0.17), 1.0, 16, 24)
    dirs = _fibonacci_directions(26)
    dirs = dirs[dirs @ np.array([0.0, 0.0, -1.0]) < np.cos(np.radians(55))]  # keep the face clear
    spikes = merge("spikes", *(cone("", center + 0.14 * d, center + 0.29 * d, 0.05, 10) for d in dirs))
    eye = superellipsoid("", (0, 0, 0), (0.05, 0.03, 0.03), 1.0, 8, 12)
    brow = superellipsoid("", (0, 0, 0), (0.065, 0.016, 0.03), 1.0, 6, 10)
    eyes = merge(
        "eyes",  # inner ends low: a scowl
        *(transformed(eye, rotation("z", 20 * side), (0.068 * side, 0.325, -0.145)) for side in (-1, 1)),
        *(transformed(brow, rotation("z", 28 * side), (0.07 * side, 0.385, -0.135)) for side in (-1, 1)),
    )
    return [body, spikes, eyes]


def item_parts() -> list[Part]:
    """An octagonal cut gem: flat table on top, crown, girdle, pointed pavilion; 0.3 across."""
    sides, girdle_r, table_r = 8, 0.15, 0.085
    top, girdle_y, bottom = 0.15, 0.05, -0.15
    t = 2 * np.pi * (np.arange(sides) + 0.5) / sides

    def ring(r, y):
        return np.stack([r * np.cos(t), np.full(sides, y), r * np.sin(t)], 1)

    table, girdle = ring(table_r, top), ring(girdle_r, girdle_y)
    tris = []
    for i in range(sides):
        k = (i + 1) % sides
        tris.append([[0, top, 0], table[i], table[k]])
        tris += [[table[i], girdle[i], girdle[k]], [table[i], girdle[k], table[k]]]
        tris.append([girdle[i], [0, bottom, 0], girdle[k]])
    return [faceted("gem", np.array(tris, float), (0, 0, 0))]


def star_parts() -> list[Part]:
    """Twelve points in all directions (a small stellated dodecahedron), tips at radius 0.5, one up."""
    g = (1 + np.sqrt(5)) / 2
    ico = np.array([[0, s1, s2 * g] for s1 in (-1, 1) for s2 in (-1, 1)], float)
    ico = np.concatenate([ico, np.roll(ico, 1, axis=1), np.roll(ico, 2, axis=1)])
    ico /= np.linalg.norm(ico, axis=1, keepdims=True)
    ico = ico @ rotation("x", -np.degrees(np.arctan2(g, 1))).T  # (0, 1, g) to +y: tip to tip 1 unit tall
    dist = np.linalg.norm(ico[:, None] - ico[None], axis=2)
    edge = dist[dist > 1e-9].min()
    tris = []
    for i in range(12):
        ring = [j for j in range(12) if abs(dist[i, j] - edge) < 1e-6]
        # order the five neighbours around the tip so consecutive ones share an icosahedron face
        ordered = [ring[0]]
        while len(ordered) < 5:
            ordered.append(next(j for j in ring if j not in ordered and abs(dist[ordered[-1], j] - edge) < 1e-6))
        valleys = [(ico[i] + ico[a] + ico[b]) / 3 for a, b in zip(ordered, ordered[1:] + ordered[:1])]
        valleys = [0.19 * v / np.linalg.norm(v) for v in valleys]  # the star's inner corners
        tris += [[0.5 * ico[i], valleys[k], valleys[(k + 1) % 5]] for k in range(5)]
    return [faceted("star", np.array(tris), (0, 0, 0))]


def _num(x: float, digits: int) -> str:
    return f"{round(float(x), digits) + 0.0:.{digits}f}"  # + 0.0 turns -0.0 into 0.0


def obj_text(title: str, parts: list[Part]) -> str:
    """Wavefront OBJ: one `o` per part, every vertex its own v/vt/vn triple (f i/i/i)."""
    lines = [f"# dodgeshade {title}; generated by assets/make_assets.py, regenerate rather than edit"]
    base = 1
    for part in parts:
        lines.append(f"o {part.name}")
        lines += ["v " + " ".join(_num(c, 4) for c in p) for p in part.positions]
        lines += ["vt " + " ".join(_num(c, 4) for c in t) for t in part.uvs]
        lines += ["vn " + " ".join(_num(c, 4) for c in n) for n in part.normals]
        lines += ["f " + " ".join(f"{i}/{i}/{i}" for i in f + base) for f in part.faces]
        base += len(part.positions)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- textures


def periodic_noise(rng: np.random.Generator, size: int, sigma_px: float) -> np.ndarray:
    """White noise blurred with a Gaussian of sigma_px, via FFT so it wraps; mean 0, std 1."""
    k = np.fft.fftfreq(size)
    blur = np.exp(-2 * (np.pi * sigma_px) ** 2 * (k[:, None] ** 2 + k[None, :] ** 2))
    f = np.fft.ifft2(np.fft.fft2(rng.standard_normal((size, size))) * blur).real
    return (f - f.mean()) / f.std()


def smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def pixel_uv(size: int) -> tuple[np.ndarray, np.ndarray]:
    """u, v (in pixels) of each pixel centre; v counts up from the bottom row (OpenGL)."""
    px = np.arange(size) + 0.5
    return np.meshgrid(px, size - px)  # u[i, j], v[i, j]


def brick_layout(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(brick id, distance in px from the brick's edge (> 0 on the brick), position in the brick
    (-0.5 .. 0.5 in u and v)) for each pixel."""
    u, v = pixel_uv(size)
    row_h, brick_w = size / BRICK_ROWS, size / BRICKS_PER_ROW
    row = np.floor(v / row_h).astype(int)
    shifted = u - (row % 2) * brick_w / 2  # running bond
    col = np.floor(shifted / brick_w).astype(int) % BRICKS_PER_ROW
    lx, ly = shifted % brick_w - brick_w / 2, v % row_h - row_h / 2
    corner = 3.0
    qx = np.abs(lx) - (brick_w - MORTAR_PX) / 2 + corner
    qy = np.abs(ly) - (row_h - MORTAR_PX) / 2 + corner
    sdf = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0) - corner
    return row * BRICKS_PER_ROW + col, -sdf, np.stack([lx / brick_w, ly / row_h], -1)


def brick_fields(size: int = TEXTURE_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """(height in world units, sRGB colour in [0, 1]) of the brick wall."""
    rng = np.random.default_rng(20240501)
    ident, dist, local = brick_layout(size)
    n_bricks = BRICK_ROWS * BRICKS_PER_ROW
    face = smoothstep(0.0, BRICK_BEVEL_PX, dist)
    fine, medium, coarse = (periodic_noise(rng, size, s) for s in (1.0, 3.0, 12.0))
    tilt = rng.normal(0.0, 0.0012, (n_bricks, 2))  # world units across a brick
    brick_h = BRICK_RELIEF + (tilt[ident] * local).sum(-1) + 0.00025 * medium + 0.0004 * coarse + 0.00008 * fine
    mortar_h = 0.0015 + 0.0003 * medium + 0.0001 * fine
    height = mortar_h + face * (brick_h - mortar_h)

    base = np.array([0.55, 0.26, 0.18])
    shade = rng.uniform(0.8, 1.1, n_bricks)
    hue = rng.normal(0.0, 0.015, (n_bricks, 3)) + rng.normal(0.0, 0.03, (n_bricks, 1)) * [
        1.0,
        0.6,
        0.3,
    ]  # mostly red-brown
    burnt = rng.random(n_bricks) < 0.15  # a few darker bricks, as in real walls
    shade[burnt] *= 0.65
    brick_rgb = (base + hue[ident]) * shade[ident, None]
    brick_rgb *= (1 + 0.10 * medium + 0.05 * fine + 0.06 * coarse)[..., None]
    mortar_rgb = np.array([0.62, 0.60, 0.56]) * (1 + 0.06 * medium + 0.03 * fine)[..., None]
    edge_dark = 0.8 + 0.2 * smoothstep(0.0, BRICK_BEVEL_PX * 1.5, dist)  # worn, shadowed edges
    color = mortar_rgb + face[..., None] * (brick_rgb * edge_dark[..., None] - mortar_rgb)
    return height, np.clip(color, 0, 1)


def stone_layout(size: int) -> tuple[np.ndarray, np.ndarray]:
    """(stone id, distance in px to the nearest Voronoi edge) on a wrapping jittered grid."""
    g = STONE_GRID
    jitter = np.random.default_rng(7321).uniform(-0.32, 0.32, (g, g, 2))
    u, v = pixel_uv(size)
    p = np.stack([u, v], -1) / size * g  # in grid cells
    cell = np.floor(p).astype(int)
    candidates = []
    for du in range(-2, 3):
        for dv in range(-2, 3):
            c = cell + (du, dv)
            wrapped = c % g
            seed = c + 0.5 + jitter[wrapped[..., 0], wrapped[..., 1]]
            candidates.append((wrapped[..., 0] * g + wrapped[..., 1], seed))
    d2 = np.stack([((s - p) ** 2).sum(-1) for _, s in candidates])
    nearest = d2.argmin(0)
    ident = np.choose(nearest, [i for i, _ in candidates])
    a = np.stack([np.choose(nearest, [s[..., k] for _, s in candidates]) for k in range(2)], -1)
    edge = np.full(u.shape, np.inf)
    for _, b in candidates:
        ab = b - a
        length = np.linalg.norm(ab, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            d = -(((p - (a + b) / 2) * ab).sum(-1)) / length  # distance to the bisector
        edge = np.where(length > 1e-9, np.minimum(edge, d), edge)
    return ident, edge / g * size


def stone_fields(size: int = TEXTURE_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """(height in world units, sRGB colour in [0, 1]) of the cobblestone floor."""
    rng = np.random.default_rng(19870612)
    ident, edge = stone_layout(size)
    n_stones = STONE_GRID**2
    face = smoothstep(STONE_GAP_PX, STONE_GAP_PX + STONE_BEVEL_PX, edge)
    dome = smoothstep(STONE_GAP_PX, STONE_GAP_PX + 60.0, edge)
    fine, medium, coarse = (periodic_noise(rng, size, s) for s in (1.0, 3.5, 14.0))
    lift = rng.normal(0.0, 0.0008, n_stones)
    stone_h = STONE_RELIEF + lift[ident] + STONE_DOME * dome + 0.0003 * medium + 0.0004 * coarse + 0.00008 * fine
    gap_h = 0.0004 * coarse + 0.0002 * medium
    height = gap_h + face * (stone_h - gap_h)

    value = rng.uniform(0.36, 0.62, n_stones)
    tint = rng.normal(0.0, 0.008, (n_stones, 3)) + rng.normal(0.0, 0.02, (n_stones, 1)) * [1.0, 0.7, 0.2]
    tint += [0.03, 0.01, -0.02]  # warm greys, some browner
    stone_rgb = (value[:, None] + tint)[ident] * (1 + 0.10 * medium + 0.07 * fine + 0.08 * coarse)[..., None]
    stone_rgb *= (0.75 + 0.25 * dome)[..., None]  # darker towards the edges
    gap_rgb = np.array([0.20, 0.17, 0.13]) * (1 + 0.15 * medium + 0.1 * fine)[..., None]
    color = gap_rgb + face[..., None] * (stone_rgb - gap_rgb)
    return height, np.clip(color, 0, 1)


def normal_map(height: np.ndarray, strength: float = NORMAL_STRENGTH) -> np.ndarray:
    """Tangent-space normals (glTF/OpenGL) as uint8 RGB, from a height field covering uv [0,1]^2.

    Periodic central differences so the map tiles; image rows go down while v goes up, so the
    row above (index - 1) is the +v neighbour.
    """
    size = height.shape[0]
    dh_du = (np.roll(height, -1, axis=1) - np.roll(height, 1, axis=1)) * (size / 2)
    dh_dv = (np.roll(height, 1, axis=0) - np.roll(height, -1, axis=0)) * (size / 2)
    n = np.stack([-strength * dh_du, -strength * dh_dv, np.ones_like(height)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return to_uint8((n + 1) / 2)


def to_uint8(x: np.ndarray) -> np.ndarray:
    return np.floor(np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)


def png_bytes(rgb: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    Image.fromarray(rgb, "RGB").save(buffer, format="PNG")
    return buffer.getvalue()


# ---------------------------------------------------------------- output


MESHES = {
    "player.obj": player_parts,
    "enemy.obj": enemy_parts,
    "item.obj": item_parts,
    "star.obj": star_parts,
}


def build_all() -> dict[str, bytes]:
    """Every generated file, by name, as bytes."""
    files = {name: obj_text(name.removesuffix(".obj"), make()).encode() for name, make in MESHES.items()}
    for name, fields in (("brick", brick_fields), ("stone", stone_fields)):
        height, color = fields()
        files[f"{name}_color.png"] = png_bytes(to_uint8(color))
        files[f"{name}_normal.png"] = png_bytes(normal_map(height))
    return files


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).resolve().parent, help="folder to write into (default: assets/)"
    )
    out = parser.parse_args(argv).out
    out.mkdir(parents=True, exist_ok=True)
    for name, data in build_all().items():
        (out / name).write_bytes(data)
        print(f"{out / name}  {len(data):,} bytes")


if __name__ == "__main__":
    main()
