"""Analytic ground truth for the method comparison: a sphere and a torus ray-cast exactly (the
exact hit point and normal per pixel, shaded with the same lighting equations), against
their tessellations drawn flat, Phong and normal-mapped, at several triangle counts.

The normal map of each tessellation is baked from the smooth surface as a baker does it: for
each texel, the point of the tessellation with that (u, v), a line from it along the
interpolated vertex normal to the smooth surface, and the smooth surface's normal there,
written in the tangent frame that normalmap.frag builds at that point. What is left is the
error of an 8-bit, mipmapped map and of the facets' positions (a pixel sees the facet, not
the smooth surface, at a slightly different place: parallax and silhouettes).

Pixels are compared where both the exact surface and its tessellation are seen (centre
sample, no multisampling); the pixels that only one of them covers are counted apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dodgeshade.accuracy import scenes as s
from dodgeshade.accuracy.error_maps import Metrics, metrics
from dodgeshade.frame.description import DirectionalLight, Frame, PointLight, normal_matrix
from dodgeshade.reference.render import ReferenceRenderer, to_unorm8
from dodgeshade.reference.shading import MODELS, EyeLights, safe_normalize, shade, tangent_from_normal

WIDTH, HEIGHT = 160, 120
MAP_SIZE = (256, 512)  # normal map rows x columns: u goes round, twice the length of v
LEVELS = {
    "sphere": ((6, 3), (8, 4), (12, 6), (16, 8), (24, 12), (32, 16), (48, 24), (64, 32)),
    "torus": ((8, 4), (12, 6), (16, 8), (24, 12), (32, 16), (48, 24), (64, 32)),
}
METHODS = ("flat", "phong", "normalmap")  # frame.methods.LIT_METHODS, in the order of the table's columns
MATERIAL = s.material(ambient=0.15, diffuse=(0.75, 0.6, 0.45), specular=0.5, shininess=32.0)
LIGHT = DirectionalLight(s.unit((0.4, 0.6, 0.8)), (0.7, 0.7, 0.7))
POINT = PointLight((-1.6, 1.2, -1.5), (0.6, 0.6, 0.7), (1.0, 0.1, 0.05))


def _rotation_x(angle: float) -> np.ndarray:
    c, sn = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -sn], [0.0, sn, c]])


def model_matrix(surface: str) -> np.ndarray:
    """Sphere straight ahead; torus tipped 55 degrees towards the eye, so the hole shows."""
    m = s.translate(0.0, 0.0, -3.6)
    if surface == "torus":
        m[:3, :3] = (
            _rotation_x(math.radians(55.0)) @ np.array([[0.8, 0.3, 0.0], [-0.3, 0.8, 0.0], [0.0, 0.0, 1.0]]) / 0.8544
        )
    return m


@dataclass(frozen=True)
class Hit:
    mask: np.ndarray  # (H, W) bool, top row first
    position: np.ndarray  # (n, 3) eye space
    normal: np.ndarray  # (n, 3) eye space, unit


def _rays(frame: Frame):
    """Eye-space origins (0) and unit directions through every pixel centre, top row first."""
    inverse = np.linalg.inv(frame.projection)
    ys, xs = np.mgrid[0 : frame.height, 0 : frame.width]
    ndc_x = 2.0 * (xs + 0.5) / frame.width - 1.0
    ndc_y = 1.0 - 2.0 * (ys + 0.5) / frame.height
    far = np.stack([ndc_x, ndc_y, np.ones_like(ndc_x), np.ones_like(ndc_x)], axis=-1) @ inverse.T
    d = far[..., :3] / far[..., 3:]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _torus_roots(o: np.ndarray, d: np.ndarray, big: float, small: float) -> np.ndarray:
    """The smallest positive t of |p|^2 + R^2 - r^2)^2 = 4 R^2 (p_x^2 + p_z^2), p = o + t d
    (torus about y), per ray: eigenvalues of the companion matrices, polished by Newton."""
    k = np.sum(o * o, axis=1) + big**2 - small**2
    od, dd = np.sum(o * d, axis=1), np.sum(d * d, axis=1)
    a4 = dd**2
    a3 = 4.0 * dd * od
    a2 = 2.0 * dd * k + 4.0 * od**2 - 4.0 * big**2 * (d[:, 0] ** 2 + d[:, 2] ** 2)
    a1 = 4.0 * od * k - 8.0 * big**2 * (o[:, 0] * d[:, 0] + o[:, 2] * d[:, 2])
    a0 = k**2 - 4.0 * big**2 * (o[:, 0] ** 2 + o[:, 2] ** 2)
    coeffs = np.stack([a3, a2, a1, a0], axis=1) / a4[:, None]
    companion = np.zeros((len(o), 4, 4))
    companion[:, 0, :] = -coeffs
    companion[:, 1, 0] = companion[:, 2, 1] = companion[:, 3, 2] = 1.0
    roots = np.linalg.eigvals(companion)
    real = np.where((np.abs(roots.imag) < 1e-6) & (roots.real > 1e-9), roots.real, np.inf)
    t = real.min(axis=1)
    ok = np.isfinite(t)
    for _ in range(3):  # Newton on the quartic, from the eigenvalue
        tt = np.where(ok, t, 0.0)
        f = (((tt + coeffs[:, 0]) * tt + coeffs[:, 1]) * tt + coeffs[:, 2]) * tt + coeffs[:, 3]
        df = ((4.0 * tt + 3.0 * coeffs[:, 0]) * tt + 2.0 * coeffs[:, 1]) * tt + coeffs[:, 2]
        t = np.where(ok & (df != 0), tt - f / np.where(df != 0, df, 1.0), t)
    return t


def ray_cast(surface: str, frame: Frame) -> Hit:
    """Exact hits of the eye's rays with the smooth surface (object space, then eye space)."""
    model = model_matrix(surface)
    mv = frame.view @ model
    inv = np.linalg.inv(mv)
    d_eye = _rays(frame).reshape(-1, 3)
    o = np.tile(inv[:3, 3], (len(d_eye), 1))  # the eye in object space
    d = d_eye @ inv[:3, :3].T
    if surface == "sphere":
        b, c = np.sum(o * d, axis=1), np.sum(o * o, axis=1) - 1.0
        a = np.sum(d * d, axis=1)
        disc = b * b - a * c
        t = np.where(disc >= 0, (-b - np.sqrt(np.maximum(disc, 0.0))) / a, np.inf)
    else:
        t = _torus_roots(o, d, s.TORUS_R, s.TORUS_r)
    hit = np.isfinite(t) & (t > 0)
    p = o[hit] + t[hit, None] * d[hit]
    n = _surface_normal(surface, p)
    eye_p = p @ mv[:3, :3].T + mv[:3, 3]
    eye_n = safe_normalize(n @ normal_matrix(mv[None])[0].T, np.array([0.0, 0.0, 1.0]))
    return Hit(hit.reshape(frame.height, frame.width), eye_p, eye_n)


