"""Generated scenes for the scaling sweeps: an open room with N enemies, or a room with N
wall cells, seen from the top camera so that every object is in view (the worst case)."""

from __future__ import annotations

import math

from dodgeshade.config import parse_config


def _config(rows: list[str], extra: str, name: str):
    text = "[arena]\nmap = '''\n" + "\n".join(rows) + "\n'''\n" + extra
    return parse_config(text.encode(), f"<bench:{name}>")


def room(width: int, height: int) -> list[list[str]]:
    grid = [["."] * width for _ in range(height)]
    for r in range(height):
        for c in range(width):
            if r in (0, height - 1) or c in (0, width - 1):
                grid[r][c] = "#"
    grid[1][1] = "P"
    return grid


def enemies_scene(count: int):
    """A 32 x 22 room with `count` wandering enemies spread over it (and 3 items)."""
    grid = room(32, 22)
    cells = [(r, c) for r in range(2, 21, 2) for c in range(3, 31, 2)]
    step = max(1, len(cells) // max(count, 1))
    for r, c in cells[::step][:count]:
        grid[r][c] = "E"
    for r, c in ((20, 30), (20, 2), (2, 30)):
        grid[r][c] = "I"
    return _config(["".join(row) for row in grid], '[camera]\nmode = "top"\n', f"enemies-{count}")


def walls_scene(count: int, camera: str = "top"):
    """A square room whose border and inner pillars make `count` wall cells (about), no enemies,
    seen from `camera` (the follow camera sees a part of a large room)."""
    # Pillars on every other row and column hold about side^2 / 4 cells; the border 4 side.
    side = max(8, int(math.ceil(2 * math.sqrt(count))) + 2)
    grid = room(side, side)
    walls = 4 * (side - 1)
    for r in range(2, side - 2, 2):
        for c in range(3, side - 2, 2):
            if walls >= count:
                break
            grid[r][c] = "#"
            walls += 1
    return _config(["".join(row) for row in grid], f'[camera]\nmode = "{camera}"\n', f"walls-{count}"), walls


def autopilot_frames(config, resources, shading, count, size, frames_apart=4):
    """`count` frames of an autopilot game, `frames_apart` frames' worth of ticks between them."""
    from dodgeshade.frame.builder import FrameBuilder
    from dodgeshade.inputs.autopilot import Autopilot
    from dodgeshade.sim.game import Game

    builder = FrameBuilder(config, resources, *size, shading)
    game = Game(config)
    pilot = Autopilot(game.params, game.seed)
    frames = []
    for index in range(count):
        for _ in range(config["game"]["ticks_per_frame"] * frames_apart):
            game.step(*pilot.keys(game.state))
        frames.append(builder.describe(game.state, index))
    return frames
