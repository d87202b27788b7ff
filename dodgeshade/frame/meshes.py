"""Mesh data shared by both renderers: loading OBJ sub-meshes, tangents, flat variants, and
the two meshes built from the map (the merged walls and the floor). Pure numpy, no GL.

Every sub-mesh carries the same attributes (positions, unit normals, UVs, tangents with
handedness in w, triangle indices), so that every GPU program sees one vertex layout.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dodgeshade.errors import AssetError
from dodgeshade.frame.chunks import CHUNK_CELLS, Chunks, cell_groups, chunks_of
from dodgeshade.userfiles import read_user_file

MAX_MESH_VERTICES = 2_000_000


@dataclass(frozen=True, eq=False)
class SubMesh:
    name: str
    positions: np.ndarray  # (V, 3) float64
    normals: np.ndarray  # (V, 3) float64, unit length
    uvs: np.ndarray  # (V, 2) float64
    tangents: np.ndarray  # (V, 4) float64: unit xyz orthogonal to the normal, w = +-1 (bitangent sign)
    indices: np.ndarray  # (F, 3) int64, counter-clockwise seen from outside

    @property
    def triangle_count(self) -> int:
        return len(self.indices)


@dataclass(eq=False)
class MeshData:
    name: str
    parts: tuple[SubMesh, ...]
    _flat: MeshData | None = field(default=None, repr=False)
    chunks: Chunks | None = None  # the map's meshes: triangle ranges of cells, for culling
    _closures: tuple[str, ...] | None = field(default=None, repr=False)
    _covers: dict = field(default_factory=dict, repr=False)

    @property
    def triangle_count(self) -> int:
        return sum(p.triangle_count for p in self.parts)

    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The object-space box around every vertex: (lowest corner, highest corner), Python floats."""
        points = np.concatenate([p.positions for p in self.parts])
        lo, hi = points.min(axis=0), points.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(lo[2])), (float(hi[0]), float(hi[1]), float(hi[2]))

    def closures(self) -> tuple[str, ...]:
        """Per part, `part_closure` (cached: the shadow pass asks every frame)."""
        if self._closures is None:
            self._closures = tuple(part_closure(p) for p in self.parts)
        return self._closures

    def cover_boxes(self, wobble: float = 0.0) -> tuple[tuple[Box, ...], ...]:
        """Per part, object-space boxes (lowest corner, highest corner) whose union holds the
        part's surface and the solid it bounds, the party sway of amplitude `wobble` included
        (the sway moves every vertex alike, so a cell's swayed solid stays in its widened box):
        the chunks' boxes where the mesh has chunks (the walls: a light in a corridor is near
        only the walls beside it), else the part's own box. Cached per amplitude."""
        key = float(wobble)
        if key not in self._covers:
            if self.chunks is not None and len(self.parts) == 1:
                chunked = (self.chunks,)
            else:
                chunked = tuple(
                    chunks_of(p.positions, p.indices, [len(p.indices)], float(np.abs(p.positions[:, 1]).max()))
                    if len(p.indices)
                    else None
                    for p in self.parts
                )
            self._covers[key] = tuple(() if c is None else _boxes(*c.bounds(wobble)) for c in chunked)
        return self._covers[key]

    def cover_box(self, wobble: float = 0.0) -> Box | None:
        """The box around all of `cover_boxes(wobble)` (None for a mesh of no triangle), cached."""
        key = ("whole", float(wobble))
        if key not in self._covers:
            every = [b for boxes in self.cover_boxes(wobble) for b in boxes]
            self._covers[key] = (
                (
                    tuple(min(b[0][k] for b in every) for k in range(3)),
                    tuple(max(b[1][k] for b in every) for k in range(3)),
                )
                if every
                else None
            )
        return self._covers[key]

    def flat(self) -> MeshData:
        """The flat-shading variant: one vertex per triangle corner, each carrying its face normal."""
        if self._flat is None:
            # flat_variant keeps the triangle order, so the chunks' ranges hold for it too
            self._flat = MeshData(self.name + "/flat", tuple(flat_variant(p) for p in self.parts), chunks=self.chunks)
        return self._flat


Box = tuple[tuple[float, float, float], tuple[float, float, float]]


def _boxes(lo: np.ndarray, hi: np.ndarray) -> tuple[Box, ...]:
    return tuple((tuple(a), tuple(b)) for a, b in zip(lo.tolist(), hi.tolist()))


