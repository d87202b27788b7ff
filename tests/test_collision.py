"""Circle-against-grid collision on its own: where a move stops, which axis was blocked, and
the overlap test the rule tests use as their oracle (sim/collision.py)."""

import math

import pytest

from dodgeshade.sim.collision import SKIN, move_axis, move_circle, overlaps_wall

GRID = [
    "#########",
    "#.......#",
    "#.......#",
    "#....#..#",
    "#.......#",
    "#########",
]
ROWS, COLUMNS = len(GRID), len(GRID[0])
SOLID = bytes(1 if ch == "#" else 0 for row in GRID for ch in row)


def axis(a, b, delta, r=0.3, along_x=True):
    return move_axis(a, b, delta, r, along_x, SOLID, COLUMNS, ROWS)


def test_a_free_move_goes_all_the_way():
    assert axis(2.5, 1.5, 0.1) == (2.6, False)
    assert axis(2.5, 1.5, -0.1) == (2.4, False)
    assert axis(1.5, 2.5, 0.2, along_x=False) == (1.7, False)


@pytest.mark.parametrize("b, d", [(3.5, 0.0), (3.05, 0.0), (3.95, 0.0), (2.9, 0.1), (4.15, 0.15), (2.75, 0.25)])
def test_moving_right_into_a_cell_stops_where_the_circle_touches_it(b, d):
    # The solid cell at row 3, column 5 spans x 5..6, z 3..4; d is b's distance from that row.
    x, hit = axis(4.5, b, 0.9)
    assert hit and x == pytest.approx(5 - math.sqrt(0.09 - d * d) - SKIN, abs=1e-12)
    assert not overlaps_wall(x, b, 0.3, SOLID, COLUMNS, ROWS)


def test_moving_left_and_along_z_stop_on_the_far_sides():
    x, hit = axis(6.5, 3.5, -0.9)
    assert hit and x == pytest.approx(6 + 0.3 + SKIN, abs=1e-12)
    z, hit = axis(2.5, 5.5, 0.9, along_x=False)  # down onto the cell at row 3, column 5
    assert hit and z == pytest.approx(3 - 0.3 - SKIN, abs=1e-12)
    z, hit = axis(4.5, 5.5, -0.9, along_x=False)  # up onto it
    assert hit and z == pytest.approx(4 + 0.3 + SKIN, abs=1e-12)


def test_a_row_out_of_reach_does_not_block():
    assert axis(4.5, 2.69, 0.9) == (pytest.approx(5.4), False)  # 0.31 above the cell's top edge
    assert axis(4.5, 4.31, 0.9) == (pytest.approx(5.4), False)


def test_a_wall_behind_does_not_pull_the_mover_back():
    # The outer wall (column 0) is behind a mover heading right: it moves on, unblocked.
    assert axis(1.3 + SKIN, 1.5, 0.05) == (pytest.approx(1.35 + SKIN), False)
    # Already touching the wall ahead: stays where it is, blocked.
    x0 = 8 - 0.3 - SKIN
    assert axis(x0, 1.5, 0.05) == (x0, True)


def test_a_fast_mover_is_stopped_by_the_first_wall_not_beyond_it():
    x, z, bx, bz = move_circle(1.5, 3.5, 6.0, 0.0, 0.3, SOLID, COLUMNS, ROWS)
    assert (bx, bz) == (True, False) and z == 3.5
    assert x == pytest.approx(5 - 0.3 - SKIN, abs=1e-12)


def test_a_diagonal_move_slides_along_the_wall_it_meets():
    # x is blocked by the cell at column 5; z goes on down the full distance.
    x, z, bx, bz = move_circle(4.5, 3.5, 1.0, 0.5, 0.3, SOLID, COLUMNS, ROWS)
    assert bx and not bz
    assert x == pytest.approx(5 - 0.3 - SKIN, abs=1e-12) and z == pytest.approx(4.0)


def test_a_move_is_split_into_steps_of_at_most_half_the_radius():
    # Small enough for one step: exactly the free move.
    assert move_circle(2.5, 1.5, 0.15, 0.0, 0.3, SOLID, COLUMNS, ROWS) == (pytest.approx(2.65), 1.5, False, False)
    # z first blocked, then x still free: each axis keeps its own flag.
    x, z, bx, bz = move_circle(2.5, 1.5, 0.4, -2.0, 0.3, SOLID, COLUMNS, ROWS)
    assert (bx, bz) == (False, True) and x == pytest.approx(2.9) and z == pytest.approx(1.3 + SKIN, abs=1e-12)
    assert move_circle(2.5, 1.5, 0.0, 0.0, 0.3, SOLID, COLUMNS, ROWS) == (2.5, 1.5, False, False)


@pytest.mark.parametrize(
    "x, z, expected",
    [
        (1.5, 1.5, False),  # a cell's middle, clear of every wall
        (1.29, 1.5, True),
        (1.31, 1.5, False),  # the wall at column 0, head on
        (4.8, 2.8, True),
        (4.75, 2.75, False),  # the corner (5, 3) of the middle cell: 0.283 and 0.354 away
        (5.5, 2.71, True),
        (5.5, 4.29, True),
        (6.29, 3.5, True),
        (6.31, 3.5, False),
        (4.79, 4.21, True),
        (4.77, 4.23, False),  # its bottom-left corner (5, 4): 0.297 and 0.325 away
    ],
)
def test_overlap_is_measured_to_the_nearest_point_of_each_solid_cell(x, z, expected):
    assert overlaps_wall(x, z, 0.3, SOLID, COLUMNS, ROWS) is expected


