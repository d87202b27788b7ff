"""Per-frame metrics records while a run is in progress: each shard (or the single serial
pass) appends its records, one JSON line flushed per frame, to a file of its own under
OUT/.partial-metrics/, after the frame's file is in place. A record whose line is complete
therefore always has its frame on disk; a killed run loses at most a line being written.
At the end the coordinator merges them, in frame order, into OUT/metrics.jsonl."""

from __future__ import annotations

import json
import math
import os
import re
import uuid
from pathlib import Path

from dodgeshade.sim.params import CAMERA_NAMES
from dodgeshade.sim.state import state_hash

PARTIAL_DIR = ".partial-metrics"
RECORD_NAME = re.compile(r"^[0-9]+-[0-9a-f]{12}\.jsonl$")  # PID-RANDOM.jsonl, as RecordLog names them


def state_fields(index: int, state, shading: str) -> dict:
    """What a frame's record says of the game at that frame: the same for every run of the same
    job, so --resume can check an earlier attempt's records against the simulation."""
    return {
        "frame": index,
        "tick": state.tick,
        "state_hash": state_hash(state),
        "score": state.score,
        "lives": state.lives,
        "game_over": state.game_over,
        "shading": shading if shading != "auto" else ("flat" if state.flat else "normal"),
        "party": state.party,
        "camera": CAMERA_NAMES[state.camera_mode],
    }


def frame_record(index: int, state, shading: str, stats, sim_ms: float) -> dict:
    """The metrics line of one rendered frame (README "Output"): the game's state, the draw's
    statistics (a `dodgeshade.render.gl_renderer.RenderStats`) and timings in ms."""
    return {
        **state_fields(index, state, shading),
        "draw_calls": stats.draw_calls,
        "triangles": stats.triangles,
        "sim_ms": round(sim_ms, 3),
        "render_ms": round(stats.render_ms, 3),
        "readback_ms": round(stats.readback_ms, 3),
    }


# Each key of a whole record and what its value must be (encode_ms: added once the frame is written).
_WHOLE = int
_FIELDS = {
    "frame": _WHOLE,
    "tick": _WHOLE,
    "state_hash": str,
    "score": _WHOLE,
    "lives": _WHOLE,
    "game_over": bool,
    "shading": str,
    "party": bool,
    "camera": str,
    "draw_calls": _WHOLE,
    "triangles": _WHOLE,
    "sim_ms": float,
    "render_ms": float,
    "readback_ms": float,
    "encode_ms": float,
}
_HASH = re.compile(r"[0-9a-f]{32}")


def _fits(value, kind) -> bool:
    if kind is bool:
        return isinstance(value, bool)
    if isinstance(value, bool):
        return False
    if kind is float:
        return isinstance(value, (int, float)) and math.isfinite(value) and value >= 0
    if kind is _WHOLE:
        return isinstance(value, int) and value >= 0
    return isinstance(value, kind)


def record_problem(record: dict, ticks_per_frame: int) -> str | None:
    """Why a frame's record (a metrics line, a shard's log line) is not whole, or None: every
    key there with a value of its kind, a state hash of 32 hex digits, the frame's own tick."""
    for key, kind in _FIELDS.items():
        if key not in record:
            return f"it has no {key}"
        if not _fits(record[key], kind):
            return f"its {key} is {record[key]!r}"
    if not _HASH.fullmatch(record["state_hash"]):
        return "its state_hash is not 32 hex digits"
    if record["tick"] != record["frame"] * ticks_per_frame:
        return f"its tick {record['tick']} is not frame {record['frame']} x {ticks_per_frame} ticks"
    return None


CAMERA_KEYS = ("frame", "tick", "width", "height", "K", "world_to_camera", "near", "far", "lights", "player", "enemies")


def camera_line_whole(line: dict | None, record: dict) -> bool:
    """A cameras.jsonl line of the record's frame and tick, with every key --scene-data writes."""
    return line is not None and all(k in line for k in CAMERA_KEYS) and line["tick"] == record["tick"]


class RecordLog:
    def __init__(self, out: str | Path):
        folder = Path(out) / PARTIAL_DIR
        folder.mkdir(exist_ok=True)
        self.path = folder / f"{os.getpid()}-{uuid.uuid4().hex[:12]}.jsonl"
        self.file = open(self.path, "a", encoding="utf-8", newline="\n")

    def append(self, record: dict) -> None:
        self.file.write(json.dumps(record) + "\n")
        self.file.flush()

    def close(self) -> None:
        self.file.close()


def read_frame_lines(path: str | Path) -> dict[int, dict]:
    """The JSON objects of a file of lines (metrics.jsonl, cameras.jsonl, a shard's log) by their
    "frame"; a damaged line (the one a killed writer did not finish) is left out, so its frame
    counts as not done. A file that cannot be read holds none."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return {}
    lines: dict[int, dict] = {}
    for line in text.split("\n"):
        try:
            record = json.loads(line)
        except ValueError:
            continue
        if isinstance(record, dict) and isinstance(record.get("frame"), int):
            lines[record["frame"]] = record
    return lines


def read_records(out: str | Path) -> dict[int, dict]:
    """Every complete record left by the shards of this run (and of interrupted earlier runs)."""
    records: dict[int, dict] = {}
    folder = Path(out) / PARTIAL_DIR
    if not folder.is_dir():
        return records
    for path in sorted(folder.glob("*.jsonl")):
        if RECORD_NAME.match(path.name) and path.is_file():
            records.update(read_frame_lines(path))
    return records


def clear_records(out: str | Path) -> None:
    folder = Path(out) / PARTIAL_DIR
    if folder.is_dir() and not folder.is_symlink():
        for path in folder.glob("*.jsonl"):
            if RECORD_NAME.match(path.name) and path.is_file():
                path.unlink()
        if not any(folder.iterdir()):
            folder.rmdir()
