"""The rules of the game: `reset` makes the state at tick 0, `step` advances it by one tick.

Order within a tick (fixed, and part of what a state hash means):
  1. the toggles tapped this tick (f, p, c, space), in that order;
  2. unless paused or over: the player moves (x, then z), each enemy moves, enemy contact,
     item pickup, due respawns;
  3. the follow camera moves towards its rest point, tilting up where a wall would hide the
     player (dodgeshade.sim.follow); the tick counters advance.
All randomness is drawn from `state.rng`, in enemy order, then item order. Headings are
drawn in turns and turned into vectors by dodgeshade.sim.detmath, never by the C library.
"""

from __future__ import annotations

import math

from dodgeshade.sim.collision import move_circle
from dodgeshade.sim.detmath import hypot, sincos_turns
from dodgeshade.sim.follow import sight_slope, toward
from dodgeshade.sim.keys import DOWN, LEFT, RIGHT, TAP_C, TAP_F, TAP_P, TAP_SPACE, UP
from dodgeshade.sim.params import SimParams
from dodgeshade.sim.rng import Pcg32
from dodgeshade.sim.state import Enemy, GameState, Item

PATROL, WANDER, CHASE = 0, 1, 2
DIAGONAL = 1.0 / math.sqrt(2.0)


def reset(p: SimParams, seed: int) -> GameState:
    rng = Pcg32(seed)
    px, pz = p.player_start
    slope = sight_slope(p.follow, p.solid, p.columns, p.rows, px, pz, px, pz + p.follow_distance)
    run, height = p.follow.rest(slope)
    enemies = []
    for e in p.enemies:
        x, z = e.cell[1] + 0.5, e.cell[0] + 0.5
        if e.behaviour == PATROL:
            enemies.append(Enemy(x, z, e.direction[0], e.direction[1], 0))
        elif e.behaviour == WANDER:
            hz, hx = sincos_turns(rng.random())
            enemies.append(Enemy(x, z, hx, hz, e.turn_ticks))
        else:
            enemies.append(Enemy(x, z, 0.0, 0.0, 0))  # heads for the player on its first tick
    state = GameState(
        tick=0,
        world_tick=0,
        party_ticks=0,
        rng=rng,
        held=0,
        game_over=False,
        paused=False,
        flat=False,
        party=False,
        camera_mode=p.camera_mode,
        px=px,
        pz=pz,
        facing_x=0.0,
        facing_z=-1.0,
        lives=p.lives,
        score=0,
        invulnerable=0,
        cam_x=px,
        cam_z=pz + run,
        cam_y=height,
        cam_slope=slope,
    )
    state.enemies = enemies
    free = list(range(len(p.item_cells)))
    for _ in range(p.items_max):
        state.items.append(Item(free.pop(rng.below(len(free))), 0))
    return state


def step(p: SimParams, s: GameState, held: int, taps: int = 0) -> None:
    s.held = held
    if taps:
        if taps & TAP_F:
            s.flat = not s.flat
        if taps & TAP_P:
            s.party = not s.party
        if taps & TAP_C:
            s.camera_mode = (s.camera_mode + 1) % 3
        if taps & TAP_SPACE and not s.game_over:
            s.paused = not s.paused
    x0, z0 = s.px, s.pz
    if not (s.paused or s.game_over):
        s.world_tick += 1
        _move_player(p, s, held)
        _move_enemies(p, s)
        _contacts(p, s)
        _pickups(p, s)
        _respawns(p, s)
    _follow(p, s, s.px - x0, s.pz - z0)
    if s.party:
        s.party_ticks += 1
    s.tick += 1


def _follow(p: SimParams, s: GameState, vx: float, vz: float) -> None:
    """The follow camera keeps converging even while the world is frozen (in every camera mode,
    so that switching back to it shows no jump)."""
    need = sight_slope(p.follow, p.solid, p.columns, p.rows, s.px, s.pz, s.cam_x, s.cam_z, vx, vz)
    s.cam_slope = toward(p.follow, s.cam_slope, need)
    run, height = p.follow.rest(s.cam_slope)
    a = p.camera_alpha
    s.cam_x += a * (s.px - s.cam_x)
    s.cam_z += a * (s.pz + run - s.cam_z)
    s.cam_y += a * (height - s.cam_y)


def move_direction(held: int) -> tuple[float, float]:
    """Unit direction of the held arrow keys (diagonals normalised), or (0, 0)."""
    dx = (1 if held & RIGHT else 0) - (1 if held & LEFT else 0)
    dz = (1 if held & DOWN else 0) - (1 if held & UP else 0)
    if dx and dz:
        return dx * DIAGONAL, dz * DIAGONAL
    return float(dx), float(dz)


