"""assets/: the committed files are what make_assets.py makes, and keep their conventions."""

import importlib.util
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parent.parent
ASSETS = ROOT / "assets"

OBJECTS = {
    "player.obj": ["body", "limbs", "head", "eyes"],
    "enemy.obj": ["body", "spikes", "eyes"],
    "item.obj": ["gem"],
    "star.obj": ["star"],
}
TEXTURES = ["brick_color.png", "brick_normal.png", "stone_color.png", "stone_normal.png"]
NORMAL_MAPS = ["brick_normal.png", "stone_normal.png"]
UP = np.array([0.0, 1.0, 0.0])


def _load_generator():
    spec = importlib.util.spec_from_file_location("make_assets", ASSETS / "make_assets.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


gen = _load_generator()


@pytest.fixture(scope="module")
def generated():
    return gen.build_all()


def pixels(path_or_bytes) -> np.ndarray:
    source = path_or_bytes if isinstance(path_or_bytes, Path) else io.BytesIO(path_or_bytes)
    with Image.open(source) as image:
        assert image.mode == "RGB"
        return np.asarray(image)


def parse_obj(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """{object name: positions, uvs, normals (per corner-vertex), faces (0-based, into those)}."""
    v, vt, vn, objects = [], [], [], {}
    current = None
    for number, line in enumerate(path.read_text().splitlines(), 1):
        record, *fields = line.split()
        assert record in {"#", "o", "v", "vt", "vn", "f"}, f"{path.name}:{number}: unexpected {line!r}"
        if record == "o":
            assert fields[0] not in objects, f"{path.name}: object {fields[0]} twice"
            current = objects[fields[0]] = []
        elif record in {"v", "vt", "vn"}:
            assert len(fields) == (2 if record == "vt" else 3), f"{path.name}:{number}: {line!r}"
            {"v": v, "vt": vt, "vn": vn}[record].append([float(x) for x in fields])
        elif record == "f":
            assert current is not None, f"{path.name}:{number}: face before any `o`"
            assert len(fields) == 3, f"{path.name}:{number}: not a triangle"
            corners = [[int(i) for i in corner.split("/")] for corner in fields]
            assert all(len(c) == 3 for c in corners), f"{path.name}:{number}: not f v/vt/vn"
            current.append(corners)
    v, vt, vn = np.array(v), np.array(vt), np.array(vn)
    parts = {}
    for name, faces in objects.items():
        f = np.array(faces) - 1  # (m, 3 corners, v/vt/vn)
        assert f.min() >= 0 and f[..., 0].max() < len(v) and f[..., 1].max() < len(vt) and f[..., 2].max() < len(vn)
        parts[name] = {"positions": v[f[..., 0]], "uvs": vt[f[..., 1]], "normals": vn[f[..., 2]]}
    return parts


def all_positions(parts) -> np.ndarray:
    return np.concatenate([p["positions"].reshape(-1, 3) for p in parts.values()])


def pieces(positions: np.ndarray) -> list[np.ndarray]:
    """Face indices of each piece: faces joined through shared vertex positions."""
    keys = np.round(positions.reshape(-1, 3), 4)
    _, vertex = np.unique(keys, axis=0, return_inverse=True)
    vertex = vertex.reshape(-1, 3)
    rows = np.concatenate([vertex[:, 0], vertex[:, 1]])
    cols = np.concatenate([vertex[:, 1], vertex[:, 2]])
    n = vertex.max() + 1
    _, label = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)), directed=False)
    face_label = label[vertex[:, 0]]
    return [np.flatnonzero(face_label == k) for k in np.unique(face_label)]


# ---------------------------------------------------------------- the generator


