"""The input-script format (version 2): a header, then per-tick key events and checkpoints.

    dodgeshade-inputs 2
    config_sha256 <64 hex digits>      the canonical config hash the script was recorded against
    seed 7
    ticks 1800                         steps the script covers (ticks 0 .. 1799)
    checkpoint_every 60
    config_path configs/default.toml   optional: where the config was
    source autopilot                   optional: who played
    config_json {...}                  optional: the resolved config, to explain a mismatch
    ---
    0 +up +right                       at tick 0, press up and right (held until released)
    12 -right                          at tick 12, release right
    30 f                               tap a toggle: f, p, c or space
    60 check 1f0e...                   state hash after 60 ticks (32 hex digits)

Events at tick t apply to the step from state t to state t+1. Lines are in tick order;
blank lines and lines starting with # are ignored; every line ends with a newline.

Version 1 is the same text; its checkpoints hash version 1 game states (before the follow
camera's height and slope were part of the state). Its keys still replay the same game, so
every command that plays a script reads it; only `verify` refuses its checkpoints, naming the
command that re-records them (dodgeshade.runs.verify).
"""

from __future__ import annotations

import difflib
import io
import json
import re
from array import array
from bisect import bisect_left
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.config.keys import MAX_TICKS
from dodgeshade.errors import ScriptError
from dodgeshade.outputs.atomic import AtomicTextFile
from dodgeshade.outputs.policy import FileKind
from dodgeshade.sim.keys import HELD_KEYS, TOGGLE_KEYS
from dodgeshade.userfiles import open_user_file

MAGIC = "dodgeshade-inputs"
# An earlier script, which --record may replace (dodgeshade.outputs.policy); anything else is refused.
SCRIPT_FILE = FileKind("a dodgeshade input script", lambda head: head.startswith(MAGIC.encode() + b" "))
FORMAT_VERSION = 2
READ_VERSIONS = (1, 2)
SEPARATOR = "---"
HASH_RE = re.compile(r"^[0-9a-f]{32}$")
SHA256_RE = re.compile(r"^[0-9a-f]{64}$")
MAX_SCRIPT_BYTES = 256 << 20
EVENT_WORDS = sorted([f"+{k}" for k in HELD_KEYS] + [f"-{k}" for k in HELD_KEYS] + list(TOGGLE_KEYS))
REQUIRED = ("config_sha256", "seed", "ticks", "checkpoint_every")
OPTIONAL = ("config_path", "source", "config_json")


@dataclass(slots=True)
class TickEvents:
    press: int = 0
    release: int = 0
    taps: int = 0
    line: int = 0  # first line that named this tick, for messages


class EventTable:
    """Each tick's events, in two flat arrays (ticks ascending; press, release, taps and the
    line packed in one integer): 16 bytes a tick, so a long script costs about its file size,
    not an object per line. Reads like a dict of tick -> TickEvents."""

    def __init__(self):
        self._ticks = array("q")
        self._packed = array("q")

    def add(self, tick: int, line: int, press: int, release: int, taps: int) -> None:
        """Events of `tick` (ticks come in order; a tick named again merges into its first line)."""
        if self._ticks and self._ticks[-1] == tick:
            self._packed[-1] |= press | release << 8 | taps << 16
            return
        self._ticks.append(tick)
        self._packed.append(press | release << 8 | taps << 16 | line << 24)

    @staticmethod
    def _unpack(packed: int) -> TickEvents:
        return TickEvents(packed & 0xFF, packed >> 8 & 0xFF, packed >> 16 & 0xFF, packed >> 24)

    def get(self, tick: int, default=None) -> TickEvents | None:
        i = bisect_left(self._ticks, tick)
        if i < len(self._ticks) and self._ticks[i] == tick:
            return self._unpack(self._packed[i])
        return default

    def __getitem__(self, tick: int) -> TickEvents:
        found = self.get(tick)
        if found is None:
            raise KeyError(tick)
        return found

    def __contains__(self, tick: int) -> bool:
        return self.get(tick) is not None

    def __iter__(self):
        return iter(self._ticks)

    def __len__(self) -> int:
        return len(self._ticks)

    def __eq__(self, other) -> bool:  # as two dicts of the same events compare
        if not isinstance(other, EventTable):
            return NotImplemented
        return self._ticks == other._ticks and self._packed == other._packed

    __hash__ = None  # mutable, like a dict

    def values(self):
        return (self._unpack(p) for p in self._packed)

    def items(self):
        return ((t, self._unpack(p)) for t, p in zip(self._ticks, self._packed))