def test_overlap_tolerance_and_cells_outside_the_grid():
    assert overlaps_wall(1.25, 1.5, 0.3, SOLID, COLUMNS, ROWS, tolerance=0.06) is False  # 0.05 in: tolerated
    assert overlaps_wall(1.25, 1.5, 0.3, SOLID, COLUMNS, ROWS, tolerance=0.04) is True
    open_grid = bytes(4)  # 2 x 2, nothing solid: outside the grid counts as solid
    assert overlaps_wall(1.0, 1.0, 0.3, open_grid, 2, 2) is False
    assert overlaps_wall(0.2, 1.0, 0.3, open_grid, 2, 2) is True
    assert overlaps_wall(1.0, 1.85, 0.3, open_grid, 2, 2) is True


def test_exact_tangency_is_not_overlap_and_does_not_block():
    # r = 0.25 and quarter coordinates: every distance here is exact in binary.
    assert overlaps_wall(1.25, 1.5, 0.25, SOLID, COLUMNS, ROWS) is False  # touching the wall at x = 1
    assert axis(4.5, 2.75, 0.9, r=0.25) == (pytest.approx(5.4), False)  # passes the cell's corner row at d = r
    assert axis(4.5, 3.5, 0.25, r=0.25) == (4.75 - SKIN, True)  # a move that ends touching stops SKIN short


def test_the_nearest_of_two_cells_ahead_stops_a_long_move():
    assert axis(4.5, 3.5, 4.0) == (pytest.approx(5 - 0.3 - SKIN, abs=1e-12), True)  # not the wall at column 8


def test_cells_behind_the_mover_never_block_it():
    # Diagonally next to the cell at row 3, column 5, clear of it by 0.02 (0.32 from its corner).
    assert not overlaps_wall(4.75, 2.8, 0.3, SOLID, COLUMNS, ROWS)
    assert axis(4.75, 2.8, -0.1) == (pytest.approx(4.65), False)  # moving away to the left
    assert axis(6.25, 2.8, 0.1) == (pytest.approx(6.35), False)  # beyond its right side, moving away


def test_a_corner_only_blocks_as_far_as_the_circle_reaches_it():
    half = math.sqrt(0.09 - 0.0625)  # the circle's half-chord at 0.25 from the cell's row
    assert axis(7.5, 2.75, -1.3) == (pytest.approx(6.2), False)  # ends short of 6 + half: free
    x, hit = axis(7.5, 2.75, -1.4)
    assert hit and x == pytest.approx(6 + half + SKIN, abs=1e-12)


def test_a_mover_closer_than_the_skin_is_held_not_pushed_back():
    a = 8 - 0.3 - SKIN / 2
    assert axis(a, 1.5, 0.05) == (a, True)
    a = 1 + 0.3 + SKIN / 2
    assert axis(a, 1.5, -0.05) == (a, True)


def test_steps_never_exceed_half_the_radius_and_a_still_axis_is_not_moved(monkeypatch):
    from dodgeshade.sim import collision

    calls = []
    real = collision.move_axis
    monkeypatch.setattr(collision, "move_axis", lambda *args: calls.append(args[2:5]) or real(*args))
    collision.move_circle(2.5, 1.5, 0.4, 0.0, 0.3, SOLID, COLUMNS, ROWS)
    assert calls == [(pytest.approx(0.4 / 3), 0.3, True)] * 3  # ceil(0.4 / 0.15) steps, z never moved
    calls.clear()
    collision.move_circle(2.5, 1.5, 0.0, -0.15, 0.3, SOLID, COLUMNS, ROWS)
    assert calls == [(-0.15, 0.3, False)]  # exactly half the radius: one step
    calls.clear()
    collision.move_circle(2.5, 1.5, 1.0, 0.5, 0.2, SOLID, COLUMNS, ROWS)
    assert calls == [(0.1, 0.2, True), (0.05, 0.2, False)] * 10


def test_outside_the_grid_on_the_right_counts_as_solid():
    open_grid = bytes(4)
    assert overlaps_wall(1.85, 0.5, 0.3, open_grid, 2, 2) is True  # column 2 is outside, not row 1's first cell


def test_touching_a_scanned_cell_is_not_overlap():
    # r = 0.25 at x = 7.75: the column at x = 8 is scanned and exactly touched.
    assert overlaps_wall(7.75, 1.5, 0.25, SOLID, COLUMNS, ROWS) is False
    assert overlaps_wall(7.76, 1.5, 0.25, SOLID, COLUMNS, ROWS) is True


def test_a_sweep_longer_than_the_grid_is_cut_at_its_edge_on_either_axis():
    # Open grids (no border walls), so that only the cut decides what is looked at: along x
    # the sweep must stop at the last column, not wrap into the next row's first cell; along
    # z it must reach the last row, however few columns there are.
    wide = bytes(1 if ch == "#" else 0 for ch in "...." + "#...")
    assert move_axis(1.5, 0.5, 10.0, 0.3, True, wide, 4, 2) == (11.5, False)
    tall = bytes(1 if ch == "#" else 0 for ch in ".." + ".." + ".." + "#.")
    assert move_axis(0.5, 0.5, 10.0, 0.3, False, tall, 2, 4) == (3 - 0.3 - SKIN, True)
