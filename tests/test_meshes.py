"""Mesh data: tangent frames, flat variants, the merged wall mesh, loading assets."""

import numpy as np
import pytest
from conftest import ROOT, make_config

from dodgeshade.errors import AssetError
from dodgeshade.frame.meshes import MeshData, frame_from_normal, load_obj, make_submesh, wall_mesh

UP = np.array([0.0, 1.0, 0.0])


def test_stable_frame_from_normal_is_orthonormal_everywhere():
    zs = [1.0, -1.0, 1 - 1e-7, -(1 - 1e-7), 0.9999, -0.9999, -0.999, 0.0]
    normals = []
    for z in zs:
        r = np.sqrt(max(0.0, 1 - z * z))
        normals += [(r, 0.0, z), (0.0, r, z), (r * 0.6, -r * 0.8, z)]
    n = np.array(normals)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t = frame_from_normal(n)
    assert np.all(np.isfinite(t))
    assert np.allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-12)
    assert np.allclose(np.sum(t * n, axis=1), 0.0, atol=1e-12)


def test_tangents_follow_the_uv_layout_and_mirroring():
    positions = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    normals = [(0, 0, 1)] * 4
    plain = make_submesh("q", positions, normals, [(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 1, 2), (0, 2, 3)])
    assert np.allclose(plain.tangents, [(1, 0, 0, 1)] * 4)
    mirrored = make_submesh("q", positions, normals, [(1, 0), (0, 0), (0, 1), (1, 1)], [(0, 1, 2), (0, 2, 3)])
    assert np.allclose(mirrored.tangents, [(-1, 0, 0, -1)] * 4)
    rotated = make_submesh("q", positions, normals, [(0, 0), (0, 1), (-1, 1), (-1, 0)], [(0, 1, 2), (0, 2, 3)])
    assert np.allclose(rotated.tangents[:, :3], [(0, -1, 0)] * 4)  # u runs along -y here


@pytest.mark.parametrize("uvs", [[(0.5, 0.5)] * 4, [(0, 0), (1, 0), (2, 0), (3, 0)]])
def test_collapsed_uvs_fall_back_to_a_stable_frame(uvs):
    positions = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    part = make_submesh("q", positions, [(0, 0, 1)] * 4, uvs, [(0, 1, 2), (0, 2, 3)])
    t = part.tangents
    assert np.all(np.isfinite(t))
    assert np.allclose(np.linalg.norm(t[:, :3], axis=1), 1.0)
    assert np.allclose(t[:, 2], 0.0)  # orthogonal to the normal


def test_flat_variant_carries_true_face_normals():
    # A tent: two triangles meeting at a ridge, with smooth (averaged) vertex normals.
    positions = [(0, 0, 0), (1, 1, 0), (2, 0, 0), (1, 1, -1)]
    part = make_submesh("tent", positions, None, None, [(0, 1, 3), (1, 2, 3)])
    variant = MeshData("tent", (part,)).flat().parts[0]
    assert len(variant.positions) == 6
    expected = np.array([(-1, 1, 0), (1, 1, 0)]) / np.sqrt(2)
    assert np.allclose(variant.normals[:3], expected[0]) and np.allclose(variant.normals[3:], expected[1])


def test_zero_area_triangle_gets_a_finite_face_normal():
    part = make_submesh("sliver", [(0, 0, 0), (1, 0, 0), (2, 0, 0)], [(0, 0, 1)] * 3, None, [(0, 1, 2)])
    variant = MeshData("s", (part,)).flat().parts[0]
    assert np.all(np.isfinite(variant.normals)) and np.allclose(np.linalg.norm(variant.normals, axis=1), 1.0)


def test_wall_mesh_leaves_out_faces_between_walls_and_keeps_uvs_upright():
    config = make_config(
        """
        ####
        #P.#
        ####
        """
    )
    mesh = wall_mesh(config.arena).parts[0]
    walls = len(config.arena.wall_cells)
    p, n, uv, t = mesh.positions, mesh.normals, mesh.uvs, mesh.tangents
    tri = mesh.indices
    # 10 walls: 10 tops; sides only where a wall meets floor or the outside.
    tops = np.sum(np.all(n[tri[:, 0]] == UP, axis=1)) // 2
    assert tops == walls
    sides = len(tri) // 2 - tops
    # facing outwards: 4 north, 4 south, 3 west, 3 east; facing the two floor cells: 2 + 2 + 1 + 1
    assert sides == (4 + 4 + 3 + 3) + (2 + 2 + 1 + 1)
    for i in range(len(tri)):
        a, b, c = p[tri[i]]
        assert np.dot(np.cross(b - a, c - a), n[tri[i, 0]]) > 0  # counter-clockwise seen from outside
        if n[tri[i, 0]][1] == 0:
            d_uv = uv[tri[i, 1:]] - uv[tri[i, 0]]
            d_p = p[tri[i, 1:]] - p[tri[i, 0]]
            tangent, bitangent = np.linalg.solve(d_uv, d_p)
            assert np.allclose(bitangent, UP)  # v follows y: the bricks stand upright
            assert np.allclose(tangent, np.cross(-n[tri[i, 0]], UP))  # u runs to the right seen from outside
    assert np.allclose(t[:, 3], 1.0)


def top_areas(amplitude: float) -> np.ndarray:
    """Signed xz areas of every wall top triangle of a 20 x 20 block of walls, over a cycle of
    the party-mode sway (the reference's mirror of vertex_inputs.glsl), relative to unswayed."""
    from dodgeshade.reference.render import wobbled

    rows = ["#" * 20] * 9 + ["#" * 9 + "P" + "#" * 10] + ["#" * 20] * 10
    mesh = wall_mesh(make_config("\n".join(rows)).arena).parts[0]
    tops = mesh.indices[np.all(mesh.normals[mesh.indices[:, 0]] == UP, axis=1)]

    def areas(p):
        a, b, c = p[tops[:, 0]][:, [0, 2]], p[tops[:, 1]][:, [0, 2]], p[tops[:, 2]][:, [0, 2]]
        u, v = b - a, c - a
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    rest = areas(mesh.positions)
    return np.stack([areas(wobbled(mesh.positions, amplitude, phase)) / rest for phase in np.linspace(0, 1, 64)])


def test_the_largest_sway_the_schema_accepts_never_folds_a_wall_top():
    """Above about 0.42 the sway turns wall-top triangles over: layers of the top's plane at the
    same depth, which rounding picks between (the search's party_wobble case, 8 counts)."""
    from dodgeshade.config.keys import SCENE

    largest = SCENE.fields["lights"].fields["party"].fields["wobble_amplitude"].hi
    assert top_areas(largest).min() > 0.02
    assert top_areas(0.45).min() < 0  # the bound is where folding starts, not arbitrary


def test_player_loads_as_several_sub_meshes():
    mesh = load_obj(ROOT / "assets" / "player.obj", "player")
    assert len(mesh.parts) >= 2
    for part in mesh.parts:
        assert np.allclose(np.linalg.norm(part.normals, axis=1), 1.0, atol=1e-4)


def test_corrupt_mesh_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_bytes(b"v 0 0 0\nv 1 0 0\nf 1 2 9\n\x00\xff garbage")
    with pytest.raises(AssetError) as info:
        load_obj(bad, "bad")
    assert str(bad) in str(info.value)


def test_mesh_without_triangles_is_refused(tmp_path):
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing\nv 0 0 0\n")
    with pytest.raises(AssetError) as info:
        load_obj(empty, "empty")
    assert "no triangles" in str(info.value)