def _move_player(p: SimParams, s: GameState, held: int) -> None:
    dx, dz = move_direction(held)
    if dx == 0.0 and dz == 0.0:
        return
    s.facing_x, s.facing_z = dx, dz
    s.px, s.pz, _, _ = move_circle(
        s.px, s.pz, dx * p.player_step, dz * p.player_step, p.player_radius, p.solid, p.columns, p.rows
    )


def speed_factor(p: SimParams, world_tick: int) -> float:
    """The difficulty ramp: enemy speed grows with game time, up to a cap."""
    return min(1.0 + p.ramp_per_tick * world_tick, p.ramp_max)


def _move_enemies(p: SimParams, s: GameState) -> None:
    factor = speed_factor(p, s.world_tick)
    rng = s.rng
    for e, ep in zip(s.enemies, p.enemies):
        kind = ep.behaviour
        if kind == WANDER:
            e.timer -= 1
            if e.timer <= 0:
                e.hz, e.hx = sincos_turns(rng.random())
                e.timer = ep.turn_ticks
        elif kind == CHASE:
            e.timer -= 1
            if e.timer <= 0:
                _aim(e, s.px, s.pz, ep.aim_error_turns * (2.0 * rng.random() - 1.0))
                e.timer = ep.retarget_ticks
        step_len = ep.step * factor
        e.x, e.z, bx, bz = move_circle(
            e.x, e.z, e.hx * step_len, e.hz * step_len, ep.radius, p.solid, p.columns, p.rows
        )
        if kind == PATROL:
            if bx:
                e.hx = -e.hx
            if bz:
                e.hz = -e.hz
        elif kind == WANDER and (bx or bz):
            e.hz, e.hx = sincos_turns(rng.random())
            e.timer = ep.turn_ticks


def _aim(e: Enemy, tx: float, tz: float, error_turns: float) -> None:
    dx, dz = tx - e.x, tz - e.z
    length = hypot(dx, dz)
    if length == 0.0:
        return  # on top of the target: keep the old heading
    dx, dz = dx / length, dz / length
    s, c = sincos_turns(error_turns)
    e.hx, e.hz = c * dx - s * dz, s * dx + c * dz


def _contacts(p: SimParams, s: GameState) -> None:
    if s.invulnerable > 0:
        s.invulnerable -= 1
        return
    pr = p.player_radius
    for e, ep in zip(s.enemies, p.enemies):
        reach = pr + ep.radius
        dx, dz = e.x - s.px, e.z - s.pz
        if dx * dx + dz * dz < reach * reach:
            s.lives -= 1
            s.invulnerable = p.invulnerable_ticks
            if s.lives <= 0:
                s.lives = 0
                s.game_over = True
            return  # one contact costs one life, however many enemies touch


def item_position(p: SimParams, cell: int) -> tuple[float, float]:
    row, col = p.item_cells[cell]
    return col + 0.5, row + 0.5


def _pickups(p: SimParams, s: GameState) -> None:
    if not s.items:
        return
    kept = []
    for it in s.items:
        x, z = item_position(p, it.cell)
        dx, dz = x - s.px, z - s.pz
        if dx * dx + dz * dz < p.pickup_distance2:
            s.score += 1
            s.respawns.append(s.world_tick + p.item_respawn_ticks)
        else:
            kept.append(it)
    if len(kept) != len(s.items):
        s.items = kept


def _respawns(p: SimParams, s: GameState) -> None:
    while s.respawns and s.respawns[0] <= s.world_tick:
        taken = {it.cell for it in s.items}
        free = []
        for cell in range(len(p.item_cells)):
            if cell in taken:
                continue
            x, z = item_position(p, cell)
            dx, dz = x - s.px, z - s.pz
            if dx * dx + dz * dz < p.pickup_distance2:
                continue  # never under the player: it would be collected at once
            free.append(cell)
        if not free:
            return  # try again next tick
        s.items.append(Item(free[s.rng.below(len(free))], s.world_tick))
        s.respawns.pop(0)


def player_visible(p: SimParams, s: GameState) -> bool:
    """While invulnerable the player blinks: drawn in alternate blink intervals, starting hidden."""
    if s.invulnerable <= 0:
        return True
    elapsed = p.invulnerable_ticks - s.invulnerable
    return (elapsed // p.blink_ticks) % 2 == 1
