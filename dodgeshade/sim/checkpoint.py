"""Checkpoints: the full state of a run at a tick (game state, RNG included, and the input
source's own state), saved so that a run can continue from there instead of from tick 0.

File format, version 1:  b"DSCK", u16 version, u32 header length, the header as UTF-8 JSON
    {"format": 1, "tick": T, "config_sha256": ..., "seed": S, "source": "autopilot"|"script",
     "inputs_sha256": ... or null, "source_state": {...}}
then the game state in its canonical encoding (dodgeshade/sim/state.py). Loading a
checkpoint and stepping on gives the same state hashes as stepping from tick 0.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path

from dodgeshade.atomic import write_bytes_atomic
from dodgeshade.errors import UserError
from dodgeshade.sim.state import GameState, decode_state, encode_state

MAGIC = b"DSCK"
VERSION = 1
_HEAD = struct.Struct("<4sHI")


@dataclass
class Checkpoint:
    tick: int
    config_sha256: str
    seed: int
    source: str
    inputs_sha256: str | None
    source_state: dict
    state: GameState


def checkpoint_name(tick: int) -> str:
    return f"tick_{tick:012d}.ckpt"


def save_checkpoint(path: str | Path, checkpoint: Checkpoint) -> None:
    header = json.dumps({
        "format": VERSION, "tick": checkpoint.tick, "config_sha256": checkpoint.config_sha256, "seed": checkpoint.seed,
        "source": checkpoint.source, "inputs_sha256": checkpoint.inputs_sha256, "source_state": checkpoint.source_state,
    }, sort_keys=True).encode()  # fmt: skip
    write_bytes_atomic(path, _HEAD.pack(MAGIC, VERSION, len(header)) + header + encode_state(checkpoint.state))


def load_checkpoint(path: str | Path) -> Checkpoint:
    path = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise UserError(f"cannot be read: {exc.strerror}.", path=path) from None
    if len(data) < _HEAD.size or data[:4] != MAGIC:
        raise UserError("is not a dodgeshade checkpoint (it does not start with DSCK).", path=path)
    _, version, length = _HEAD.unpack_from(data)
    if version != VERSION:
        raise UserError(f"is a version {version} checkpoint; this dodgeshade reads version {VERSION}.", path=path)
    try:
        header = json.loads(data[_HEAD.size : _HEAD.size + length])
        state = decode_state(data[_HEAD.size + length :])
    except ValueError as exc:
        raise UserError(f"is damaged ({exc}).", path=path) from None
    return Checkpoint(header["tick"], header["config_sha256"], header["seed"], header["source"],
                      header["inputs_sha256"], header["source_state"], state)  # fmt: skip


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
        if (checkpoint.config_sha256, checkpoint.seed, checkpoint.inputs_sha256) == (config_sha256, seed, inputs_sha256):
            best = checkpoint
    return best
