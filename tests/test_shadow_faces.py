"""Which caster parts the shadow maps take front faces only of (docs/shadows.md, "Maps"): the
closure of a part, and the frame builder's per-frame rule."""

import numpy as np
from conftest import CONFIGS

from dodgeshade.accuracy import scenes as s
from dodgeshade.config import load_config
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.meshes import CLOSED, OPEN, OPEN_ON_FLOOR, SubMesh, part_closure
from dodgeshade.frame.scene import load_resources
from dodgeshade.sim.game import Game


def unit_box(y0=0.0) -> SubMesh:
    """A unit box standing on y = y0, four vertices per face (so welding by position matters)."""
    return s.box("b", (0.0, y0, 0.0), (1.0, y0 + 1.0, 1.0)).parts[0]


def without_face(part: SubMesh, axis: int, value: float) -> SubMesh:
    keep = ~np.all(part.positions[part.indices][:, :, axis] == value, axis=1)
    return SubMesh(part.name, part.positions, part.normals, part.uvs, part.tangents, part.indices[keep])


def test_a_box_is_closed_and_loses_it_with_a_face_or_a_flipped_triangle():
    box = unit_box()
    assert part_closure(box) == CLOSED
    assert part_closure(without_face(box, 1, 0.0)) == OPEN_ON_FLOOR  # its foot on the floor plane
    assert part_closure(without_face(unit_box(0.5), 1, 0.5)) == OPEN  # open above the floor
    assert part_closure(without_face(box, 1, 1.0)) == OPEN  # open at the top
    flipped = box.indices.copy()
    flipped[0] = flipped[0][::-1]
    assert part_closure(SubMesh("b", box.positions, box.normals, box.uvs, box.tangents, flipped)) == OPEN
    inside_out = box.indices[:, ::-1]  # closed, but a line from outside enters it by a back face
    assert part_closure(SubMesh("b", box.positions, box.normals, box.uvs, box.tangents, inside_out)) == OPEN
    doubled = np.concatenate([box.indices, box.indices[:1]])  # an edge shared by three triangles
    assert part_closure(SubMesh("b", box.positions, box.normals, box.uvs, box.tangents, doubled)) == OPEN


def test_the_bundled_casters_closures():
    resources = load_resources(load_config(CONFIGS / "shadows.toml"))
    meshes = resources.meshes
    assert set(meshes["player:player.obj"].closures()) == {CLOSED}
    assert meshes["enemy:enemy.obj"].closures() == (CLOSED, OPEN, CLOSED)  # its middle part is open
    assert meshes["walls"].closures() == (OPEN_ON_FLOOR,)  # no foot: the floor closes them
    assert meshes["item:item.obj"].closures() == (CLOSED,)


def frame_with(**lights):
    config = load_config(CONFIGS / "shadows.toml", overrides={"lights": lights} if lights else None)
    builder = FrameBuilder(config, load_resources(config), 160, 120)
    game = Game(config)
    for _ in range(30):
        game.step(0)
    return builder, {d.mesh: d for d in builder.describe(game.state, 0).draws}


def test_the_builder_takes_front_faces_of_closed_parts_and_of_the_walls_while_no_light_is_below():
    builder, draws = frame_with()
    assert draws["walls"].shadow_front_only == (True,)
    assert draws["player:player.obj"].shadow_front_only == (True,) * 4
    assert draws["enemy:enemy.obj"].shadow_front_only == (True, False, True)
    assert not draws["floor"].casts_shadow and draws["floor"].shadow_front_only == ()
    assert draws["star:star.obj"].shadow_front_only == ()  # casts nothing
    # a light below the floor: the floor casts (both faces), and so must the walls, open at their foot
    builder, draws = frame_with(point={"orbit_height": -0.5})
    assert draws["floor"].casts_shadow and draws["floor"].shadow_front_only == (False,)
    assert draws["walls"].shadow_front_only == (False,)
    assert (
        draws["player:player.obj"].shadow_front_only == (True,) * 4
    )  # closed: a line from below enters by a front face too


def test_a_mirroring_model_keeps_both_faces():
    builder, _ = frame_with()
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    assert builder._front_only("player:player.obj", mirror[None], False) == (False,) * 4
    raised = np.eye(4)
    raised[1, 3] = 0.5  # the walls' open foot off the floor plane
    assert builder._front_only("walls", raised[None], False) == (False,)
    assert builder._front_only("walls", np.eye(4)[None], False) == (True,)
