"""The walls' shadows walked through their grid of cells (docs/shadows.md, "Walls"): the grid
holds the sides the wall mesh draws, the walk (reference/wall_grid.py, GL's in float64) is exact
shadow rays through the wall triangles, still and swayed, up to its ties; the shader's constants
are the imitation's; GL's frames against exact near shadow edges meet issue 28's target with the
grid and miss it with the walls in the maps."""

import re

import numpy as np
import pytest
from conftest import CONFIGS, ROOT

from dodgeshade.accuracy.shadow_study import meets_target, near_edge
from dodgeshade.accuracy.study import GL, SceneSpec, scene_frames
from dodgeshade.config import load_config
from dodgeshade.frame.meshes import wall_mesh
from dodgeshade.frame.wall_grid import SIDES, WALL, WallGrid, arena_grid
from dodgeshade.reference import wall_grid as walk
from dodgeshade.reference.rays import RayScene
from dodgeshade.reference.render import ReferenceRenderer

NUDGE = 3e-4  # a ray whose exact answer changes when its origin moves this far is a tie of the walk's WALL_EPS


def default_grid():
    arena = load_config(CONFIGS / "shadows.toml").arena
    return arena, arena_grid(arena)


def test_the_grid_holds_each_wall_cell_and_the_sides_the_wall_mesh_draws():
    arena, grid = default_grid()
    assert grid.cells.shape == (arena.rows, arena.columns)
    assert {tuple(rc) for rc in np.argwhere(grid.cells & WALL)} == {tuple(rc) for rc in arena.wall_cells}
    sides = sum(int(((grid.cells & bit) != 0).sum()) for _, _, bit in SIDES)
    quads = sum(p.indices.size for p in wall_mesh(arena).parts) // 6
    assert quads == sides + len(arena.wall_cells)  # every cell's top, and the sides facing no wall
    r, c = 1, 2  # an inner wall cell with walls on both sides in x: no +-x sides drawn
    cells = walk_cells([(r, c - 1), (r, c), (r, c + 1)])
    assert cells[r, c] == WALL | 8 | 16


def walk_cells(walls, rows=3, columns=5):
    from dodgeshade.frame.wall_grid import grid_cells

    return grid_cells(rows, columns, walls)


def test_the_shaders_constants_are_the_imitations():
    text = (ROOT / "shaders" / "wall_grid.glsl").read_text()

    def constant(name):
        return float(re.search(rf"const float {name} = ([0-9.e+-]+);", text).group(1))

    assert constant("WALL_EPS") == walk.WALL_EPS
    assert constant("EDGE_SLACK") == walk.EDGE_SLACK
    assert constant("WALL_HEIGHT") == walk.HEIGHT


def wall_triangles(arena, wobble=0.0, phase=0.0):
    mesh = wall_mesh(arena)
    tris = np.concatenate([walk._sway(p.positions, wobble, phase)[p.indices.reshape(-1, 3)] for p in mesh.parts])
    return tris


def exact_occluded(scene, o, d, t_end, light):
    far = np.where(np.isfinite(t_end), t_end, 1e6)
    kw = {"towards": light} if light is not None else {"along": d[0]}
    return scene.occluded(o, d, np.full(len(o), 1e-9), far, np.full(len(o), -1), **kw)


def rays(rng, arena, grid, n=4000):
    """Floor points off the wall cells (normal up), with the sun's and two point lights' rays."""
    x = rng.uniform(0.0, arena.columns, 3 * n)
    z = rng.uniform(0.0, arena.rows, 3 * n)
    free = (grid.cells[z.astype(int), x.astype(int)] & WALL) == 0
    p = np.c_[x, np.zeros_like(x), z][free][:n]
    normal = np.tile([0.0, 1.0, 0.0], (len(p), 1))
    cases = []
    for sun in ((0.6, 0.5, 0.3), (-0.2, 0.35, -0.9), (0.05, 0.9, 0.4)):
        d = np.tile(np.array(sun) / np.linalg.norm(sun), (len(p), 1))
        cases.append((p, normal, d, np.full(len(p), np.inf), None))
    for light in ((1.5, 0.4, 1.5), (9.5, 0.8, 6.5)):
        to = np.array(light) - p
        dist = np.linalg.norm(to, axis=1)
        cases.append((p, normal, to / dist[:, None], dist, light))
    return cases


def disagreements(grid, arena, rng, phase=0.0, enough=None):
    """(disagreeing, not explained by a tie, shadowed, rays) over every case (ties looked for
    until `enough` are unexplained)."""
    scene = RayScene(wall_triangles(arena, grid.wobble, phase))
    bad = unexplained = shadowed = total = 0
    for p, n, d, t_end, light in rays(rng, arena, default_grid()[1]):
        lit, unsure = walk.wall_lit(grid, phase, p, n, d, t_end)
        exact = exact_occluded(scene, p, d, t_end, light)
        differ = (lit == 0.0) != exact
        shadowed += int(exact.sum())
        total += len(p)
        bad += int(differ.sum())
        for k in np.flatnonzero(differ & ~unsure):
            if enough is not None and unexplained >= enough:
                break
            tie = False
            for step in np.eye(3)[[0, 0, 1, 2, 2]] * np.array([[1], [-1], [1], [1], [-1]]) * NUDGE:
                q = p[k : k + 1] + step
                dk = d[k : k + 1]
                tk = t_end[k : k + 1]
                if light is not None:
                    to = np.array(light) - q
                    tk = np.linalg.norm(to, axis=1)
                    dk = to / tk[:, None]
                tie |= bool(exact_occluded(scene, q, dk, tk, light)[0]) != bool(exact[k])
            unexplained += not tie
    return bad, unexplained, shadowed, total