CLOSED, OPEN_ON_FLOOR, OPEN = "closed", "open on the floor", "open"


def part_closure(part: SubMesh) -> str:
    """Whether a part's surface is closed, its vertices welded where their positions are equal
    (exactly): CLOSED when every edge bounds exactly two of its triangles, wound opposite ways,
    and it encloses a positive volume (wound outwards: a line entering it crosses a front face
    first); OPEN_ON_FLOOR when the only other edges lie in the plane y = 0 (the walls, open at
    their foot, where the floor closes them); OPEN otherwise. The shadow pass draws only the
    front faces of the closed ones (docs/shadows.md, "Maps")."""
    if not len(part.indices):
        return CLOSED
    welded_positions, welded = np.unique(part.positions, axis=0, return_inverse=True)
    corners = welded.reshape(-1)[part.indices]
    n = len(welded_positions)
    tails = corners.reshape(-1)
    heads = corners[:, [1, 2, 0]].reshape(-1)
    keys, counts = np.unique(tails * n + heads, return_counts=True)
    reverse = heads * n + tails
    at = np.minimum(np.searchsorted(keys, reverse), len(keys) - 1)
    reverse_count = np.where(keys[at] == reverse, counts[at], 0)
    own_count = counts[np.searchsorted(keys, tails * n + heads)]
    matched = (own_count == 1) & (reverse_count == 1)
    if matched.all():
        # wound outwards (counter-clockwise seen from outside): a positive enclosed volume; an
        # inside-out surface is entered by a back face, so it is drawn whole, as an open one
        p0, p1, p2 = (welded_positions[corners[:, k]] for k in range(3))
        return CLOSED if float(np.einsum("ij,ij->", p0, np.cross(p1, p2))) > 0.0 else OPEN
    y = welded_positions[:, 1]
    on_floor = (y[tails[~matched]] == 0.0) & (y[heads[~matched]] == 0.0)
    return OPEN_ON_FLOOR if on_floor.all() else OPEN


def merged(name: str, parts) -> SubMesh:
    """The parts as one sub-mesh, triangles in part order (the shadow pass draws a caster's
    parts that share a face rule in one call)."""
    offsets = np.cumsum([0] + [len(p.positions) for p in parts])
    return SubMesh(
        name,
        np.concatenate([p.positions for p in parts]),
        np.concatenate([p.normals for p in parts]),
        np.concatenate([p.uvs for p in parts]),
        np.concatenate([p.tangents for p in parts]),
        np.concatenate([p.indices + o for p, o in zip(parts, offsets)]),
    )


def unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of `v` scaled to unit length; rows too short to normalise take `fallback`'s row."""
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = length > 1e-12
    return np.where(ok, v / np.where(ok, length, 1.0), fallback)


