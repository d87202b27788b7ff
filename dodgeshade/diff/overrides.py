"""Per-test gate overrides: a small TOML file next to the goldens; every override says why.

    # dodgeshade-gates.toml
    [gates]                      # every frame of this folder
    threshold = 5
    reason = "the software rasteriser dithers the sky gradient"

    [frame.frame_000120]         # one frame (its file name without .png); wins over [gates]
    blob_limit = 40
    reason = "sparks are blended in a driver-dependent order"

Keys: threshold, max_fraction (0.002 or "0.2%"), blob_limit, hard_cap, and reason (required,
not empty). The file wins over the command line's gate options, which set the defaults.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.diff.gates import GATE_KEYS, Gates, check_gate_value
from dodgeshade.errors import UserError
from dodgeshade.userfiles import decode_text, parse_toml, read_user_file

OVERRIDES_FILE = "dodgeshade-gates.toml"
MAX_BYTES = 1024 * 1024


@dataclass(frozen=True)
class Override:
    section: str  # "[gates]" or "[frame.NAME]", as the file says it
    changes: dict  # gate key -> value
    reason: str

    def as_dict(self) -> dict:
        return {"section": self.section, "changes": dict(self.changes), "reason": self.reason}


@dataclass(frozen=True)
class Overrides:
    path: Path | None = None
    folder: Override | None = None
    frames: dict[str, Override] = field(default_factory=dict)

    def for_frame(self, name: str, base: Gates) -> tuple[Gates, list[Override]]:
        """The gates in force for frame `name`, and the overrides that made them."""
        applied = [o for o in (self.folder, self.frames.get(name)) if o is not None]
        gates = base
        for override in applied:
            gates = gates.replace(**override.changes)
        return gates, applied

    def unused(self, names) -> list[str]:
        """[frame.NAME] sections that name no frame of this diff (a typo, or a frame since removed)."""
        known = set(names)
        return [name for name in self.frames if name not in known]


def find_overrides(folders: list[Path]) -> Path | None:
    """The override file in the first of `folders` that has one; two of them is ambiguous."""
    found = []
    for folder in dict.fromkeys(folders):
        if os.path.lexists(folder / OVERRIDES_FILE):  # a folder or FIFO by that name is refused when read
            found.append(folder / OVERRIDES_FILE)
    if len(found) > 1:
        raise UserError(
            f"both {found[0]} and {found[1]} exist; keep one {OVERRIDES_FILE} per golden set.", path=found[0].parent
        )
    return found[0] if found else None


def read_overrides(path: Path | None) -> Overrides:
    if path is None:
        return Overrides()
    data = read_user_file(str(path), MAX_BYTES, UserError, "a gates override file")
    return parse_overrides(parse_toml(decode_text(data, str(path), UserError), str(path), UserError), path)


def parse_overrides(table: dict, path: Path) -> Overrides:
    """The overrides of a parsed file; every mistake is named with its section and key."""
    unknown = [key for key in table if key not in ("gates", "frame")]
    if unknown:
        raise UserError(
            f"expected only a [gates] table and [frame.NAME] tables, found {unknown[0]!r}.",
            path=path,
            where=f"key {unknown[0]}",
        )
    folder = None
    if "gates" in table:
        folder = _override(table["gates"], "[gates]", path)
    frames = {}
    frame_tables = table.get("frame", {})
    if not isinstance(frame_tables, dict):
        raise UserError("expected [frame.NAME] tables, found a plain value for 'frame'.", path=path, where="key frame")
    for name, entry in frame_tables.items():
        section = f"[frame.{_toml_key(name)}]"
        if name.lower().endswith(".png"):
            raise UserError(f"name the frame without .png: [frame.{_toml_key(name[:-4])}].", path=path, where=section)
        frames[name] = _override(entry, section, path)
    return Overrides(path, folder, frames)


def _override(entry, section: str, path: Path) -> Override:
    if not isinstance(entry, dict):
        raise UserError(f"expected a table of gate values and a reason, found {entry!r}.", path=path, where=section)
    reason = entry.get("reason")
    if reason is None:
        raise UserError(
            'an override must carry a reason: add reason = "why this test needs looser gates".',
            path=path,
            where=section,
        )
    if not isinstance(reason, str) or not reason.strip():
        raise UserError(f"expected reason to be a sentence saying why, found {reason!r}.", path=path, where=section)
    changes = {}
    for key, value in entry.items():
        if key == "reason":
            continue
        if key not in GATE_KEYS:
            raise UserError(
                f"{key!r} is not a gate; expected one of {', '.join(GATE_KEYS)} (and reason).",
                path=path,
                where=f"{section} {key}",
            )
        try:
            changes[key] = check_gate_value(key, value)
        except ValueError as exc:
            raise UserError(f"{exc}.", path=path, where=f"{section} {key}") from None
    if not changes:
        raise UserError("changes no gate; give at least one of " + ", ".join(GATE_KEYS) + ".", path=path, where=section)
    return Override(section, changes, reason.strip())


def _toml_key(name: str) -> str:
    bare = name and all(c.isalnum() and c.isascii() or c in "-_" for c in name)
    return name if bare else '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'