@dataclass
class InputScript:
    path: str
    config_sha256: str
    seed: int
    ticks: int
    checkpoint_every: int
    config_path: str | None = None
    source: str | None = None
    config_json: str | None = None
    format_version: int = FORMAT_VERSION  # 1: its checkpoints hash version 1 game states
    events: EventTable = field(default_factory=EventTable)
    checkpoints: dict[int, str] = field(default_factory=dict)
    checkpoint_lines: dict[int, int] = field(default_factory=dict)

    def recorded_config(self) -> dict | None:
        if not self.config_json:
            return None
        try:
            return json.loads(self.config_json)
        except ValueError:
            return None


def read_script(path: str | Path) -> InputScript:
    """Read and check a script, streaming: one line in memory at a time, besides the events."""
    path = str(path)
    with open_user_file(path, MAX_SCRIPT_BYTES, ScriptError, "an input script") as handle:
        return parse_lines(_file_lines(handle, path), path)


def _file_lines(handle, path: str):
    offset = 0
    for raw in handle:
        try:
            line = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            bad, at = raw[exc.start], offset + exc.start
            raise ScriptError(f"is not UTF-8 text (bad byte 0x{bad:02x} at byte offset {at}).", path=path) from None
        offset += len(raw)
        if offset > MAX_SCRIPT_BYTES:  # grew while being read
            limit = MAX_SCRIPT_BYTES >> 20
            raise ScriptError(f"is larger than the {limit} MiB allowed for an input script.", path=path)
        yield line


def _fail(path: str, line: int, message: str) -> ScriptError:
    return ScriptError(message, path=path, where=f"line {line}")


def parse_script(text: str, path: str) -> InputScript:
    return parse_lines(io.StringIO(text, newline="\n"), path)


def _complete_lines(lines, path: str):
    """(number, line without its newline); a last line with no newline is a truncated file."""
    for number, line in enumerate(lines, start=1):
        if not line.endswith("\n"):
            raise _fail(
                path,
                number,
                "the last line has no newline at its end, so the file looks truncated (was the recording "
                "interrupted?); remove the partial line or record the script again.",
            )
        yield number, line[:-1]


def parse_lines(lines, path: str) -> InputScript:
    """A script from its lines (each with its newline), read once, in order."""
    numbered = _complete_lines(lines, path)
    first_line = next(numbered, None)
    if first_line is None:
        raise ScriptError(f"is empty; an input script starts with the line '{MAGIC} {FORMAT_VERSION}'.", path=path)
    first = first_line[1].split()
    if len(first) != 2 or first[0] != MAGIC:
        raise _fail(
            path,
            1,
            f"not a dodgeshade input script: the first line must be '{MAGIC} {FORMAT_VERSION}', "
            f"found {first_line[1][:60]!r}.",
        )
    if first[1] not in [str(v) for v in READ_VERSIONS]:
        raise _fail(
            path,
            1,
            f"input-script format version {first[1]!r} is not supported; this dodgeshade reads versions "
            f"{' and '.join(str(v) for v in READ_VERSIONS)}.",
        )
    header: dict[str, tuple[str, int]] = {}
    body_start = None
    for number, line in numbered:
        if line.strip() == SEPARATOR:
            body_start = number
            break
        if not line.strip() or line.startswith("#"):
            continue
        key, _, value = line.partition(" ")
        if key not in REQUIRED + OPTIONAL:
            close = difflib.get_close_matches(key, REQUIRED + OPTIONAL, n=1)
            hint = f' Did you mean "{close[0]}"?' if close else ""
            raise _fail(
                path, number, f"unknown header key {key!r}; the header keys are {', '.join(REQUIRED + OPTIONAL)}.{hint}"
            )
        if key in header:
            raise _fail(path, number, f"header key {key!r} is given twice (first on line {header[key][1]}).")
        header[key] = (value.strip(), number)
    if body_start is None:
        raise ScriptError(f"has no '{SEPARATOR}' line ending the header.", path=path)
    for key in REQUIRED:
        if key not in header:
            raise ScriptError(f"the header has no {key!r} line (it needs {', '.join(REQUIRED)}).", path=path)
    sha, sha_line = header["config_sha256"]
    if not SHA256_RE.match(sha):
        raise _fail(path, sha_line, f"config_sha256 must be 64 lowercase hex digits, found {sha[:70]!r}.")
    seed = _header_int(path, header, "seed", 0, 2**63 - 1)
    ticks = _header_int(path, header, "ticks", 0, MAX_TICKS)
    every = _header_int(path, header, "checkpoint_every", 0, MAX_TICKS)
    script = InputScript(
        path=path,
        config_sha256=sha,
        seed=seed,
        ticks=ticks,
        checkpoint_every=every,
        config_path=header.get("config_path", (None,))[0],
        source=header.get("source", (None,))[0],
        config_json=header.get("config_json", (None,))[0],
        format_version=int(first[1]),
    )
    _parse_body(script, numbered, body_start, path)
    return script


def _header_int(path, header, key, lo, hi) -> int:
    value, line = header[key]
    if not re.fullmatch(r"\d+", value) or not lo <= int(value) <= hi:
        raise _fail(path, line, f"{key} must be an integer from {lo} to {hi}, found {value[:40]!r}.")
    return int(value)