@pytest.mark.parametrize("wobble, phase", [(0.0, 0.0), (0.3, 0.37)])
def test_the_walk_is_exact_shadow_rays_through_the_wall_triangles(wobble, phase, rng):
    arena, grid = default_grid()
    grid = WallGrid(grid.mesh, grid.cells, wobble)
    bad, unexplained, shadowed, total = disagreements(grid, arena, rng, phase)
    assert 0.1 * total < shadowed < 0.9 * total  # both answers well represented
    assert unexplained == 0 and bad <= 0.002 * total, (bad, unexplained, total)
    print(f"{bad} of {total} rays disagree, every one a tie")


def test_a_wrong_grid_is_caught_by_the_comparison(rng):
    """The comparison above can fail: the grid shifted by one column disagrees on many rays."""
    arena, grid = default_grid()
    shifted = WallGrid(grid.mesh, np.roll(grid.cells, 1, axis=1))
    bad, unexplained, _, total = disagreements(shifted, arena, rng, enough=100)
    assert bad > 0.02 * total and unexplained == 100


def test_wall_shadows_maps_puts_the_walls_back_in_the_maps():
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.frame.scene import load_resources
    from dodgeshade.sim.game import Game

    for mode in ("grid", "maps"):
        config = load_config(CONFIGS / "shadows.toml", overrides={"shadows": {"wall_shadows": mode}})
        frame = FrameBuilder(config, load_resources(config), 160, 120).describe(Game(config).state, 0)
        walls = next(d for d in frame.draws if d.mesh == "walls")
        assert walls.casts_shadow
        assert (frame.shadows.walls is None) == (mode == "maps")
        assert frame.shadows.in_maps(walls) == (mode == "maps")


@pytest.mark.parametrize("size", [(160, 120)])
def test_grid_shadows_meet_the_edge_target_against_exact_and_the_maps_do_not(size):
    """Issue 28's target near shadow edges (mean <= 0.3 counts, <= 1% of pixels over 1;
    shadow_study.near_edge, exact's ties apart): the shadows scene's frames 0 (its sun in the
    planes of the walls' +-z faces, whose exact rays are ties), 40 (the follow camera) and 80
    (party mode: the swayed walk). Measured (Mesa 22.3.6): grid 0.006 / 0.01%, 0.003 / 0.02%,
    0.006 / 0.04%; the walls in the maps 0.045 / 0.23%, 0.18 / 1.6%, 0.28 / 2.3%. Frame 0's
    ties are a class of their own, hundreds of pixels, which the measure must not count."""
    spec = SceneSpec(str(CONFIGS / "shadows.toml"), str(ROOT / "tests/golden/inputs/shadows.inputs"), "0:81:40", size)
    results = {}
    for mode in ("grid", "maps"):
        frames, resources, caps = scene_frames(spec, "auto", "exact", overrides={"shadows": {"wall_shadows": mode}})
        assert [f.index for f in frames] == [0, 40, 80]
        if mode == "grid":
            assert frames[1].shadows.walls.wobble == 0.0 and frames[2].shadows.walls.wobble != 0.0  # the swayed walk
        gl = GL().renderer(resources, *size, 1, "classic", caps, frames[0].shadows.settings)
        exact = ReferenceRenderer(resources, 1, shadows="exact")
        try:
            results[mode] = [near_edge([gl.render(f)[0].copy()], [exact.render(f)]) for f in frames]
        finally:
            gl.delete()
    for near in results["grid"]:
        assert meets_target(near), results
    assert results["grid"][0]["ties"]["pixels"] > 100 and results["grid"][1]["ties"]["pixels"] == 0, results
    assert not all(meets_target(near) for near in results["maps"]), results


def test_the_config_hash_counts_wall_shadows_only_away_from_its_default():
    """Input scripts and hash logs recorded against configs/shadows.toml before the key keep
    their hash (tests/golden/inputs/shadows.inputs names it); "maps" is another config."""
    from dodgeshade.inputs.script import read_script

    recorded = read_script(ROOT / "tests/golden/inputs/shadows.inputs").config_sha256
    assert load_config(CONFIGS / "shadows.toml").sha256 == recorded
    assert load_config(CONFIGS / "shadows.toml", overrides={"shadows": {"wall_shadows": "grid"}}).sha256 == recorded
    assert load_config(CONFIGS / "shadows.toml", overrides={"shadows": {"wall_shadows": "maps"}}).sha256 != recorded
