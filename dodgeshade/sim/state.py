"""The whole game state, and its canonical byte encoding.

The encoding (little-endian, fixed layout, version 2) is what the state hash digests and
what a checkpoint stores, so hashing and saving can never disagree:

    magic "DSST", u16 version
    u64 tick, u64 world_tick, u64 party_ticks, u64 rng.state, u64 rng.inc
    u8 held keys, u8 flags (1 game over, 2 paused, 4 flat shading, 8 party), u8 camera mode
    f64 player x, z, facing x, z;  i32 lives, score, invulnerable ticks left
    f64 camera x, z, height, slope;  u32 enemy count, item count, pending respawn count
    per enemy:   f64 x, z, heading x, z; i32 timer
    per item:    u32 spawn cell index, u64 world tick it appeared
    per respawn: u64 world tick it is due

Version 1 (before the follow camera's height and slope were part of the state) lacked the
camera's height and slope; its states are refused by name (VERSION_1_REFUSAL).
"""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass, field

from dodgeshade.sim.rng import Pcg32

MAGIC = b"DSST"
VERSION = 2
_HEAD = struct.Struct("<4sH5Q3B4d3i4d3I")
VERSION_1_REFUSAL = (
    "game state version 1, from a dodgeshade before the follow camera's height and slope were part of the "
    f"state; this dodgeshade reads version {VERSION}"
)
_ENEMY = "4di"
_ITEM = "IQ"
_RESPAWN = "Q"
_ENEMY_SIZE, _ITEM_SIZE, _RESPAWN_SIZE = (struct.calcsize("<" + f) for f in (_ENEMY, _ITEM, _RESPAWN))

GAME_OVER, PAUSED, FLAT, PARTY = 1, 2, 4, 8


class Enemy:
    __slots__ = ("x", "z", "hx", "hz", "timer")

    def __init__(self, x: float, z: float, hx: float, hz: float, timer: int):
        self.x, self.z, self.hx, self.hz, self.timer = x, z, hx, hz, timer

    def __repr__(self):
        return f"Enemy(x={self.x:.3f}, z={self.z:.3f}, heading=({self.hx:.3f}, {self.hz:.3f}), timer={self.timer})"


class Item:
    __slots__ = ("cell", "appeared")

    def __init__(self, cell: int, appeared: int):
        self.cell, self.appeared = cell, appeared

    def __repr__(self):
        return f"Item(cell={self.cell}, appeared={self.appeared})"


@dataclass(eq=False)
class GameState:
    tick: int
    world_tick: int
    party_ticks: int
    rng: Pcg32
    held: int
    game_over: bool
    paused: bool
    flat: bool
    party: bool
    camera_mode: int
    px: float
    pz: float
    facing_x: float
    facing_z: float
    lives: int
    score: int
    invulnerable: int
    cam_x: float
    cam_z: float
    cam_y: float  # the follow camera's eye height
    cam_slope: float  # the slope its line of sight heads for (dodgeshade.sim.follow)
    enemies: list[Enemy] = field(default_factory=list)
    items: list[Item] = field(default_factory=list)
    respawns: list[int] = field(default_factory=list)

    def flags(self) -> int:
        return (
            (GAME_OVER if self.game_over else 0)
            | (PAUSED if self.paused else 0)
            | (FLAT if self.flat else 0)
            | (PARTY if self.party else 0)
        )

    def copy(self) -> GameState:
        return decode_state(encode_state(self))


def encode_state(s: GameState) -> bytes:
    head = _HEAD.pack(
        MAGIC,
        VERSION,
        s.tick,
        s.world_tick,
        s.party_ticks,
        s.rng.state,
        s.rng.inc,
        s.held,
        s.flags(),
        s.camera_mode,
        s.px,
        s.pz,
        s.facing_x,
        s.facing_z,
        s.lives,
        s.score,
        s.invulnerable,
        s.cam_x,
        s.cam_z,
        s.cam_y,
        s.cam_slope,
        len(s.enemies),
        len(s.items),
        len(s.respawns),
    )
    values = []
    for e in s.enemies:
        values += (e.x, e.z, e.hx, e.hz, e.timer)
    for it in s.items:
        values += (it.cell, it.appeared)
    values += s.respawns
    body_format = "<" + _ENEMY * len(s.enemies) + _ITEM * len(s.items) + _RESPAWN * len(s.respawns)
    return head + struct.pack(body_format, *values)


def state_hash(s: GameState) -> str:
    """128-bit BLAKE2b of the canonical encoding, as 32 hex digits."""
    return hashlib.blake2b(encode_state(s), digest_size=16).hexdigest()


def decode_state(data: bytes) -> GameState:
    if len(data) < 6 or data[:4] != MAGIC:
        raise ValueError("not a dodgeshade game state (bad magic)")
    version = struct.unpack_from("<H", data, 4)[0]
    if version == 1:
        raise ValueError(VERSION_1_REFUSAL)
    if version != VERSION:
        raise ValueError(f"game state version {version}; this dodgeshade reads version {VERSION}")
    if len(data) < _HEAD.size:
        raise ValueError(f"game state is {len(data)} bytes, shorter than its {_HEAD.size}-byte head")
    head = _HEAD.unpack_from(data, 0)
    (
        _,
        version,
        tick,
        world_tick,
        party_ticks,
        rng_state,
        rng_inc,
        held,
        flags,
        camera_mode,
        px,
        pz,
        fx,
        fz,
        lives,
        score,
        invulnerable,
        cam_x,
        cam_z,
        cam_y,
        cam_slope,
        n_enemies,
        n_items,
        n_respawns,
    ) = head
    if flags & ~(GAME_OVER | PAUSED | FLAT | PARTY):
        raise ValueError(f"game state flags 0x{flags:02x} hold unknown bits")
    # The counts are checked against the data's length before any format string or list is built.
    expected = _HEAD.size + n_enemies * _ENEMY_SIZE + n_items * _ITEM_SIZE + n_respawns * _RESPAWN_SIZE
    if len(data) != expected:
        raise ValueError(f"game state is {len(data)} bytes, its counts say {expected}")
    body_format = "<" + _ENEMY * n_enemies + _ITEM * n_items + _RESPAWN * n_respawns
    body = struct.unpack_from(body_format, data, _HEAD.size)
    enemies = [Enemy(*body[i * 5 : i * 5 + 5]) for i in range(n_enemies)]
    offset = n_enemies * 5
    items = [Item(*body[offset + i * 2 : offset + i * 2 + 2]) for i in range(n_items)]
    offset += n_items * 2
    respawns = list(body[offset : offset + n_respawns])
    return GameState(
        tick=tick,
        world_tick=world_tick,
        party_ticks=party_ticks,
        rng=Pcg32.from_state(rng_state, rng_inc),
        held=held,
        game_over=bool(flags & GAME_OVER),
        paused=bool(flags & PAUSED),
        flat=bool(flags & FLAT),
        party=bool(flags & PARTY),
        camera_mode=camera_mode,
        px=px,
        pz=pz,
        facing_x=fx,
        facing_z=fz,
        lives=lives,
        score=score,
        invulnerable=invulnerable,
        cam_x=cam_x,
        cam_z=cam_z,
        cam_y=cam_y,
        cam_slope=cam_slope,
        enemies=enemies,
        items=items,
        respawns=respawns,
    )
