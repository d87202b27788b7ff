"""Checkpoints: the full state of a run at a tick (game state, RNG included, and the input
source's own state), saved so that a run can continue from there instead of from tick 0.

File format, version 2:  b"DSCK", u16 version, u32 header length, the header as UTF-8 JSON
    {"format": 2, "tick": T, "config_sha256": ..., "seed": S, "source": "autopilot"|"script",
     "inputs_sha256": ... or null, "source_state": {...}}
then the game state in its canonical encoding (dodgeshade/sim/state.py), then the SHA-256 of
everything before it (32 bytes). Loading a checkpoint and stepping on gives the same state
hashes as stepping from tick 0. A file whose checksum, header or state does not hold up is
refused, naming what is wrong; nothing is allocated from its counts before they are checked.
(Version 1 had no checksum; such files are refused with that reason. A version 2 file holding
a version 1 game state, from before the follow camera's height and slope were in the state, is
refused with that reason too: the camera would start from somewhere the run never was.)
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import struct
from dataclasses import dataclass
from pathlib import Path

from dodgeshade.errors import UserError
from dodgeshade.outputs.atomic import write_bytes_atomic
from dodgeshade.sim.state import MAGIC as STATE_MAGIC
from dodgeshade.sim.state import VERSION as STATE_VERSION
from dodgeshade.sim.state import GameState, decode_state, encode_state

MAGIC = b"DSCK"
VERSION = 2
_HEAD = struct.Struct("<4sHI")
_DIGEST = 32
MAX_CHECKPOINT_BYTES = 64 << 20
MAX_HEADER_BYTES = 1 << 20
SOURCES = ("autopilot", "script")
_SHA = re.compile(r"[0-9a-f]{64}")  # fullmatch: "$" would let a trailing newline through
_CAMERA_MODES = 3  # follow, top, first (sim/params.py CAMERA_NAMES)
_MAX_COUNT = 100_000  # no config has more enemies, items or pending respawns than this


@dataclass
class Checkpoint:
    tick: int
    config_sha256: str
    seed: int
    source: str
    inputs_sha256: str | None
    source_state: dict
    state: GameState


CHECKPOINT_FILE = re.compile(r"tick_([0-9]{12,})\.ckpt")  # fullmatch: what checkpoint_name writes


def checkpoint_name(tick: int) -> str:
    return f"tick_{tick:012d}.ckpt"


def encode_checkpoint(checkpoint: Checkpoint) -> bytes:
    header = json.dumps(
        {
            "format": VERSION,
            "tick": checkpoint.tick,
            "config_sha256": checkpoint.config_sha256,
            "seed": checkpoint.seed,
            "source": checkpoint.source,
            "inputs_sha256": checkpoint.inputs_sha256,
            "source_state": checkpoint.source_state,
        },
        sort_keys=True,
        allow_nan=False,
    ).encode()
    body = _HEAD.pack(MAGIC, VERSION, len(header)) + header + encode_state(checkpoint.state)
    return body + hashlib.sha256(body).digest()


def save_checkpoint(path: str | Path, checkpoint: Checkpoint) -> None:
    write_bytes_atomic(path, encode_checkpoint(checkpoint))


def load_checkpoint(path: str | Path) -> Checkpoint:
    from dodgeshade.userfiles import read_user_file

    path = str(path)
    data = read_user_file(path, MAX_CHECKPOINT_BYTES, UserError, "a dodgeshade checkpoint (a .ckpt file)")
    return decode_checkpoint(data, path)


def _damaged(path: str, what: str) -> UserError:
    return UserError(f"is damaged or not a dodgeshade checkpoint: {what}.", path=path)


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def decode_checkpoint(data: bytes, path: str) -> Checkpoint:
    if len(data) < _HEAD.size or data[:4] != MAGIC:
        raise UserError("is not a dodgeshade checkpoint (it does not start with DSCK).", path=path)
    _, version, length = _HEAD.unpack_from(data)
    if version == 1:
        raise UserError(
            "is a version 1 checkpoint, from before checkpoints carried a checksum; this dodgeshade reads "
            f"version {VERSION} only. Save the checkpoints again with `simulate --save-checkpoints`.",
            path=path,
        )
    if version != VERSION:
        raise UserError(f"is a version {version} checkpoint; this dodgeshade reads version {VERSION}.", path=path)
    if length > MAX_HEADER_BYTES or _HEAD.size + length + _DIGEST > len(data):
        raise _damaged(path, f"its header length {length} does not fit the file's {len(data)} bytes")
    body, digest = data[:-_DIGEST], data[-_DIGEST:]
    if hashlib.sha256(body).digest() != digest:
        raise _damaged(path, "its checksum does not match its contents (the file was changed or truncated)")
    try:
        header = json.loads(data[_HEAD.size : _HEAD.size + length].decode("utf-8"))
    except ValueError as exc:
        raise _damaged(path, f"its header is not JSON ({exc})") from None
    problem = header_problem(header)
    if problem:
        raise _damaged(path, problem)
    encoded = body[_HEAD.size + length :]
    if encoded[:4] == STATE_MAGIC and encoded[4:6] == struct.pack("<H", 1):
        raise UserError(
            "holds a version 1 game state, from a dodgeshade before the follow camera's height and slope were part "
            f"of the state; this dodgeshade reads version {STATE_VERSION}. Save the checkpoints again with "
            "`simulate --save-checkpoints` (they continue a run, so none can be carried over).",
            path=path,
        )
    try:
        state = decode_state(encoded)
    except (ValueError, struct.error) as exc:
        raise _damaged(path, f"its game state does not decode ({exc})") from None
    problem = state_problem(state)
    if problem is None and state.tick != header["tick"]:
        problem = f"its header says tick {header['tick']}, its state is at tick {state.tick}"
    if problem:
        raise _damaged(path, problem)
    return Checkpoint(
        header["tick"],
        header["config_sha256"],
        header["seed"],
        header["source"],
        header["inputs_sha256"],
        header["source_state"],
        state,
    )


def header_problem(header) -> str | None:
    """What is wrong with a decoded checkpoint header, or None."""
    if not isinstance(header, dict):
        return "its header is not a JSON object"
    required = ("format", "tick", "config_sha256", "seed", "source", "inputs_sha256", "source_state")
    missing = [k for k in required if k not in header]
    if missing:
        return f"its header lacks {', '.join(missing)}"
    if header["format"] != VERSION:
        return f"its header says format {header['format']!r}, its prefix version {VERSION}"
    if not _whole(header["tick"]) or header["tick"] < 0:
        return f"its tick {header['tick']!r} is not a whole number >= 0"
    if not isinstance(header["config_sha256"], str) or not _SHA.fullmatch(header["config_sha256"]):
        return "its config_sha256 is not 64 hex digits"
    if not _whole(header["seed"]) or not 0 <= header["seed"] < 2**64:
        return f"its seed {header['seed']!r} is not a whole number in 0 .. 2^64-1"
    if header["source"] not in SOURCES:
        return f"its source {header['source']!r} is not one of {', '.join(SOURCES)}"
    inputs = header["inputs_sha256"]
    if inputs is not None and (not isinstance(inputs, str) or not _SHA.fullmatch(inputs)):
        return "its inputs_sha256 is neither null nor 64 hex digits"
    if (inputs is None) != (header["source"] == "autopilot"):
        return f"its source {header['source']!r} does not agree with its inputs_sha256"
    if not isinstance(header["source_state"], dict):
        return "its source_state is not a JSON object"
    return None


def state_problem(state: GameState) -> str | None:
    """What is out of range in a decoded game state, or None."""
    floats = {
        "player x": state.px,
        "player z": state.pz,
        "facing x": state.facing_x,
        "facing z": state.facing_z,
        "camera x": state.cam_x,
        "camera z": state.cam_z,
        "camera height": state.cam_y,
        "camera slope": state.cam_slope,
    }
    for i, e in enumerate(state.enemies, start=1):
        floats.update(
            {f"enemy {i} x": e.x, f"enemy {i} z": e.z, f"enemy {i} heading x": e.hx, f"enemy {i} heading z": e.hz}
        )
    for name, value in floats.items():
        if not math.isfinite(value):
            return f"its {name} is {value}, not a finite number"
    if not 0 <= state.camera_mode < _CAMERA_MODES:
        return f"its camera mode {state.camera_mode} is not one of 0 .. {_CAMERA_MODES - 1}"
    if state.lives < 0 or state.score < 0 or state.invulnerable < 0:
        return f"its lives {state.lives}, score {state.score} or invulnerable ticks {state.invulnerable} are negative"
    if state.world_tick > state.tick or state.party_ticks > state.tick:
        return f"its world tick {state.world_tick} or party ticks {state.party_ticks} exceed its tick {state.tick}"
    if state.held > 0xFF or not state.rng.inc & 1:
        return "its held keys or random-number state are out of range"
    counts = (("enemies", len(state.enemies)), ("items", len(state.items)), ("respawns", len(state.respawns)))
    for name, count in counts:
        if count > _MAX_COUNT:
            return f"it has {count} {name}"
    return None


def check_fits(checkpoint: Checkpoint, config, path: str) -> None:
    """The checkpoint's counts fit the config it claims (enemies, items on the board)."""
    state = checkpoint.state
    if len(state.enemies) != len(config.enemies):
        raise _damaged(path, f"it has {len(state.enemies)} enemies, the config {len(config.enemies)}")
    if len(state.items) > config["items"]["max_on_board"]:
        raise _damaged(path, f"it has {len(state.items)} items, the config allows {config['items']['max_on_board']}")
    cells = len(config.arena.item_cells)
    if any(not 0 <= item.cell < cells for item in state.items):
        raise _damaged(path, f"an item's spawn cell is outside the map's {cells} item cells")


def latest_checkpoint(folder: str | Path, before_tick: int, config_sha256: str, seed: int, inputs_sha256: str | None):
    """The checkpoint in `folder` with the highest tick not after `before_tick` that belongs to
    this run (same config, seed and inputs), or None."""
    best = None
    for path in sorted(Path(folder).glob("tick_*.ckpt")):
        try:
            tick = int(path.stem.split("_")[1])
        except (IndexError, ValueError):
            continue
        if tick > before_tick or (best is not None and tick <= best.tick):
            continue
        checkpoint = load_checkpoint(path)
        if (checkpoint.config_sha256, checkpoint.seed, checkpoint.inputs_sha256) == (
            config_sha256,
            seed,
            inputs_sha256,
        ):
            best = checkpoint
    return best