def exact_image(surface: str, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """The smooth surface shaded per pixel: (H, W, 3) uint8 (top row first) and its mask."""
    hit = ray_cast(surface, frame)
    m = MATERIAL
    color = shade(
        hit.position,
        hit.normal,
        np.asarray(m.ambient),
        np.asarray(m.diffuse),
        np.asarray(m.specular),
        m.shininess,
        EyeLights.of(frame),
        MODELS[frame.lighting],
    )
    image = np.tile(to_unorm8(np.asarray(frame.background)), (frame.height, frame.width, 1))
    image[hit.mask] = to_unorm8(color)
    return image, hit.mask


SURFACES = {"sphere": s.sphere_surface, "torus": s.torus_surface}


def tessellation(surface: str, columns: int, rows: int):
    name = f"{surface}_{columns}x{rows}"
    mesh, grid = s.grid_mesh(name, SURFACES[surface], columns, rows)
    return name, mesh, grid


def bake_normal_map(surface: str, mesh, grid: s.Grid, size=MAP_SIZE) -> np.ndarray:
    """(rows, columns, 3) uint8 normal map, row 0 at the top (v = 1): the smooth surface's
    normal at each texel's (u, v), in the tessellation's interpolated tangent frame there."""
    part = mesh.parts[0]
    h, w = size
    v, u = np.meshgrid(1.0 - (np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    u, v = u.ravel(), v.ravel()
    su, sv = u * grid.columns, v * grid.rows
    i = np.minimum(np.floor(su).astype(int), grid.columns - 1)
    j = np.minimum(np.floor(sv).astype(int), grid.rows - 1)
    a, b = su - i, sv - j
    # The cell's two triangles: (00, 10, 11) holds a >= b, (00, 11, 01) holds b >= a; where
    # the one holding the texel has no area (a pole), the other's plane is extended over it.
    first = a >= b
    first = np.where(grid.dropped[i, j, 0], False, np.where(grid.dropped[i, j, 1], True, first))
    stride = grid.rows + 1
    v00, v10, v01, v11 = i * stride + j, (i + 1) * stride + j, i * stride + j + 1, (i + 1) * stride + j + 1
    corners = np.where(first[:, None], np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1))
    weights = np.where(first[:, None], np.stack([1 - a, a - b, b], 1), np.stack([1 - b, a, b - a], 1))
    N = safe_normalize(np.einsum("nk,nkc->nc", weights, part.normals[corners]), np.array([0.0, 0.0, 1.0]))
    tangent = np.einsum("nk,nkc->nc", weights, part.tangents[corners, :3])
    sign = np.einsum("nk,nk->n", weights, part.tangents[corners, 3])
    T = safe_normalize(tangent - N * np.sum(N * tangent, axis=1, keepdims=True), tangent_from_normal(N))
    B = np.cross(N, T) * np.where(sign < 0, -1.0, 1.0)[:, None]
    true_n = _normal_along(surface, np.einsum("nk,nkc->nc", weights, part.positions[corners]), N)
    m = np.stack([np.sum(T * true_n, 1), np.sum(B * true_n, 1), np.sum(N * true_n, 1)], axis=1)
    return np.round((np.clip(m, -1, 1) + 1.0) / 2.0 * 255.0).astype(np.uint8).reshape(h, w, 3)


def _surface_normal(surface: str, p: np.ndarray) -> np.ndarray:
    if surface == "sphere":
        return p / np.linalg.norm(p, axis=1, keepdims=True)
    k = np.sum(p * p, axis=1, keepdims=True) + s.TORUS_R**2 - s.TORUS_r**2
    return safe_normalize(4.0 * k * p - 8.0 * s.TORUS_R**2 * p * np.array([1.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]))


def _normal_along(surface: str, q: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The smooth surface's normal where the line from q along n meets it, nearest q (how
    a baker casts from the low-polygon surface along its interpolated normal)."""
    best = np.full(len(q), np.inf)
    for direction in (n, -n):
        if surface == "sphere":
            b, c = np.sum(q * direction, 1), np.sum(q * q, 1) - 1.0
            disc = b * b - c
            t = np.where(disc >= 0, -b + np.sqrt(np.maximum(disc, 0.0)), np.inf)  # from inside: the far root
            t = np.where((disc >= 0) & (c > 0), -b - np.sqrt(np.maximum(disc, 0.0)), t)
            t = np.where(t >= 0, t, np.inf)
        else:
            t = _torus_roots(q, direction, s.TORUS_R, s.TORUS_r)
        signed = t if direction is n else -t
        best = np.where(np.abs(signed) < np.abs(best), signed, best)
    hit = q + np.where(np.isfinite(best), best, 0.0)[:, None] * n
    return _surface_normal(surface, hit)


def study_frame(surface: str, mesh_name: str, method: str, lighting: str = "classic") -> Frame:
    d = s.draw(
        mesh_name, method, model_matrix(surface), MATERIAL, normal_map="baked" if method == "normalmap" else None
    )
    return s.frame([d], width=WIDTH, height=HEIGHT, directional=LIGHT, points=(POINT, s.OFF), lighting=lighting)


@dataclass(frozen=True)
class StudyRow:
    surface: str
    columns: int
    rows: int
    triangles: int
    method: str
    error: Metrics  # over pixels both cover
    coverage_only_one: int  # pixels the exact surface or the tessellation covers, not both


def study(render, surfaces=("sphere", "torus"), levels=None, methods=METHODS, texture_filter="exact") -> list[StudyRow]:
    """Error against the exact surface for each tessellation level and method. `render(frame,
    resources)` gives the image to measure (the GL renderer's, or the reference's)."""
    out = []
    for surface in surfaces:
        exact, exact_mask = exact_image(surface, study_frame(surface, "-", "phong"))
        for columns, rows in levels or LEVELS[surface]:
            name, mesh, grid = tessellation(surface, columns, rows)
            res = s.resources({name: mesh}, {"baked": bake_normal_map(surface, mesh, grid)}, texture_filter)
            covered = None
            for method in methods:
                frame = study_frame(surface, name, method)
                if covered is None:  # the tessellation's own coverage, from the reference rasteriser
                    covered = ReferenceRenderer(res, 1).render(frame).visible[..., 0] >= 0
                image = render(frame, res)
                both = covered & exact_mask
                out.append(
                    StudyRow(
                        surface,
                        columns,
                        rows,
                        mesh.triangle_count,
                        method,
                        metrics(image, exact, both),
                        int((covered ^ exact_mask).sum()),
                    )
                )
    return out


def study_table(rows: list[StudyRow]) -> list[str]:
    """Markdown: mean, RMSE and max error per method, by surface and triangle count."""
    lines = [
        "| surface | grid | triangles | "
        + " | ".join(f"{m} mean / RMSE / max" for m in METHODS)
        + " | pixels only one covers |",
        "|---|---|---:|" + "---:|" * (len(METHODS) + 1),
    ]
    keyed = {(r.surface, r.columns, r.rows, r.method): r for r in rows}
    seen = []
    for r in rows:
        key = (r.surface, r.columns, r.rows)
        if key in seen:
            continue
        seen.append(key)
        cells = []
        for m in METHODS:
            e = keyed.get(key + (m,))
            cells.append("-" if e is None else f"{e.error.mean_error:.2f} / {e.error.rmse:.2f} / {e.error.max_error}")
        lines.append(
            f"| {r.surface} | {r.columns} x {r.rows} | {r.triangles} | "
            + " | ".join(cells)
            + f" | {r.coverage_only_one} |"
        )
    return lines