def test_committed_assets_are_what_the_generator_makes(generated):
    assert sorted(generated) == sorted([*OBJECTS, *TEXTURES])
    stale = []
    for name, data in generated.items():
        committed = ASSETS / name
        if not committed.is_file():
            stale.append(f"{name} (missing)")
        elif name.endswith(".png"):
            # pixels, not bytes: PNG's zlib stream may differ between zlib builds for the same image
            if not np.array_equal(pixels(committed), pixels(data)):
                stale.append(name)
        elif committed.read_bytes() != data:
            stale.append(name)
    assert not stale, (
        f"assets differ from make_assets.py's output: {stale}; run python assets/make_assets.py and commit"
    )


def test_the_script_writes_byte_identical_files_on_every_run(tmp_path, generated):
    result = subprocess.run(
        [sys.executable, str(ASSETS / "make_assets.py"), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    written = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir()}
    assert written.keys() == generated.keys()
    assert [n for n in written if written[n] != generated[n]] == []


def test_file_sizes_are_modest():
    for name in OBJECTS:
        assert (ASSETS / name).stat().st_size < 300_000, name
    for name in TEXTURES:
        assert (ASSETS / name).stat().st_size < 1_000_000, name


# ---------------------------------------------------------------- meshes


@pytest.mark.parametrize("name", OBJECTS)
def test_obj_has_the_named_sub_meshes_of_triangles(name):
    parts = parse_obj(ASSETS / name)  # also checks the records: v, vt, vn, triangles of v/vt/vn
    assert list(parts) == OBJECTS[name]


@pytest.mark.parametrize("name", OBJECTS)
def test_obj_loads_with_trimesh_one_geometry_per_object(name):
    loaded = trimesh.load(ASSETS / name, process=False, split_objects=True)
    geometries = loaded.geometry if isinstance(loaded, trimesh.Scene) else {OBJECTS[name][0]: loaded}
    assert sorted(geometries) == sorted(OBJECTS[name])
    for key, mesh in geometries.items():
        assert mesh.faces.shape[1] == 3 and len(mesh.faces) > 0, key
        assert np.isfinite(mesh.vertices).all(), key
        assert np.allclose(np.linalg.norm(mesh.vertex_normals, axis=1), 1, atol=2e-3), key
        assert mesh.visual.uv is not None and len(mesh.visual.uv) == len(mesh.vertices), key
    merged = trimesh.load(ASSETS / name, process=False)  # the default merges the objects
    assert len(merged.faces) == sum(len(m.faces) for m in geometries.values())


@pytest.mark.parametrize("name", OBJECTS)
def test_every_vertex_is_used_and_its_normal_survives_loading(name):
    lines = (ASSETS / name).read_text().splitlines()
    v = np.array([line.split()[1:] for line in lines if line.startswith("v ")], float)
    vn = np.array([line.split()[1:] for line in lines if line.startswith("vn ")], float)
    used = {int(c.split("/")[0]) - 1 for line in lines if line.startswith("f ") for c in line.split()[1:]}
    assert used == set(range(len(v)))  # unused vertices upset trimesh's maintain_order loading
    loaded = trimesh.load(ASSETS / name, process=False, maintain_order=True)
    assert np.array_equal(loaded.vertices, v)
    assert np.allclose(loaded.vertex_normals, vn, atol=2e-3)  # the file's normals, not recomputed ones


@pytest.mark.parametrize("name", OBJECTS)
def test_normals_are_unit_and_agree_with_ccw_winding(name):
    for key, part in parse_obj(ASSETS / name).items():
        p, n = part["positions"], part["normals"]
        assert np.isfinite(p).all() and np.isfinite(part["uvs"]).all()
        assert np.allclose(np.linalg.norm(n, axis=2), 1, atol=2e-3), key
        geometric = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        assert (np.linalg.norm(geometric, axis=1) > 1e-10).all(), f"{key}: degenerate triangles"
        assert (np.einsum("ij,ij->i", geometric, n.sum(axis=1)) > 0).all(), f"{key}: winding disagrees with normals"


@pytest.mark.parametrize("name", OBJECTS)
def test_faces_point_outward(name):
    # every piece (faces joined by shared vertices) is convex, or star-shaped about its centre
    for key, part in parse_obj(ASSETS / name).items():
        p = part["positions"]
        geometric = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        for faces in pieces(p):
            area = np.linalg.norm(geometric[faces], axis=1)
            centres = p[faces].mean(axis=1)
            centroid = (centres * area[:, None]).sum(0) / area.sum()
            outward = np.einsum("ij,ij->i", geometric[faces], centres - centroid) > 0
            assert outward.all(), f"{name} {key}: {np.count_nonzero(~outward)} of {len(faces)} faces point inward"


def test_player_stands_on_the_floor_within_its_radius_and_faces_minus_z():
    parts = parse_obj(ASSETS / "player.obj")
    p = all_positions(parts)
    assert abs(p[:, 1].min()) < 1e-4
    assert 0.75 <= p[:, 1].max() <= 0.85
    assert np.hypot(p[:, 0], p[:, 2]).max() <= 0.3
    eyes = parts["eyes"]["positions"].reshape(-1, 3)
    assert eyes[:, 2].mean() < -0.1 and abs(eyes[:, 0].mean()) < 1e-3
    assert eyes[:, 2].max() < 0 and eyes[:, 2].min() < p[:, 2].min() + 0.02  # the eyes are the front
    assert eyes[:, 1].mean() > 0.5  # on the head
    mirrored = np.sort(np.round(p * [-1, 1, 1], 3), axis=0)
    assert np.allclose(mirrored, np.sort(np.round(p, 3), axis=0), atol=2e-3)  # left-right symmetric


def test_enemy_hovers_within_its_radius_and_faces_minus_z():
    parts = parse_obj(ASSETS / "enemy.obj")
    p = all_positions(parts)
    assert 0 <= p[:, 1].min() <= 0.05
    assert 0.5 <= np.ptp(p[:, 1]) <= 0.7
    assert np.hypot(p[:, 0], p[:, 2]).max() <= 0.3
    eyes = parts["eyes"]["positions"].reshape(-1, 3)
    assert eyes[:, 2].max() < -0.08 and abs(eyes[:, 0].mean()) < 1e-3
    assert len(pieces(parts["spikes"]["positions"])) >= 12


def test_item_is_a_gem_about_0_3_across_centred_on_the_origin():
    p = all_positions(parse_obj(ASSETS / "item.obj"))
    lo, hi = p.min(0), p.max(0)
    assert np.abs((lo + hi) / 2).max() < 0.01
    assert 0.25 <= (hi - lo).max() <= 0.35 and 0.25 <= (hi - lo)[[0, 2]].min()


def test_star_is_unit_sized_and_centred():
    p = all_positions(parse_obj(ASSETS / "star.obj"))
    assert np.abs(p).max() <= 0.5 + 1e-6
    assert np.abs((p.min(0) + p.max(0)) / 2).max() < 0.01
    assert np.ptp(p, axis=0).max() >= 0.95
    radius = np.linalg.norm(p, axis=1)
    assert radius.min() < 0.25 and np.count_nonzero(radius > 0.49) >= 12 * 5  # deep valleys, 12 tips


# ---------------------------------------------------------------- textures


@pytest.mark.parametrize("name", TEXTURES)
def test_texture_is_8_bit_rgb_power_of_two_and_tiles(name):
    with Image.open(ASSETS / name) as image:
        assert image.mode == "RGB" and image.format == "PNG"
        w, h = image.size
    assert w == h and w >= 64 and w & (w - 1) == 0
    a = pixels(ASSETS / name).astype(float)
    for axis in (0, 1):
        neighbours = np.abs(np.diff(a, axis=axis)).mean()
        wrap = np.abs(a.take(0, axis) - a.take(-1, axis)).mean()
        far = np.abs(a.take(range(w // 2), axis) - a.take(range(w // 2, w), axis)).mean()
        message = f"{name}: seam across axis {axis} ({wrap:.1f} vs {neighbours:.1f} between neighbours)"
        assert wrap <= 1.5 * neighbours and wrap < 0.6 * far, message


def decode(name: str) -> np.ndarray:
    return pixels(ASSETS / name).astype(float) / 255 * 2 - 1


@pytest.mark.parametrize("name", NORMAL_MAPS)
def test_normal_map_is_unit_vectors_around_plus_z(name):
    n = decode(name)
    length = np.linalg.norm(n, axis=2)
    assert np.abs(length - 1).max() < 0.02
    assert n[..., 2].min() > 0.5
    mean = n.reshape(-1, 3).mean(0)
    assert np.abs(mean[:2]).max() < 0.02 and mean[2] > 0.9
    tilt = np.degrees(np.arccos(np.clip(n[..., 2] / length, -1, 1)))
    assert (tilt <= 45).mean() > 0.99 and tilt.max() < 60  # not extreme
    assert (tilt > 10).mean() > 0.1  # but visible: bevels and grain


def mortar_runs(profile: np.ndarray) -> tuple[list[int], list[int]]:
    """First and last index of each circular run where a redness profile is low (mortar)."""
    low = profile < 0.5 * profile.mean()
    starts = [i for i in range(len(low)) if low[i] and not low[i - 1]]
    ends = [i for i in range(len(low)) if low[i] and not low[(i + 1) % len(low)]]
    return starts, ends


def test_brick_edges_lean_away_from_the_brick_in_the_v_up_convention():
    # found from the colour texture alone: mortar is grey, bricks are red
    color = pixels(ASSETS / "brick_color.png").astype(float)
    n = decode("brick_normal.png")
    redness = color[..., 0] - color[..., 2]
    size = len(color)
    top, bottom = mortar_runs(redness.mean(axis=1))
    assert len(top) == gen.BRICK_ROWS
    offsets = np.arange(1, 5)
    top_edges = np.concatenate([n[(end + offsets) % size] for end in bottom])  # rows below a joint: rows go down
    bottom_edges = np.concatenate([n[(start - offsets) % size] for start in top])
    assert top_edges[..., 1].mean() > 0.15, "top edges of bricks should lean to +Y (green > 128)"
    assert bottom_edges[..., 1].mean() < -0.15, "bottom edges of bricks should lean to -Y"
    # vertical joints in one course: the brick left of a joint falls away towards +u
    course = slice(bottom[0] + 12, bottom[0] + size // gen.BRICK_ROWS - 12)
    left, right = mortar_runs(redness[course].mean(axis=0))
    assert len(left) == gen.BRICKS_PER_ROW
    right_edges = np.concatenate([n[course, (start - offsets) % size] for start in left])
    left_edges = np.concatenate([n[course, (end + offsets) % size] for end in right])
    assert right_edges[..., 0].mean() > 0.15 and left_edges[..., 0].mean() < -0.15


def test_stone_normals_lean_towards_the_gaps():
    _, edge = gen.stone_layout(gen.TEXTURE_SIZE)
    n = decode("stone_normal.png")
    # the gradient of the distance to the gap, in u (columns) and v (up = previous row) order
    d_u = (np.roll(edge, -1, 1) - np.roll(edge, 1, 1)) / 2
    d_v = (np.roll(edge, 1, 0) - np.roll(edge, -1, 0)) / 2
    bevel = (
        (edge > gen.STONE_GAP_PX + 2) & (edge < gen.STONE_GAP_PX + gen.STONE_BEVEL_PX - 2) & (np.hypot(d_u, d_v) > 0.9)
    )
    lean = n[..., 0] * d_u + n[..., 1] * d_v  # > 0 would lean into the stone
    assert bevel.mean() > 0.05
    assert (lean[bevel] < 0).mean() > 0.97
    color = pixels(ASSETS / "stone_color.png").astype(float).mean(axis=2)
    gap, stone = color[edge < gen.STONE_GAP_PX].mean(), color[edge > gen.STONE_GAP_PX + gen.STONE_BEVEL_PX].mean()
    assert gap < 0.6 * stone  # dark gaps
