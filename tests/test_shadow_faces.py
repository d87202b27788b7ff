"""Which caster parts the shadow maps take front faces only of (docs/shadows.md, "Maps"): the
closure of a part, and the frame builder's per-frame rule (frame.shadow_faces), with the lights
near a caster that keep both faces and start their cube faces at NEAR_CLOSE."""

import numpy as np
import pytest
from conftest import CONFIGS

from dodgeshade.accuracy import scenes as s
from dodgeshade.config import load_config
from dodgeshade.frame.builder import FaceRule, FrameBuilder
from dodgeshade.frame.meshes import CLOSED, OPEN, OPEN_ON_FLOOR, SubMesh, part_closure
from dodgeshade.frame.scene import load_resources
from dodgeshade.frame.shadow_faces import CLEARANCE, NEAR_CLOSE, front_only_parts
from dodgeshade.frame.shadows import POINT_NEAR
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


def frame_with(wall_shadows="grid", **lights):
    overrides = {"shadows": {"wall_shadows": wall_shadows}} | ({"lights": lights} if lights else {})
    config = load_config(CONFIGS / "shadows.toml", overrides=overrides)
    builder = FrameBuilder(config, load_resources(config), 160, 120)
    game = Game(config)
    for _ in range(30):
        game.step(0)
    return builder, {d.mesh: d for d in builder.describe(game.state, 0).draws}


@pytest.mark.parametrize("wall_shadows", ["grid", "maps"])
def test_the_builder_takes_front_faces_of_closed_parts_and_of_the_walls_while_no_light_is_below(wall_shadows):
    # with the grid the walls cast through it, not the maps: the maps take no faces of them
    walls = (True,) if wall_shadows == "maps" else ()
    builder, draws = frame_with(wall_shadows)
    assert draws["walls"].casts_shadow and draws["walls"].shadow_front_only == walls
    assert draws["player:player.obj"].shadow_front_only == (True,) * 4
    assert draws["enemy:enemy.obj"].shadow_front_only == (True, False, True)
    assert not draws["floor"].casts_shadow and draws["floor"].shadow_front_only == ()
    assert draws["star:star.obj"].shadow_front_only == ()  # casts nothing
    # a light below the floor: the floor casts (both faces), and so must the walls, open at their foot
    builder, draws = frame_with(wall_shadows, point={"orbit_height": -0.5})
    assert draws["floor"].casts_shadow and draws["floor"].shadow_front_only == (False,)
    assert draws["walls"].shadow_front_only == ((False,) if wall_shadows == "maps" else ())
    assert (
        draws["player:player.obj"].shadow_front_only == (True,) * 4
    )  # closed: a line from below enters by a front face too


def test_a_mirroring_model_keeps_both_faces():
    builder, _ = frame_with()
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    no_lights = FaceRule([], set(), False)
    assert builder._front_only("player:player.obj", mirror[None], no_lights) == (False,) * 4
    raised = np.eye(4)
    raised[1, 3] = 0.5  # the walls' open foot off the floor plane
    assert builder._front_only("walls", raised[None], no_lights) == (False,)
    assert builder._front_only("walls", np.eye(4)[None], no_lights) == (True,)


def test_a_point_light_inside_on_or_near_a_closed_part_keeps_its_faces():
    """The cube of half-size CLEARANCE around a light meeting a part's box keeps both of its
    faces; just beyond it, front faces are enough again (the lines start outside the solid)."""
    mesh = s.box("b", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    at = np.eye(4)[None]

    def front(light):
        return front_only_parts(mesh, at, 0.0, [light], False)[0]

    assert front((3.0, 0.5, 0.5))
    for light in ((0.5, 0.5, 0.5), (0.5, 1.0, 0.5), (0.5, 1.0 + 0.5 * POINT_NEAR, 0.5), (1.0 + CLEARANCE, 0.5, 0.5)):
        assert not front(light), light
    assert front((1.0 + CLEARANCE * 1.001, 0.5, 0.5))
    assert front_only_parts(mesh, at, 0.0, [], False) == (True,)  # no point light with maps
    moved = s.translate(5.0, 0.0, 0.0)[None]  # the model moves the box, and the test with it
    assert front_only_parts(mesh, moved, 0.0, [(0.5, 0.5, 0.5)], False) == (True,)
    assert front_only_parts(mesh, moved, 0.0, [(5.5, 0.5, 0.5)], False) == (False,)


def test_the_walls_are_near_a_light_only_beside_their_own_chunks():
    """The walls are one part; their cover boxes are their chunks', so a light in an open
    corridor far from a wall keeps their front faces, and one inside a wall cell does not. The
    party sway widens the boxes."""
    config = load_config(CONFIGS / "shadows.toml")
    walls = load_resources(config).meshes["walls"]
    cell = config.arena.wall_cells[0]  # (row, column): the cell spans x c..c+1, z r..r+1
    inside = (cell[1] + 0.5, 0.5, cell[0] + 0.5)
    assert front_only_parts(walls, np.eye(4)[None], 0.0, [inside], False) == (False,)
    above = (cell[1] + 0.5, 1.0 + 1.5 * CLEARANCE, cell[0] + 0.5)  # over the wall tops (y = 1)
    assert front_only_parts(walls, np.eye(4)[None], 0.0, [above], False) == (True,)
    boxes = walls.cover_boxes(0.0)[0]
    assert len(boxes) == len(walls.chunks) and len(boxes) > 20
    swayed = walls.cover_boxes(0.3)[0]
    assert all(w[0][0] == b[0][0] - 0.3 and w[1][2] == b[1][2] + 0.3 for w, b in zip(swayed, boxes))


def test_the_builder_keeps_both_faces_and_starts_the_maps_nearer_for_lights_inside_the_player():
    """Both point lights at the player's centre, 0.4 up: inside its body (y 0.12 - 0.46) and
    within reach of its limbs (up to 0.4); the head (from 0.465) and eyes keep front faces."""
    builder, draws = frame_with(point={"orbit_radius": 0.0, "orbit_height": 0.4})
    assert draws["player:player.obj"].shadow_front_only == (True, True, False, False)  # eyes, head, limbs, body
    config = load_config(
        CONFIGS / "shadows.toml", overrides={"lights": {"point": {"orbit_radius": 0.0, "orbit_height": 0.4}}}
    )
    game = Game(config)
    for _ in range(30):
        game.step(0)
    frame = FrameBuilder(config, load_resources(config), 160, 120).describe(game.state, 0)
    for faces in frame.shadows.points:
        face = next(f for f in faces if f is not None)
        p = face.projection
        assert p[2][3] / (p[2][2] - 1.0) == NEAR_CLOSE  # the projection's near distance
    _, draws = frame_with()
    assert draws["player:player.obj"].shadow_front_only == (True,) * 4  # the lights orbit 1.2 away
    config = load_config(CONFIGS / "shadows.toml")
    frame = FrameBuilder(config, load_resources(config), 160, 120).describe(Game(config).state, 0)
    p = next(f for f in frame.shadows.points[0] if f is not None).projection
    assert abs(p[2][3] / (p[2][2] - 1.0) - POINT_NEAR) < 1e-15
