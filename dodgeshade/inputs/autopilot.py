"""The autopilot: a deterministic, seeded bot that plays well enough to show real play.

Each tick it looks up, on a breadth-first distance field over the walkable cells towards
every item on the board, the neighbouring cell that is closest to an item, heads for that
cell's centre. An axis's key is held when that axis's part of the wanted motion exceeds a
small dead band, so the bot lines itself up with corridors. With an enemy within
`danger_radius`, it instead tries the 8 directions and standing still a few ticks ahead and
takes the one that keeps furthest from the enemies while still heading for the item. Now and
then (seeded), or when it has not moved for a while, it wanders for a moment. Its random
stream is its own, never the game's.
"""

from __future__ import annotations

from collections import deque

from dodgeshade.sim.collision import move_axis
from dodgeshade.sim.detmath import hypot
from dodgeshade.sim.keys import DOWN, LEFT, RIGHT, UP
from dodgeshade.sim.params import SimParams
from dodgeshade.sim.rng import Pcg32
from dodgeshade.sim.rules import item_position, move_direction
from dodgeshade.sim.state import GameState

LOOKAHEAD_TICKS = 18
CANDIDATES = (0, UP, DOWN, LEFT, RIGHT, UP | LEFT, UP | RIGHT, DOWN | LEFT, DOWN | RIGHT)
NEIGHBOURS = ((0, -1), (0, 1), (-1, 0), (1, 0), (-1, -1), (-1, 1), (1, -1), (1, 1))
DEAD_BAND = 0.06  # units: an axis offset smaller than this needs no key
AUTOPILOT_STREAM = 0xA5707
STUCK_TICKS = 20