def _parse_body(script: InputScript, numbered, body_start: int, path: str) -> None:
    last_tick = -1
    last_line = body_start
    for number, line in numbered:
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        words = line.split()
        if not re.fullmatch(r"\d+", words[0]):
            raise _fail(path, number, f"a line starts with its tick (an integer), found {words[0][:40]!r}.")
        tick = int(words[0])
        if tick < last_tick:
            raise _fail(
                path,
                number,
                f"tick {tick} comes after tick {last_tick} (line {last_line}); lines must be in tick order.",
            )
        if len(words) < 2:
            raise _fail(
                path,
                number,
                f"tick {tick} has no event; expected key events ({', '.join(EVENT_WORDS)}) or 'check HASH'.",
            )
        if words[1] == "check":
            if tick > script.ticks:
                raise _fail(
                    path, number, f"checkpoint at tick {tick} is past the script's length (ticks {script.ticks})."
                )
            if len(words) != 3 or not HASH_RE.match(words[2]):
                found = " ".join(words[2:])[:50]
                raise _fail(
                    path,
                    number,
                    f"a checkpoint is 'TICK check HASH' with a state hash of 32 hex digits, found {found!r}.",
                )
            if tick in script.checkpoints:
                raise _fail(
                    path,
                    number,
                    f"tick {tick} has a second checkpoint (the first is on line {script.checkpoint_lines[tick]}).",
                )
            script.checkpoints[tick] = words[2]
            script.checkpoint_lines[tick] = number
        else:
            if tick >= script.ticks:
                raise _fail(
                    path,
                    number,
                    f"an event at tick {tick} is past the script's last step (ticks {script.ticks} covers 0 to "
                    f"{script.ticks - 1}).",
                )
            events = TickEvents(line=number)
            for word in words[1:]:
                _add_event(events, word, path, number)
            script.events.add(tick, number, events.press, events.release, events.taps)
        last_tick, last_line = tick, number


def _add_event(events: TickEvents, word: str, path: str, number: int) -> None:
    if word in TOGGLE_KEYS:
        events.taps |= TOGGLE_KEYS[word]
        return
    if word[:1] in "+-" and word[1:] in HELD_KEYS:
        bit = HELD_KEYS[word[1:]]
        if word[0] == "+":
            events.press |= bit
        else:
            events.release |= bit
        return
    close = difflib.get_close_matches(word, EVENT_WORDS, n=1)
    hint = f' Did you mean "{close[0]}"?' if close else ""
    raise _fail(
        path,
        number,
        f"unknown key event {word!r}; expected +KEY or -KEY for up, down, left, right, or a toggle f, p, c, "
        f"space.{hint}",
    )


TICKS_DIGITS = 10  # the header's tick count is zero-padded, so a live recorder can rewrite it in place


def header_text(
    *,
    config_sha256: str,
    seed: int,
    ticks: int,
    checkpoint_every: int,
    config_path: str | None = None,
    source: str | None = None,
    config_json: str | None = None,
) -> str:
    """The header of a script, through its "---" line."""
    lines = [
        f"{MAGIC} {FORMAT_VERSION}",
        f"config_sha256 {config_sha256}",
        f"seed {seed}",
        f"ticks {ticks:0{TICKS_DIGITS}d}",
        f"checkpoint_every {checkpoint_every}",
    ]
    for key, value in (("config_path", config_path), ("source", source), ("config_json", config_json)):
        if value is not None:
            lines.append(f"{key} {value}")
    lines.append(SEPARATOR)
    return "\n".join(lines) + "\n"


def event_line(tick: int, press: int, release: int, taps: int) -> str | None:
    """One tick's events (releases, presses, taps, in that order), or None when there are none."""
    words = [f"-{k}" for k, b in HELD_KEYS.items() if release & b]
    words += [f"+{k}" for k, b in HELD_KEYS.items() if press & b]
    words += [k for k, b in TOGGLE_KEYS.items() if taps & b]
    return f"{tick} {' '.join(words)}\n" if words else None


def checkpoint_line(tick: int, state_hash: str) -> str:
    return f"{tick} check {state_hash}\n"


class ScriptWriter:
    """Writes a whole input script; it appears under its name only when closed."""

    def __init__(self, path: str | Path, **header):
        self.path = Path(path)
        self._file = AtomicTextFile(self.path)
        self._file.write(header_text(**header))

    def events(self, tick: int, press: int, release: int, taps: int) -> None:
        line = event_line(tick, press, release, taps)
        if line:
            self._file.write(line)

    def checkpoint(self, tick: int, state_hash: str) -> None:
        self._file.write(checkpoint_line(tick, state_hash))

    def close(self) -> None:
        self._file.close()

    def abandon(self) -> None:
        self._file.abandon()
