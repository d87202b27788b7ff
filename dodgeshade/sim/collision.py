"""A circle moving on the wall grid, one axis at a time (so that it slides along walls).

A move that would make the circle overlap a solid cell stops it just short of that cell:
at the x where the circle touches the cell's edge at the circle's current z distance from
it (so the circle rounds a corner smoothly). Steps are split so that none exceeds half the
radius, so a fast mover can never skip a wall cell.
"""

from __future__ import annotations

import math

SKIN = 1e-9  # a resolved circle ends this far short of the wall, so it never overlaps by rounding


def move_axis(a: float, b: float, delta: float, r: float, along_x: bool, solid: bytes, columns: int, rows: int):
    """Move coordinate `a` by `delta` (`b` is the other coordinate, fixed).

    `along_x` says whether `a` is x (then b is z) or z (then b is x). Returns the new `a` and
    whether a wall stopped the move. Movers stay on walkable cells of a closed map, so every
    cell looked at here lies inside the grid and coordinates are positive (int() floors them).
    A sweep longer than the grid (a look-ahead) is cut at the grid's edge: the map's border
    walls stop it before that.
    """
    target = a + delta
    if delta > 0.0:
        first, last = int(a - r), int(target + r)
    else:
        first, last = int(target - r), int(a + r)
    first, last = max(first, 0), min(last, (columns if along_x else rows) - 1)
    r2 = r * r
    result = target
    for cb in range(int(b - r), int(b + r) + 1):
        # distance from b to this row (or column) of cells along the fixed axis
        d = cb - b if b < cb else (b - cb - 1 if b > cb + 1 else 0.0)
        if d >= r:
            continue
        half = math.sqrt(r2 - d * d)
        for ca in range(first, last + 1):
            if not (solid[cb * columns + ca] if along_x else solid[ca * columns + cb]):
                continue
            if delta > 0.0:
                if ca + 0.5 > a and result > ca - half - SKIN:
                    result = ca - half - SKIN
            elif ca + 0.5 < a and result < ca + 1 + half + SKIN:
                result = ca + 1 + half + SKIN
    if (delta > 0.0 and result < a) or (delta < 0.0 and result > a):
        result = a
    return result, result != target


def move_circle(x: float, z: float, dx: float, dz: float, r: float, solid: bytes, columns: int, rows: int):
    """Move a circle by (dx, dz): x first, then z. Returns (x, z, blocked_x, blocked_z)."""
    longest = max(abs(dx), abs(dz))
    steps = 1 if longest <= 0.5 * r else math.ceil(longest / (0.5 * r))
    sx, sz = dx / steps, dz / steps
    blocked_x = blocked_z = False
    for _ in range(steps):
        if sx != 0.0 and not blocked_x:
            x, hit = move_axis(x, z, sx, r, True, solid, columns, rows)
            blocked_x = blocked_x or hit
        if sz != 0.0 and not blocked_z:
            z, hit = move_axis(z, x, sz, r, False, solid, columns, rows)
            blocked_z = blocked_z or hit
    return x, z, blocked_x, blocked_z


def overlaps_wall(x: float, z: float, r: float, solid: bytes, columns: int, rows: int, tolerance: float = 0.0) -> bool:
    """True if a circle at (x, z) overlaps any solid cell by more than `tolerance`."""
    reach = r - tolerance
    for row in range(math.floor(z - r), math.floor(z + r) + 1):
        for col in range(math.floor(x - r), math.floor(x + r) + 1):
            if 0 <= row < rows and 0 <= col < columns and not solid[row * columns + col]:
                continue
            px = min(max(x, col), col + 1)
            pz = min(max(z, row), row + 1)
            if (x - px) * (x - px) + (z - pz) * (z - pz) < reach * reach:
                return True
    return False