class Autopilot:
    kind = "autopilot"

    def __init__(self, params: SimParams, seed: int, danger_radius: float = 2.4, wander_chance: float = 0.004):
        self.p = params
        self.rng = Pcg32(seed, AUTOPILOT_STREAM)
        self.danger_radius = danger_radius
        self.wander_chance = wander_chance
        self.wander_ticks = 0
        self.wander_keys = 0
        self._fields: dict[frozenset, list[int]] = {}
        self._last = (None, None)
        self._still = 0

    def snapshot(self) -> dict:
        """Everything the bot remembers (its distance fields are only a cache)."""
        return {
            "rng": [self.rng.state, self.rng.inc],
            "wander_ticks": self.wander_ticks,
            "wander_keys": self.wander_keys,
            "last": list(self._last),
            "still": self._still,
        }

    def restore(self, snapshot: dict) -> None:
        self.rng = Pcg32.from_state(*snapshot["rng"])
        self.wander_ticks, self.wander_keys = snapshot["wander_ticks"], snapshot["wander_keys"]
        self._last, self._still = tuple(snapshot["last"]), snapshot["still"]

    def keys(self, s: GameState) -> tuple[int, int]:
        """The keys to hold for this tick, and the toggles to tap (the autopilot taps none)."""
        if s.game_over or s.paused:
            return 0, 0
        if self.wander_ticks > 0:
            self.wander_ticks -= 1
            return self.wander_keys, 0
        self._still = self._still + 1 if (s.px, s.pz) == self._last else 0
        self._last = (s.px, s.pz)
        if self._still > STUCK_TICKS or self.rng.random() < self.wander_chance:
            self._still = 0
            self.wander_ticks = 10 + self.rng.below(20)
            self.wander_keys = CANDIDATES[1 + self.rng.below(8)]
            return self.wander_keys, 0
        gx, gz = self._towards_item(s)
        if self._in_danger(s):
            return self._evade(s, gx, gz), 0
        return keys_for(gx, gz), 0

    def _towards_item(self, s: GameState) -> tuple[float, float]:
        if not s.items:
            return 0.0, 0.0
        field = self._distance_field(frozenset(it.cell for it in s.items))
        p = self.p
        row, col = int(s.pz), int(s.px)
        here = field[row * p.columns + col]
        if here == 0:
            # In an item's cell: go for the item itself.
            for it in s.items:
                x, z = item_position(p, it.cell)
                if int(z) == row and int(x) == col:
                    return _clip(x - s.px, z - s.pz)
        best, best_cell = here, None
        for dc, dr in NEIGHBOURS:
            r, c = row + dr, col + dc
            if p.solid[r * p.columns + c]:
                continue
            if dr and dc and (p.solid[row * p.columns + c] or p.solid[r * p.columns + col]):
                continue  # never cut a wall's corner
            d = field[r * p.columns + c]
            if d < best:
                best, best_cell = d, (r, c)
        if best_cell is None:
            return 0.0, 0.0
        return _clip(best_cell[1] + 0.5 - s.px, best_cell[0] + 0.5 - s.pz)

    def _in_danger(self, s: GameState) -> bool:
        r2 = self.danger_radius * self.danger_radius
        return any((e.x - s.px) * (e.x - s.px) + (e.z - s.pz) * (e.z - s.pz) < r2 for e in s.enemies)

    def _evade(self, s: GameState, gx: float, gz: float) -> int:
        """Of the 8 directions (and standing still), the one whose short look-ahead keeps
        furthest from the enemies' look-ahead positions while still heading for the item."""
        p = self.p
        ahead = LOOKAHEAD_TICKS
        step = p.player_step * ahead
        futures = [
            (e.x + e.hx * ep.step * ahead, e.z + e.hz * ep.step * ahead, e.x, e.z)
            for e, ep in zip(s.enemies, p.enemies)
        ]
        best_keys, best_score = 0, None
        for keys in CANDIDATES:
            dx, dz = move_direction(keys)
            # One sweep per axis is enough for a look-ahead (move_axis stops at the first wall).
            x, _ = move_axis(s.px, s.pz, dx * step, p.player_radius, True, p.solid, p.columns, p.rows)
            z, _ = move_axis(s.pz, x, dz * step, p.player_radius, False, p.solid, p.columns, p.rows)
            score = 0.5 * (dx * gx + dz * gz)
            for fx, fz, ex, ez in futures:
                d = min(hypot(x - fx, z - fz), hypot(x - ex, z - ez))
                if d < self.danger_radius:
                    closeness = 1.0 - d / self.danger_radius
                    score -= 3.0 * closeness * closeness
            if best_score is None or score > best_score:
                best_keys, best_score = keys, score
        return best_keys

    def _distance_field(self, targets: frozenset) -> list[int]:
        field = self._fields.get(targets)
        if field is not None:
            return field
        p = self.p
        unreachable = p.rows * p.columns + 1
        field = [unreachable] * (p.rows * p.columns)
        queue = deque()
        for cell in targets:
            r, c = p.item_cells[cell]
            field[r * p.columns + c] = 0
            queue.append((r, c))
        while queue:
            r, c = queue.popleft()
            d = field[r * p.columns + c] + 1
            for dc, dr in NEIGHBOURS[:4]:
                rr, cc = r + dr, c + dc
                if 0 <= rr < p.rows and 0 <= cc < p.columns:
                    i = rr * p.columns + cc
                    if not p.solid[i] and field[i] > d:
                        field[i] = d
                        queue.append((rr, cc))
        if len(self._fields) > 256:
            self._fields.clear()
        self._fields[targets] = field
        return field


def _clip(x: float, z: float) -> tuple[float, float]:
    """The offset (x, z), shortened to length 1 if longer."""
    d = hypot(x, z)
    return (x / d, z / d) if d > 1.0 else (x, z)


def keys_for(vx: float, vz: float) -> int:
    """The held-key mask that moves along (vx, vz): each axis whose part exceeds the dead band."""
    keys = 0
    if abs(vx) > DEAD_BAND:
        keys |= RIGHT if vx > 0 else LEFT
    if abs(vz) > DEAD_BAND:
        keys |= DOWN if vz > 0 else UP
    return keys
