"""The arena's walls as a grid of unit cells, for shadow rays walked cell by cell instead of
shadow maps (docs/shadows.md, "Walls").

The wall mesh (frame.meshes.wall_mesh) is one unit box per '#' cell of the map: cell (row r,
column c) spans x in [c, c + 1], z in [r, r + 1] and y in [0, HEIGHT], drawn as its top and
each side that does not face another wall cell. A shadow ray meets the walls exactly where it
passes through such a box, so a walk through the cells along the ray (a DDA over this grid)
shadows exactly, with no map: the GL lookup (shaders/wall_grid.glsl) walks it in float32, the
imitating reference (reference/wall_grid.py) walks it the same way, and the exact reference keeps
tracing the wall triangles. In party mode the walls sway (vertex_inputs.glsl: `wobbled`): then a
cell's box no longer holds its wall, and the walk tests the swayed triangles of the wall cells
within the sway's reach of the ray instead (each cell's exposed sides are recorded for that).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HEIGHT = 1.0  # the walls' height (frame.meshes.wall_mesh)
WALL = 1  # bit 0 of a cell: a wall cell
# bits 1 - 4: which of its sides the mesh draws (those that face no wall cell), in the order of
# the shader's side tests: +x, -x, +z, -z
SIDES = ((1, 0, 2), (-1, 0, 4), (0, 1, 8), (0, -1, 16))  # (dx, dz, bit)


@dataclass(frozen=True, eq=False)
class WallGrid:
    """The walls of a frame as cells: `cells[r, c]` holds WALL and the side bits; `mesh` is the
    draw (Draw.mesh) whose shadows the grid casts instead of the maps; `wobble` its party sway
    amplitude this frame (the phase is the frame's)."""

    mesh: str
    cells: np.ndarray  # (rows, columns) uint8
    wobble: float = 0.0

    @property
    def rows(self) -> int:
        return int(self.cells.shape[0])

    @property
    def columns(self) -> int:
        return int(self.cells.shape[1])

    @property
    def reach(self) -> float:
        """How far in x and z a swayed wall reaches past its cell (at its top)."""
        return abs(float(self.wobble)) * HEIGHT


def grid_cells(rows: int, columns: int, wall_cells) -> np.ndarray:
    """(rows, columns) uint8: WALL where a wall cell is, and the bits of its drawn sides."""
    wall = np.zeros((rows, columns), bool)
    for r, c in wall_cells:
        wall[r, c] = True
    padded = np.zeros((rows + 2, columns + 2), bool)
    padded[1:-1, 1:-1] = wall
    cells = wall.astype(np.uint8) * WALL
    for dx, dz, bit in SIDES:
        neighbour = padded[1 + dz : 1 + dz + rows, 1 + dx : 1 + dx + columns]
        cells |= (wall & ~neighbour).astype(np.uint8) * bit
    return cells


def arena_grid(arena, mesh: str = "walls") -> WallGrid:
    """The grid of a parsed arena (config.arena.Arena), as frame.meshes.wall_mesh builds its walls."""
    return WallGrid(mesh, grid_cells(arena.rows, arena.columns, arena.wall_cells))