def frame_from_normal(n: np.ndarray) -> np.ndarray:
    """A unit tangent for each unit normal, branch-free stable for every n (Duff et al. 2017)."""
    sign = np.where(n[..., 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + n[..., 2])
    b = n[..., 0] * n[..., 1] * a
    return np.stack([1.0 + sign * n[..., 0] * n[..., 0] * a, sign * b, -sign * n[..., 0]], axis=-1)


def vertex_tangents(positions, normals, uvs, indices) -> np.ndarray:
    """Per-vertex tangents from the UV layout (Lengyel's method): per-triangle tangent and
    bitangent accumulated at each vertex, Gram-Schmidt against the normal, handedness in w.
    Where the UVs give no direction (collapsed or constant UVs), a stable frame from the
    normal alone is used instead."""
    p0, p1, p2 = (positions[indices[:, k]] for k in range(3))
    t0, t1, t2 = (uvs[indices[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    d1, d2 = t1 - t0, t2 - t0
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    usable = np.abs(det) > 1e-20
    r = np.where(usable, 1.0 / np.where(usable, det, 1.0), 0.0)[:, None]
    face_t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
    face_b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
    tan = np.zeros_like(positions)
    bit = np.zeros_like(positions)
    for k in range(3):
        np.add.at(tan, indices[:, k], face_t)
        np.add.at(bit, indices[:, k], face_b)
    fallback = frame_from_normal(normals)
    t = unit(tan - normals * np.sum(normals * tan, axis=1, keepdims=True), fallback)
    w = np.where(np.sum(np.cross(normals, t) * bit, axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([t, w[:, None]], axis=1)


def face_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """The true normal of each triangle (cross product of two edges), unit length."""
    p0, p1, p2 = (positions[indices[:, k]] for k in range(3))
    return np.cross(p1 - p0, p2 - p0)


def flat_variant(part: SubMesh) -> SubMesh:
    corners = part.indices.reshape(-1)
    n_face = face_normals(part.positions, part.indices)
    # A zero-area triangle covers no pixel; it only needs a finite normal.
    fallback = unit(part.normals[part.indices].sum(axis=1), np.array([0.0, 1.0, 0.0]))
    n_face = unit(n_face, fallback)
    normals = np.repeat(n_face, 3, axis=0)
    tangents = part.tangents[corners].copy()
    tangents[:, :3] = unit(
        tangents[:, :3] - normals * np.sum(normals * tangents[:, :3], axis=1, keepdims=True), frame_from_normal(normals)
    )
    return SubMesh(
        name=part.name,
        positions=part.positions[corners],
        normals=normals,
        uvs=part.uvs[corners],
        tangents=tangents,
        indices=np.arange(len(corners), dtype=np.int64).reshape(-1, 3),
    )


def make_submesh(name, positions, normals, uvs, indices) -> SubMesh:
    positions = np.asarray(positions, dtype=np.float64)
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    uvs = np.zeros((len(positions), 2)) if uvs is None else np.asarray(uvs, dtype=np.float64)
    if normals is None:
        acc = np.zeros_like(positions)
        fn = face_normals(positions, indices)
        for k in range(3):
            np.add.at(acc, indices[:, k], fn)
        normals = acc
    normals = unit(np.asarray(normals, dtype=np.float64), np.array([0.0, 1.0, 0.0]))
    return SubMesh(name, positions, normals, uvs, vertex_tangents(positions, normals, uvs, indices), indices)


MAX_OBJ_BYTES = 64 << 20
_NUMBER_LINES = {"v": "vertex position", "vt": "texture coordinate", "vn": "normal"}


def check_obj_numbers(path: Path) -> bytes:
    """Every v, vt and vn line's numbers are finite in float32 (what the GPU gets): a value like
    1e39 overflows to inf, a NaN texture coordinate samples garbage. Refused with the line.
    Returns the file's bytes."""
    raw = read_user_file(str(path), MAX_OBJ_BYTES, AssetError, "an OBJ mesh")
    for number, line in enumerate(raw.split(b"\n"), start=1):
        fields = line.split()
        if not fields or fields[0].decode("ascii", "replace") not in _NUMBER_LINES:
            continue
        what = _NUMBER_LINES[fields[0].decode()]
        try:
            values = np.array([float(f) for f in fields[1:]], dtype=np.float64)
        except ValueError:
            continue  # trimesh words malformed lines itself
        with np.errstate(over="ignore", invalid="ignore"):
            as_float32 = values.astype(np.float32)
        if not np.all(np.isfinite(as_float32)):
            found = line.decode("utf-8", "replace").strip()[:60]
            raise AssetError(
                f"has a {what} that is not a finite float32 number ({found!r}); every coordinate "
                "must be finite and within float32 range (about 3.4e38).",
                path=path,
                where=f"line {number}",
            )
    return raw


def obj_text(raw: bytes) -> bytes:
    """An OBJ file's bytes as UTF-8 for trimesh. OBJ is ASCII but for comments and names, which
    some exporters write in Latin-1; trimesh would guess their encoding with charset_normalizer,
    an optional package, so bytes that are not UTF-8 are read as Latin-1 here instead."""
    try:
        raw.decode("utf-8")
        return raw
    except UnicodeDecodeError:
        return raw.decode("latin-1").encode("utf-8")


def load_obj(path: Path, name: str) -> MeshData:
    """Load an OBJ file; every object in it becomes its own sub-mesh (its own GPU primitive)."""
    import trimesh

    text = obj_text(check_obj_numbers(path))
    try:
        # process=False keeps the file's normals; the default vertex splitting keeps UV seams.
        resolver = trimesh.resolvers.FilePathResolver(str(path))
        loaded = trimesh.load(io.BytesIO(text), file_type="obj", process=False, split_objects=True, resolver=resolver)
    except Exception as exc:  # trimesh raises many kinds of errors for a broken file
        raise AssetError(f"cannot be read as an OBJ mesh ({type(exc).__name__}: {exc}).", path=path) from None
    geometries = list(loaded.geometry.items()) if isinstance(loaded, trimesh.Scene) else [(name, loaded)]
    parts = []
    for part_name, geometry in geometries:
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        vertices = np.asarray(geometry.vertices, dtype=np.float64)
        if len(vertices) > MAX_MESH_VERTICES:
            raise AssetError(
                f"has {len(vertices)} vertices in {part_name!r}; at most {MAX_MESH_VERTICES} are allowed.", path=path
            )
        if not np.all(np.isfinite(vertices)):
            raise AssetError(f"has vertices that are not finite numbers in {part_name!r}.", path=path)
        uv = getattr(geometry.visual, "uv", None)
        normals = geometry.vertex_normals if "vertex_normals" in geometry._cache else None
        parts.append(make_submesh(str(part_name), vertices, normals, uv, geometry.faces))
    if not parts:
        raise AssetError("holds no triangles; an OBJ mesh needs 'v' and 'f' lines.", path=path)
    return MeshData(name, tuple(parts))


# The six faces of the unit cube [0,1]^3 by outward direction, as (corner offsets, uv) quads,
# counter-clockwise seen from outside; side faces are upright (v grows with y).
_CUBE_FACES = {
    (1, 0, 0): ((1, 0, 1), (1, 0, 0), (1, 1, 0), (1, 1, 1)),
    (-1, 0, 0): ((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)),
    (0, 0, 1): ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)),
    (0, 0, -1): ((1, 0, 0), (0, 0, 0), (0, 1, 0), (1, 1, 0)),
    (0, 1, 0): ((0, 1, 1), (1, 1, 1), (1, 1, 0), (0, 1, 0)),
}
_QUAD_UV = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))


def wall_mesh(arena, chunk_cells: int = CHUNK_CELLS) -> MeshData:
    """All wall cells as one mesh: each cell's top and its sides, less the sides that face
    another wall (never visible). Vertex coordinates are world coordinates. Triangles come
    chunk by chunk (dodgeshade.frame.chunks), each chunk's cells in map order."""
    positions, normals, uvs, indices, counts = [], [], [], [], []
    is_wall = {(r, c) for r, c in arena.wall_cells}
    for group in cell_groups(arena.wall_cells, chunk_cells):
        start = len(indices)
        for r, c in group:
            for (nx, ny, nz), corners in _CUBE_FACES.items():
                if ny == 0 and (r + nz, c + nx) in is_wall:
                    continue
                base = len(positions)
                for (x, y, z), uv in zip(corners, _QUAD_UV):
                    positions.append((c + x, y, r + z))
                    normals.append((nx, ny, nz))
                    uvs.append(uv)
                indices += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        counts.append(len(indices) - start)
    part = make_submesh("walls", positions, normals, uvs, indices)
    return MeshData("walls", (part,), chunks=chunks_of(part.positions, part.indices, counts, sway_height=1.0))


def floor_mesh(arena, uv_scale: float, chunk_cells: int = CHUNK_CELLS) -> MeshData:
    """The floor plane at y = 0, as one quad per walkable cell (none under walls, so no floor
    fragment is shaded only to be hidden, and flat shading lights it cell by cell).
    u runs along +x, v along -z, so the texture is upright seen from above. Each quad's uvs
    are shifted by whole repeats towards 0 (the same texels, as the texture repeats): float32
    keeps about 1e-3 texel of precision at u = 20 on a 512-texel map, 1e-5 near 0."""
    positions, uvs, indices, counts = [], [], [], []
    for group in cell_groups(arena.floor_cells, chunk_cells):
        start = len(indices)
        for r, c in group:
            base = len(positions)
            shift = (np.floor(c * uv_scale), np.floor(-(r + 1) * uv_scale))
            for x, z in ((c, r + 1), (c + 1, r + 1), (c + 1, r), (c, r)):
                positions.append((float(x), 0.0, float(z)))
                uvs.append((x * uv_scale - shift[0], -z * uv_scale - shift[1]))
            indices += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        counts.append(len(indices) - start)
    normals = [(0.0, 1.0, 0.0)] * len(positions)
    part = make_submesh("floor", positions, normals, uvs, indices)
    return MeshData("floor", (part,), chunks=chunks_of(part.positions, part.indices, counts))
