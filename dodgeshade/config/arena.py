"""The ASCII arena map: parsing, and the checks that make it playable.

Row r, column c (counted from 0 here, from 1 in messages) is the cell centred at
(x = c + 0.5, z = r + 0.5).
"""

from __future__ import annotations

from dataclasses import dataclass

from dodgeshade.config.keys import MAX_MAP_COLUMNS, MAX_MAP_ROWS
from dodgeshade.errors import ConfigError

WALL = "#"
FLOOR = "."
PLAYER = "P"
ENEMY = "E"
ITEM = "I"
OUTSIDE = " "
CELL_KINDS = (WALL, FLOOR, PLAYER, ENEMY, ITEM, OUTSIDE)
WALKABLE = (FLOOR, PLAYER, ENEMY, ITEM)


@dataclass(frozen=True)
class Arena:
    rows: int
    columns: int
    cells: tuple[str, ...]  # one string per row, padded with spaces to `columns`
    solid: bytes  # row-major, 1 where a wall or the outside is
    player_start: tuple[int, int]
    enemy_cells: tuple[tuple[int, int], ...]  # in reading order
    item_cells: tuple[tuple[int, int], ...]
    wall_cells: tuple[tuple[int, int], ...]
    floor_cells: tuple[tuple[int, int], ...]  # every walkable cell

    def is_solid(self, row: int, col: int) -> bool:
        if 0 <= row < self.rows and 0 <= col < self.columns:
            return self.solid[row * self.columns + col] == 1
        return True

    def kind(self, row: int, col: int) -> str:
        if 0 <= row < self.rows and 0 <= col < self.columns:
            return self.cells[row][col]
        return OUTSIDE


def where(row: int, col: int) -> str:
    return f"arena.map row {row + 1}, column {col + 1}"


def parse_arena(text: str, path: str) -> Arena:
    lines = text.split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    while lines and not lines[0].strip():
        lines.pop(0)
    if not lines:
        raise ConfigError(
            "the arena map is empty; give arena.map as a multi-line string of # . P E I and spaces.",
            path=path,
            where="key arena.map",
        )
    if len(lines) > MAX_MAP_ROWS:
        raise ConfigError(
            f"the map has {len(lines)} rows; at most {MAX_MAP_ROWS} are allowed.", path=path, where="key arena.map"
        )
    columns = max(len(line) for line in lines)
    if columns > MAX_MAP_COLUMNS:
        raise ConfigError(
            f"the map is {columns} columns wide; at most {MAX_MAP_COLUMNS} are allowed.",
            path=path,
            where="key arena.map",
        )
    cells = tuple(line.ljust(columns) for line in lines)
    for r, line in enumerate(cells):
        for c, ch in enumerate(line):
            if ch not in CELL_KINDS:
                raise ConfigError(
                    f"unknown map character {ch!r}; expected one of '#' wall, '.' floor, 'P' player start, "
                    "'E' enemy spawn, 'I' item spawn, ' ' outside.",
                    path=path,
                    where=where(r, c),
                )
    rows = len(cells)
    _check_closed(cells, rows, columns, path)
    starts = [(r, c) for r in range(rows) for c in range(columns) if cells[r][c] == PLAYER]
    if not starts:
        raise ConfigError("the map has no player start; put one 'P' on a floor cell.", path=path, where="key arena.map")
    if len(starts) > 1:
        (r1, c1), (r2, c2) = starts[0], starts[1]
        raise ConfigError(
            f"the map has {len(starts)} player starts (the first two at row {r1 + 1}, column {c1 + 1} and "
            f"row {r2 + 1}, column {c2 + 1}); keep exactly one 'P'.",
            path=path,
            where="key arena.map",
        )

    def cells_of(kind):
        return tuple((r, c) for r in range(rows) for c in range(columns) if cells[r][c] == kind)

    solid = bytes(0 if cells[r][c] in WALKABLE else 1 for r in range(rows) for c in range(columns))
    return Arena(
        rows=rows,
        columns=columns,
        cells=cells,
        solid=solid,
        player_start=starts[0],
        enemy_cells=cells_of(ENEMY),
        item_cells=cells_of(ITEM),
        wall_cells=cells_of(WALL),
        floor_cells=tuple((r, c) for r in range(rows) for c in range(columns) if cells[r][c] in WALKABLE),
    )


def _check_closed(cells, rows, columns, path):
    for r in range(rows):
        for c in range(columns):
            if cells[r][c] not in WALKABLE:
                continue
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                rr, cc = r + dr, c + dc
                inside = 0 <= rr < rows and 0 <= cc < columns
                if not inside or cells[rr][cc] == OUTSIDE:
                    found = "the edge of the map" if not inside else f"the outside at row {rr + 1}, column {cc + 1}"
                    raise ConfigError(
                        f"the map is not closed: the walkable cell {cells[r][c]!r} touches {found}; "
                        "surround every walkable cell with '#' walls.",
                        path=path,
                        where=where(r, c),
                    )
